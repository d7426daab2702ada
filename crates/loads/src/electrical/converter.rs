//! The power balance of a converter with a constant efficiency, shared by
//! the Controlled Converter and by every DC-current machine controller
//! (which must invert exactly the balance the converter applies).
//!
//! Sources: IMPACT summary section 7 ("Controlled Converter": full-bridge
//! inverter/rectifier hardware with a constant efficiency); conservation of
//! energy across a lossy two-port: the power leaving is the efficiency times
//! the power entering, in the direction the power flows. Space-vector PWM's
//! linear range, a peak phase voltage of up to V_dc / sqrt(3) (N. Mohan,
//! T. Undeland, W. Robbins, "Power Electronics", 3rd ed., Wiley 2003,
//! section 8-6-3; Krause, Wasynczuk, Sudhoff, "Analysis of Electric
//! Machinery and Drive Systems", 2nd ed., section 12.9).

use fmu_runtime::{BlockError, Equation};

/// Default converter efficiency: 0.97, a notional IGBT full bridge of a
/// ~150 kW traction drive at its rated point.
pub const EFFICIENCY: f64 = 0.97;
/// Default largest modulation, as a fraction of space-vector PWM's linear
/// range V_dc / sqrt(3): 0.95 leaves a margin for dead time and control.
pub const MODULATION_MAX: f64 = 0.95;

/// The largest peak phase voltage the converter applies from the bus:
/// modulationMax * V_dc / sqrt(3) (space-vector PWM, linear range).
#[inline]
pub fn voltage_limit_v(modulation_max: f64, bus_voltage_v: f64) -> f64 {
    modulation_max * bus_voltage_v.max(0.0) / 3f64.sqrt()
}

/// Power drawn from the DC bus when the machine side takes `machine_power_w`
/// (negative: the machine feeds the converter): P / eta while the bus
/// feeds the machine, eta P while the machine feeds the bus.
#[inline]
pub fn dc_power_w(machine_power_w: f64, efficiency: f64) -> f64 {
    if machine_power_w > 0.0 { machine_power_w / efficiency } else { machine_power_w * efficiency }
}

/// The inverse of [`dc_power_w`]: the machine-side power that draws
/// `dc_power_w` from the bus.
#[inline]
pub fn machine_power_w(dc_power_w: f64, efficiency: f64) -> f64 {
    if dc_power_w > 0.0 { dc_power_w * efficiency } else { dc_power_w / efficiency }
}

pub use crate::efficiency::check_efficiency;

/// A modulation limit in (0, 1] of the linear range.
pub fn check_modulation(name: &'static str, modulation_max: f64) -> Result<(), BlockError> {
    if modulation_max > 0.0 && modulation_max <= 1.0 {
        Ok(())
    } else {
        Err(BlockError::InvalidParameter {
            name,
            value: modulation_max,
            reason: "must be in (0, 1] of space-vector PWM's linear range V_dc / sqrt(3)",
        })
    }
}

/// What a two-bus converter (DcDcConverter, AcAcConverter) moves for its
/// `power.command` P, the power drawn from the sending bus (positive from
/// the high bus to the low bus, negative back): the power drawn from the
/// high bus and the power delivered into the low bus. The efficiency is
/// applied in the direction of flow: (P, eta P) when P > 0, (eta P, P)
/// when P < 0, so the loss (1 - eta) |P| is never negative. The same
/// balance as the machine side's ([`dc_power_w`], [`machine_power_w`]),
/// with the high bus in the role of the DC bus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoBusPowers {
    /// Power drawn from the high bus (negative: delivered into it).
    pub from_high_w: f64,
    /// Power delivered into the low bus (negative: drawn from it).
    pub into_low_w: f64,
}

impl TwoBusPowers {
    #[inline]
    pub fn of(power_command_w: f64, efficiency: f64) -> TwoBusPowers {
        if power_command_w > 0.0 {
            // High bus sending: it gives P, the low bus receives eta P.
            TwoBusPowers { from_high_w: power_command_w, into_low_w: machine_power_w(power_command_w, efficiency) }
        } else {
            // Low bus sending: it gives |P|, the high bus receives eta |P|.
            TwoBusPowers { from_high_w: dc_power_w(power_command_w, efficiency), into_low_w: power_command_w }
        }
    }

