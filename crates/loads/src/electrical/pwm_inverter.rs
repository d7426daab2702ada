//! Three-Phase, Pulse-Width Modulated, Voltage-Source Inverter (IMPACT
//! Toolbox v3.00, IMPACT summary section 7): the averaged model of a sine-PWM
//! IGBT bridge. Each phase applies its reference voltage up to half the DC
//! bus voltage (the leg's pole voltage against the DC midpoint); the load
//! currents are inputs, and the bus current follows from the power balance
//! through a constant efficiency ([`super::three_phase`], shared with the
//! Line-Commutated Inverter). Switching is instantaneous and its harmonics
//! are neglected. No rectifier mode: when the load would feed power back,
//! the inverter passes none to the bus (bus.current 0, a warning once).

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use super::three_phase;

block_variables! {
    /// Averaged sine-PWM voltage-source inverter: references limited to ±bus.voltage/2, bus current by power balance.
    pub struct PwmInverter {
        /// Phase a reference voltage (against the DC midpoint), from the controller
        #[input(name = "va.reference", unit = "V")]
        va_reference_v: f64 = 0.0,
        /// Phase b reference voltage
        #[input(name = "vb.reference", unit = "V")]
        vb_reference_v: f64 = 0.0,
        /// Phase c reference voltage
        #[input(name = "vc.reference", unit = "V")]
        vc_reference_v: f64 = 0.0,
        // ia, ib, ic
        use crate::electrical::three_phase::load_currents;
        /// DC bus voltage, from the block that holds it (must be > 0)
        #[input(name = "bus.voltage", unit = "V", min = 0.0)]
        bus_voltage_v: f64 = 600.0,

        // efficiency
        use crate::electrical::three_phase::inverter_efficiency;

        /// Phase a voltage applied to the load: va.reference limited to ±bus.voltage/2
        #[output(name = "va", unit = "V")]
        #[depends(va_reference_v, bus_voltage_v)]
        va_v: f64 = 0.0,
        /// Phase b voltage applied to the load: vb.reference limited to ±bus.voltage/2
        #[output(name = "vb", unit = "V")]
        #[depends(vb_reference_v, bus_voltage_v)]
        vb_v: f64 = 0.0,
        /// Phase c voltage applied to the load: vc.reference limited to ±bus.voltage/2
        #[output(name = "vc", unit = "V")]
        #[depends(vc_reference_v, bus_voltage_v)]
        vc_v: f64 = 0.0,
        /// True while a reference is beyond ±bus.voltage/2 and is limited to it
        #[output(name = "saturated")]
        #[depends(va_reference_v, vb_reference_v, vc_reference_v, bus_voltage_v)]
        saturated: bool = false,
        // bus.current, power.ac, power.loss
        use crate::electrical::three_phase::inverter_dc_side {
            inputs: (va_reference_v, vb_reference_v, vc_reference_v, ia_a, ib_a, ic_a, bus_voltage_v)
        };
        /// True while the load would feed power back (power.ac < 0): no rectifier mode, bus.current is 0
        #[output(name = "feedback.blocked")]
        #[depends(va_reference_v, vb_reference_v, vc_reference_v, ia_a, ib_a, ic_a, bus_voltage_v)]
        feedback_blocked: bool = false,

        /// True once the feedback warning has been sent
        #[local(name = "feedback.warned")]
        feedback_warned: bool = false,
    }
}

impl PwmInverter {
    /// The phase voltages the bridge applies and whether any reference was
    /// limited: each reference clamped to ±V/2, V = max(bus.voltage, 0).
    #[inline]
    fn applied_voltages_v(&self) -> ([f64; 3], bool) {
        let limit_v = 0.5 * self.bus_voltage_v.max(0.0);
        let references_v = [self.va_reference_v, self.vb_reference_v, self.vc_reference_v];
        let saturated = references_v.iter().any(|r| r.abs() > limit_v);
        (references_v.map(|r| r.clamp(-limit_v, limit_v)), saturated)
    }

    /// power.ac for the applied voltages and the load currents.
    #[inline]
    fn load_power_w(voltages_v: [f64; 3], ia_a: f64, ib_a: f64, ic_a: f64) -> f64 {
        three_phase::three_phase_power_w(voltages_v[0], voltages_v[1], voltages_v[2], ia_a, ib_a, ic_a)
    }
}

