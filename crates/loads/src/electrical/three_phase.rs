//! What the three-phase power electronics share (IMPACT summary section 7: the
//! Three-Phase Diode Rectifier, the Line-Commutated Inverter, the PWM
//! Voltage-Source Inverter): the instantaneous three-phase power
//! [`three_phase_power_w`], the check that an inverter's DC bus is up
//! [`check_bus_voltage`], and, as variable groups, the inverters' load
//! currents (`load_currents`), their efficiency (`inverter_efficiency`) and
//! their DC side (`inverter_dc_side`: `bus.current`, `power.ac`,
//! `power.loss` and the balance that writes them, [`super::converter`]'s
//! `dc_power_w`, the same balance the Controlled Converter applies).
//!
//! Sources: P. C. Krause, O. Wasynczuk, S. D. Sudhoff, "Analysis of
//! Electric Machinery and Drive Systems", 2nd ed., IEEE Press/Wiley 2002,
//! section 3.3 (the instantaneous power of a three-phase circuit,
//! P = vas ias + vbs ibs + vcs ics); conservation of energy across a lossy
//! two-port, the efficiency applied in the direction of power flow (IMPACT summary
//! section 7, Controlled Converter); P = V I on the DC bus.

use fmu_runtime::{BlockError, Equation};

/// Instantaneous power into a three-phase load (or out of a three-phase
/// source, with the currents taken the other way): va ia + vb ib + vc ic
/// (Krause, Wasynczuk, Sudhoff 2002, section 3.3). Valid for any waveform,
/// balanced or not; with no neutral connection the currents sum to zero
/// and a voltage common to the three phases carries no power.
#[inline]
pub fn three_phase_power_w(va_v: f64, vb_v: f64, vc_v: f64, ia_a: f64, ib_a: f64, ic_a: f64) -> f64 {
    va_v * ia_a + vb_v * ib_a + vc_v * ic_a
}

/// An inverter makes its AC voltages from the DC bus: at or below 0 V it
/// has none to switch, and the bus current P / V has no finite value. An
/// error naming `bus.voltage` and its value.
#[inline]
pub fn check_bus_voltage(bus_voltage_v: f64) -> Result<(), BlockError> {
    if bus_voltage_v > 0.0 { Ok(()) } else { Err(bus_voltage_error(bus_voltage_v)) }
}

#[cold]
fn bus_voltage_error(bus_voltage_v: f64) -> BlockError {
    BlockError::Physics {
        variable: "bus.voltage",
        value: bus_voltage_v,
        reason: "an inverter needs a DC bus above 0 V: it switches its AC voltages from the bus and draws \
                 bus.current = P / bus.voltage from it (connect bus.voltage to the block that holds the bus)",
    }
}

fmu_runtime::variable_group! {
    /// The load currents of an inverter (PwmInverter, LineCommutatedInverter).
    pub(crate) group load_currents {
        /// Phase a load current, out of the inverter into the load
        #[input(name = "ia", unit = "A")]
        ia_a: f64 = 0.0,
        /// Phase b load current, out of the inverter into the load
        #[input(name = "ib", unit = "A")]
        ib_a: f64 = 0.0,
        /// Phase c load current, out of the inverter into the load
        #[input(name = "ic", unit = "A")]
        ic_a: f64 = 0.0,
    }
}

fmu_runtime::variable_group! {
    /// The constant efficiency of an inverter (the Controlled Converter's default).
    pub(crate) group inverter_efficiency {
        /// Constant efficiency between the DC bus and the AC side, applied in the direction of power flow
        #[parameter(name = "efficiency", unit = "1", min = 0.0, max = 1.0)]
        efficiency: f64 = crate::electrical::converter::EFFICIENCY,
    }
    impl {
        /// The efficiency in (0, 1] ([`crate::efficiency::check_efficiency`]).
        fn check_inverter(&self) -> Result<(), fmu_runtime::BlockError> {
            crate::electrical::converter::check_efficiency("efficiency", self.efficiency)
        }
    }
}