    /// Power lost in the converter: drawn minus delivered, (1 - eta) |P| >= 0.
    #[inline]
    pub fn loss_w(&self) -> f64 {
        self.from_high_w - self.into_low_w
    }
}

/// P = k V I on a DC bus: k = 1.
pub const DC_WATTS_PER_VOLT_AMPERE: f64 = 1.0;
/// P = k V I on a balanced three-phase bus at unity power factor, V the rms
/// line-to-line voltage and I the rms line current: k = sqrt(3).
pub const THREE_PHASE_WATTS_PER_VOLT_AMPERE: f64 = 1.732_050_807_568_877_2;

fmu_runtime::variable_group! {
    /// The ports, the efficiency and the outputs of a converter between two
    /// buses (DcDcConverter, AcAcConverter): the siblings differ only in what
    /// their voltages and currents are (the `*_doc` slots), the default
    /// voltages (`high_voltage`, `low_voltage`) and efficiency
    /// (`efficiency`), and k in P = k V I (the argument of `transfer`).
    pub(crate) group two_bus_converter(
        high_voltage_doc, high_voltage, low_voltage_doc, low_voltage, efficiency,
        high_current_doc, low_current_doc
    ) {
        /// Power drawn from the sending bus: from the high bus to the low bus when positive, back when negative
        #[input(name = "power.command", unit = "W", display_unit = "kW")]
        power_command_w: f64 = 0.0,
        #[doc = $high_voltage_doc]
        #[input(name = "high.voltage", unit = "V", min = 0.0)]
        high_voltage_v: f64 = $high_voltage,
        #[doc = $low_voltage_doc]
        #[input(name = "low.voltage", unit = "V", min = 0.0)]
        low_voltage_v: f64 = $low_voltage,

        /// Constant efficiency, applied in the direction of power flow (the receiving bus gets efficiency * |power.command|)
        #[parameter(name = "efficiency", unit = "1", min = 0.0, max = 1.0)]
        efficiency: f64 = $efficiency,

        #[doc = $high_current_doc]
        #[output(name = "high.current", unit = "A")]
        #[depends(power_command_w, high_voltage_v, low_voltage_v)]
        high_current_a: f64 = 0.0,
        #[doc = $low_current_doc]
        #[output(name = "low.current", unit = "A")]
        #[depends(power_command_w, high_voltage_v, low_voltage_v)]
        low_current_a: f64 = 0.0,
        /// Power lost in the converter, (1 - efficiency) |power.command| (>= 0 in both directions)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(power_command_w, high_voltage_v, low_voltage_v)]
        power_loss_w: f64 = 0.0,
        /// True while power.command is not 0 and a bus is at or below 0 V: no power is moved, no current drawn
        #[output(name = "blocked")]
        #[depends(power_command_w, high_voltage_v, low_voltage_v)]
        blocked: bool = false,

        /// True once the blocked warning has been sent (re-armed when both buses are up again)
        #[local(name = "blocked.warned")]
        blocked_warned: bool = false,
    }
    impl {
        /// Whether the commanded power cannot move: a bus at or below 0 V
        /// carries no current (and P / V has no finite value).
        #[inline]
        fn transfer_blocked(&self) -> bool {
            self.power_command_w != 0.0 && !(self.high_voltage_v > 0.0 && self.low_voltage_v > 0.0)
        }

        /// The currents and the loss of `power.command` through the
        /// efficiency ([`crate::electrical::converter::TwoBusPowers`]), each
        /// current the power on its bus over k V, k = `watts_per_volt_ampere`
        /// (P = k V I): each drawn from its bus, so the receiving side's is
        /// negative. Nothing moves while [`Self::transfer_blocked`].
        #[inline]
        fn transfer(&mut self, watts_per_volt_ampere: f64) {
            self.blocked = self.transfer_blocked();
            if self.blocked || self.power_command_w == 0.0 {
                self.high_current_a = 0.0;
                self.low_current_a = 0.0;
                self.power_loss_w = 0.0;
                return;
            }
            let powers = crate::electrical::converter::TwoBusPowers::of(self.power_command_w, self.efficiency);
            // Both voltages > 0 here (not blocked): the divisions are defined.
            self.high_current_a = powers.from_high_w / (watts_per_volt_ampere * self.high_voltage_v);
            self.low_current_a = -powers.into_low_w / (watts_per_volt_ampere * self.low_voltage_v);
            self.power_loss_w = powers.loss_w();
        }

        /// Says once, through the logger, that the command cannot move
        /// (re-armed when it can again).
        fn warn_when_blocked(&mut self, time: f64, log: &mut dyn fmu_runtime::Log) {
            let blocked = self.transfer_blocked();
            if blocked && !self.blocked_warned {
                log.warning(format_args!(
                    "{}: power.command = {} W cannot move between high.voltage = {} V and low.voltage = {} V at \
                     t = {time} s: a bus at or below 0 V carries no current, so no power is moved (both currents \
                     0) until both buses are above 0 V",
                    <Self as fmu_runtime::Block>::IDENTIFIER,
                    self.power_command_w,
                    self.high_voltage_v,
                    self.low_voltage_v
                ));
            }
            self.blocked_warned = blocked;
        }

        /// The efficiency in (0, 1] ([`crate::electrical::converter::check_efficiency`]).
        fn check_two_bus(&self) -> Result<(), fmu_runtime::BlockError> {
            crate::electrical::converter::check_efficiency("efficiency", self.efficiency)
        }
    }
}