const EQ_LIMIT: Equation = Equation {
    text: "vx = min(max(vx.reference, -bus.voltage / 2), bus.voltage / 2) for x = a, b, c; saturated = \
           |vx.reference| > bus.voltage / 2 for any x",
    source: "Mohan, Undeland, Robbins, Power Electronics, 3rd ed. (2003), chapter 8 (sinusoidal PWM: the \
             averaged pole voltage of a leg is m * V_dc / 2 in the linear range |m| <= 1; overmodulation ends at the \
             square wave's +-V_dc / 2); IMPACT summary section 7 (harmonics neglected, instantaneous switching)",
};
const EQ_NO_RECTIFIER: Equation = Equation {
    text: "feedback.blocked = power.ac < 0; while feedback.blocked: bus.current = 0, power.loss = 0",
    source: "IMPACT summary section 7 (the PWM inverter does not allow rectifier-mode operation)",
};

impl Block for PwmInverter {
    const IDENTIFIER: &'static str = "PwmInverter";
    const DESCRIPTION: &'static str = "Three-phase PWM voltage-source inverter: references limited to +-bus.voltage/2, bus current from the power balance, no rectifier mode";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Three-Phase, Pulse-Width Modulated, Voltage-Source Inverter",
        purpose: "An IGBT bridge that makes three AC phase voltages from a DC bus by pulse-width modulation, in \
            its averaged form: each phase applies its reference voltage (against the DC midpoint) as long as it \
            is within half the bus voltage, and is limited to +-bus.voltage/2 beyond (saturated true). The load \
            currents are inputs (from the machine or load the inverter feeds), and the inverter draws from the \
            DC bus the current that the AC power va ia + vb ib + vc ic takes through a constant efficiency. \
            Switching is instantaneous and its higher harmonics are neglected. No rectifier mode: when the load \
            would feed power back, the inverter passes none to the bus (bus.current 0, feedback.blocked true, a \
            warning through the logger once). Bus convention: bus.voltage in from the block that holds it, \
            bus.current out, positive drawing; a bus at or below 0 V is an error.",
        equations: &[
            EQ_LIMIT,
            three_phase::EQ_THREE_PHASE_POWER,
            three_phase::EQ_INVERTER_BALANCE,
            EQ_NO_RECTIFIER,
            three_phase::EQ_DEAD_BUS,
        ],
        default_data: "Efficiency 0.97 (the Controlled Converter's: a notional IGBT bridge of a ~150 kW traction \
            drive at its rated point); bus.voltage 600 V (the notional main bus), so the phase voltages are \
            limited to +-300 V. Made up for this project, not measured data.",
        limitations: "Averaged (no ripple, no harmonics, no dead time); sine-PWM's limit V_dc / 2 per phase, so a \
            balanced set reaches V_dc / 2 peak before saturating (space-vector or third-harmonic modulation would \
            reach V_dc / sqrt(3)); constant efficiency. The power a load feeds back is not passed to the bus (the \
            IMPACT summary's no rectifier mode), so the balance bus.voltage * bus.current = power.ac + power.loss holds only \
            while power.ac >= 0. The feedback warning is sent once per run.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_inverter()
    }

    fn initialize(&mut self, _: &()) {
        self.feedback_warned = false;
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        three_phase::check_bus_voltage(self.bus_voltage_v)?;
        if !self.feedback_warned {
            let (voltages_v, _) = self.applied_voltages_v();
            let ac_power_w = Self::load_power_w(voltages_v, self.ia_a, self.ib_a, self.ic_a);
            if ac_power_w < 0.0 {
                self.feedback_warned = true;
                log.warning(format_args!(
                    "{}: the load would feed {} W back into the DC bus at t = {time} s (va ia + vb ib + vc ic < 0); \
                     a PWM voltage-source inverter has no rectifier mode, so bus.current is 0 while \
                     feedback.blocked is true (warned once)",
                    Self::IDENTIFIER,
                    -ac_power_w
                ));
            }
        }
        Ok(())
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let (voltages_v, saturated) = self.applied_voltages_v();
        [self.va_v, self.vb_v, self.vc_v] = voltages_v;
        self.saturated = saturated;
        let ac_power_w = Self::load_power_w(voltages_v, self.ia_a, self.ib_a, self.ic_a);
        self.feedback_blocked = ac_power_w < 0.0;
        if self.feedback_blocked {
            self.draw_nothing(ac_power_w);
        } else {
            self.draw_from_bus(ac_power_w, self.bus_voltage_v, self.efficiency);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, WarningCount, assert_close};

    type P = Harness<PwmInverter>;

    const SHIFT: f64 = 2.0 * std::f64::consts::PI / 3.0;

    fn set_balanced(p: &mut P, v: f64, i: f64, th: f64, phi: f64) {
        for (k, x) in ["a", "b", "c"].iter().enumerate() {
            let offset = -(k as f64) * SHIFT;
            p.set(&format!("v{x}.reference"), v * (th + offset).cos());
            p.set(&format!("i{x}"), i * (th + offset - phi).cos());
        }
    }

    #[test]
    fn within_the_limit_the_references_pass_and_the_bus_pays_p_over_eta() {
        let mut p = P::init(&[]);
        set_balanced(&mut p, 250.0, 300.0, 0.3, 0.2);
        p.step(0.01);
        assert_eq!(p.get("va"), 250.0 * 0.3f64.cos());
        assert!(!p.get_bool("saturated") && !p.get_bool("feedback.blocked"));
        let p_ac = 1.5 * 250.0 * 300.0 * 0.2f64.cos();
        assert_close(p.get("power.ac"), p_ac, 1e-12);
        assert_close(p.get("bus.current"), p_ac / 0.97 / 600.0, 1e-12);
        assert_close(p.get("power.loss"), p_ac * (1.0 / 0.97 - 1.0), 1e-9);
        assert!((600.0 * p.get("bus.current") - p.get("power.ac") - p.get("power.loss")).abs() < 1e-9 * p_ac);
    }

    #[test]
    fn beyond_half_the_bus_voltage_each_phase_is_limited_exactly() {
        let mut p = P::init(&[("va.reference", 400.0), ("vb.reference", -299.0), ("vc.reference", -301.0)]);
        assert_eq!((p.get("va"), p.get("vb"), p.get("vc")), (300.0, -299.0, -300.0));
        assert!(p.get_bool("saturated"));
        p.set("bus.voltage", 802.0);
        assert_eq!((p.get("va"), p.get("vb"), p.get("vc")), (400.0, -299.0, -301.0));
        assert!(!p.get_bool("saturated"));
        // Exactly at the limit: applied, not saturated.
        p.set("va.reference", 401.0);
        assert_eq!(p.get("va"), 401.0);
        assert!(!p.get_bool("saturated"));
    }

    #[test]
    fn a_load_feeding_back_draws_nothing_and_is_said_once() {
        let mut p = P::init(&[]);
        let mut log = WarningCount::default();
        set_balanced(&mut p, 200.0, 100.0, 0.0, 2.5);
        p.step_logged(0.01, &mut log);
        assert!(p.get_bool("feedback.blocked"));
        assert!(p.get("power.ac") < 0.0);
        assert_eq!((p.get("bus.current"), p.get("power.loss")), (0.0, 0.0));
        p.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(
            log.messages[0].starts_with("PwmInverter: the load would feed")
                && log.messages[0].contains("no rectifier mode")
        );
        // Motoring again: drawing, no new warning.
        set_balanced(&mut p, 200.0, 100.0, 0.0, 0.5);
        p.step_logged(0.01, &mut log);
        assert!(!p.get_bool("feedback.blocked") && p.get("bus.current") > 0.0);
        assert_eq!(log.warnings, 1);
    }

    #[test]
    fn a_dead_bus_is_an_error_naming_bus_voltage_and_never_nan() {
        let mut p = P::init(&[("va.reference", 100.0), ("ia", 50.0)]);
        p.set("bus.voltage", 0.0);
        assert_eq!((p.get("va"), p.get("bus.current")), (0.0, 0.0));
        let e = p.step_err(0.01);
        assert!(e.contains("\"bus.voltage\" = 0: an inverter needs a DC bus above 0 V"), "{e}");
        let mut p = P::init(&[("bus.voltage", -5.0)]);
        let e = p.step_err(0.01);
        assert!(e.contains("\"bus.voltage\" = -5"), "{e}");
    }

    #[test]
    fn bad_efficiencies_are_refused_with_their_names() {
        let e = P::init_err_with(&[("efficiency", Value::Real(0.0))]);
        assert!(e.contains("\"efficiency\" = 0 is invalid"), "{e}");
        P::init(&[("efficiency", 1.0)]);
    }
}