fmu_runtime::variable_group! {
    /// The DC side of an inverter: what it draws from the bus for the AC
    /// power it delivers; `inputs` is what they depend on in each block.
    pub(crate) group inverter_dc_side(inputs) {
        /// Current drawn from the DC bus (negative while the inverter feeds the bus)
        #[output(name = "bus.current", unit = "A")]
        #[depends $inputs]
        bus_current_a: f64 = 0.0,
        /// Power delivered to the three-phase load, va ia + vb ib + vc ic (negative: the load feeds power back)
        #[output(name = "power.ac", unit = "W", display_unit = "kW")]
        #[depends $inputs]
        power_ac_w: f64 = 0.0,
        /// Power lost in the inverter, bus.voltage * bus.current - power.ac (>= 0)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends $inputs]
        power_loss_w: f64 = 0.0,
    }
    impl {
        /// The DC side for the AC power `ac_power_w` delivered to the load:
        /// P_dc through the efficiency in the direction of flow
        /// ([`crate::electrical::converter::dc_power_w`]), bus.current =
        /// P_dc / bus.voltage. A bus at or below 0 V (an error at the next
        /// step, [`crate::electrical::three_phase::check_bus_voltage`]) draws
        /// nothing here, so no output is ever NaN. `bus_voltage_v` and
        /// `efficiency` are the block's (its bus port, [`inverter_efficiency`]).
        #[inline]
        fn draw_from_bus(&mut self, ac_power_w: f64, bus_voltage_v: f64, efficiency: f64) {
            self.power_ac_w = ac_power_w;
            if bus_voltage_v > 0.0 {
                let dc_power_w = crate::electrical::converter::dc_power_w(ac_power_w, efficiency);
                self.bus_current_a = dc_power_w / bus_voltage_v;
                self.power_loss_w = dc_power_w - ac_power_w;
            } else {
                self.bus_current_a = 0.0;
                self.power_loss_w = 0.0;
            }
        }

        /// Nothing drawn from the bus, whatever the AC side does.
        #[inline]
        fn draw_nothing(&mut self, ac_power_w: f64) {
            self.power_ac_w = ac_power_w;
            self.bus_current_a = 0.0;
            self.power_loss_w = 0.0;
        }
    }
}

pub const EQ_THREE_PHASE_POWER: Equation = Equation {
    text: "power.ac = va ia + vb ib + vc ic",
    source: "Krause, Wasynczuk, Sudhoff, Analysis of Electric Machinery and Drive Systems, 2nd ed. (2002), \
             section 3.3 (instantaneous power of a three-phase circuit)",
};
pub const EQ_INVERTER_BALANCE: Equation = Equation {
    text: "P_dc = power.ac / efficiency while the bus feeds the load (power.ac > 0), P_dc = efficiency * power.ac \
           while the load feeds the bus; bus.current = P_dc / bus.voltage; power.loss = P_dc - power.ac",
    source: "IMPACT summary section 7 (Controlled Converter: constant efficiency); conservation of energy across a lossy \
             two-port, the efficiency applied in the direction of power flow; P = V I on the DC bus",
};
pub const EQ_DEAD_BUS: Equation = Equation {
    text: "bus.voltage <= 0 at a communication step: an error naming bus.voltage and its value",
    source: "definition: an inverter switches its AC voltages from the DC bus, and bus.current = P_dc / \
             bus.voltage has no finite value at 0 V",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_balanced_sinusoidal_set_carries_three_halves_of_the_peak_product() {
        // va = V cos(th), ia = I cos(th - phi), ...: P = 3/2 V I cos(phi) at every angle.
        let (v, i, phi) = (320.0, 150.0, 0.4);
        for k in 0..24 {
            let th = k as f64 * 0.37;
            let shift = 2.0 * std::f64::consts::PI / 3.0;
            let p = three_phase_power_w(
                v * th.cos(),
                v * (th - shift).cos(),
                v * (th + shift).cos(),
                i * (th - phi).cos(),
                i * (th - shift - phi).cos(),
                i * (th + shift - phi).cos(),
            );
            assert!((p - 1.5 * v * i * phi.cos()).abs() < 1e-9 * v * i, "{k}: {p}");
        }
    }

    #[test]
    fn a_dead_bus_is_an_error_naming_the_variable_and_its_value() {
        assert!(check_bus_voltage(1e-300).is_ok());
        let e = check_bus_voltage(0.0).unwrap_err().to_string();
        assert!(e.starts_with("\"bus.voltage\" = 0: an inverter needs a DC bus above 0 V"), "{e}");
        let e = check_bus_voltage(-12.5).unwrap_err().to_string();
        assert!(e.starts_with("\"bus.voltage\" = -12.5"), "{e}");
    }
}