pub const EQ_TWO_BUS_BALANCE: Equation = Equation {
    text: "P = power.command; P > 0 (high bus sending): P_high = P, P_low = efficiency * P; P < 0 (low bus \
           sending): P_low = P, P_high = efficiency * P; power.loss = P_high - P_low = (1 - efficiency) |P| \
           (P_high drawn from the high bus, P_low delivered into the low bus)",
    source: "IMPACT summary section 7 (DC to DC and AC to AC Converter: a power transformer with an efficiency that accounts \
             for the direction of power flow); conservation of energy across a lossy two-port",
};
pub const EQ_TWO_BUS_BLOCKED: Equation = Equation {
    text: "blocked = (power.command != 0 and (high.voltage <= 0 or low.voltage <= 0)); while blocked: \
           high.current = low.current = power.loss = 0",
    source: "definition: a bus at or below 0 V can neither give nor take power at a finite current (the IMPACT summary: \
             \"the currents ... may become large as voltages are decreased\")",
};

pub const EQ_VOLTAGE_LIMIT: Equation = Equation {
    text: "vLimit = modulationMax * bus.voltage / sqrt(3) (peak phase voltage, space-vector PWM's linear range)",
    source: "Mohan, Undeland, Robbins, Power Electronics, 3rd ed. (2003), section 8-6-3; Krause, Wasynczuk, \
             Sudhoff, Analysis of Electric Machinery and Drive Systems, 2nd ed. (2002), section 12.9",
};
pub const EQ_BALANCE: Equation = Equation {
    text: "P_dc = P / efficiency while the bus feeds the machine (P > 0), P_dc = efficiency * P while the machine \
           feeds the bus; bus.current = P_dc / bus.voltage",
    source: "IMPACT summary section 7 (Controlled Converter: constant efficiency); conservation of energy across a lossy \
             two-port, the efficiency applied in the direction of power flow",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inverse_balance_is_exact_in_both_directions() {
        for p in [-2.0e5, -1.0, 0.0, 3.5, 1.5e5] {
            for eta in [0.5, 0.97, 1.0] {
                let back = dc_power_w(machine_power_w(p, eta), eta);
                assert!((back - p).abs() <= 1e-15 * p.abs(), "{p} {eta}");
                // The converter never creates power: the bus gives at least
                // what the machine takes, and takes at most what it gives.
                assert!(dc_power_w(p, eta) >= p);
            }
        }
    }

    #[test]
    fn the_voltage_limit_is_the_svpwm_linear_range() {
        assert!((voltage_limit_v(1.0, 600.0) - 346.410_161_513_775_46).abs() < 1e-12);
        assert_eq!(voltage_limit_v(0.95, -10.0), 0.0);
    }
}
