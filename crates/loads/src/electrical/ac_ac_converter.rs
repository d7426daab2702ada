//! AC to AC Converter (IMPACT Toolbox v3.00 summary, section 7): a solid-state
//! converter or iron transformer changing the voltage between two balanced
//! three-phase AC buses, modelled as a power transformer with an efficiency
//! that accounts for the direction of power flow, both buses at unity power
//! factor. The sibling of the DC to DC Converter: the ports, the balance and
//! the dead-bus rule are [`super::converter`]'s `two_bus_converter` group;
//! only P = sqrt(3) V I at the terminals is its own.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use super::converter;

/// Default efficiency: 0.97, a notional three-phase transformer (or
/// solid-state AC-AC converter) of a few tens of kW at its rated point.
pub const EFFICIENCY: f64 = 0.97;
/// Default high-bus voltage: 400 V rms line-to-line, about the largest an
/// inverter on the notional 600 V DC bus makes with space-vector PWM
/// (600 V / sqrt(2) = 424 V in the linear range, less a margin).
pub const HIGH_VOLTAGE_V: f64 = 400.0;
/// Default low-bus voltage: 208 V rms line-to-line, the 120/208 V, 60 Hz
/// export power of tactical vehicles and generator sets (MIL-STD-1332).
pub const LOW_VOLTAGE_V: f64 = 208.0;

block_variables! {
    /// Power moved between two three-phase AC buses at unity power factor.
    pub struct AcAcConverter {
        use crate::electrical::converter::two_bus_converter {
            high_voltage_doc: "Rms line-to-line voltage of the high AC bus, from the block that holds it",
            high_voltage: (crate::electrical::ac_ac_converter::HIGH_VOLTAGE_V),
            low_voltage_doc: "Rms line-to-line voltage of the low AC bus, from the block that holds it",
            low_voltage: (crate::electrical::ac_ac_converter::LOW_VOLTAGE_V),
            efficiency: (crate::electrical::ac_ac_converter::EFFICIENCY),
            high_current_doc: "Rms line current drawn from the high bus, in phase with its voltage (negative: feeding it)",
            low_current_doc: "Rms line current drawn from the low bus, in phase with its voltage (negative: feeding it)",
        };
    }
}

const EQ_CURRENTS: Equation = Equation {
    text: "high.current = P_high / (sqrt(3) high.voltage); low.current = -P_low / (sqrt(3) low.voltage) \
           (rms line currents, each drawn from its bus)",
    source: "P = sqrt(3) V_LL I_L cos(phi) for a balanced three-phase load, V_LL rms line-to-line, I_L rms line \
             current, cos(phi) = 1 (J. Grainger, W. Stevenson, Power System Analysis, McGraw-Hill 1994, section \
             2.9); IMPACT summary section 7 (AC to AC Converter: both buses at a power factor of 1)",
};

impl Block for AcAcConverter {
    const IDENTIFIER: &'static str = "AcAcConverter";
    const DESCRIPTION: &'static str = "AC to AC converter: commanded power moved between two three-phase AC buses at \
        unity power factor with an efficiency in the direction of flow";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "AC to AC Converter",
        purpose: "A solid-state converter or conventional iron transformer changing the voltage between two \
            balanced three-phase AC buses, modelled as a power transformer with a constant efficiency applied in \
            the direction of power flow, with the same sign convention as the DC to DC Converter: \
            power.command is the power drawn from the sending bus, positive from the high bus to the low bus, \
            negative back, and the receiving bus gets efficiency times as much. Voltages are rms line-to-line, \
            currents rms line currents, both buses at a power factor of 1, so P = sqrt(3) V I on each; each \
            current is drawn from its bus (negative on the receiving bus). The controller that sends \
            power.command must keep the bus voltages in their ranges.",
        equations: &[converter::EQ_TWO_BUS_BALANCE, EQ_CURRENTS, converter::EQ_TWO_BUS_BLOCKED],
        default_data: "Efficiency 0.97 (a notional transformer of a few tens of kW); high.voltage 400 V rms \
            line-to-line (an inverter on the notional 600 V DC bus), low.voltage 208 V (the 120/208 V export power \
            of MIL-STD-1332) as start values. Made up for this project, not measured data.",
        limitations: "Unity power factor on both buses (no reactive power, no phase shift), balanced phases, \
            constant efficiency, no frequency change modelled (frequency is not a port), no rating; averaged. \
            While a bus is at or below 0 V a nonzero command moves no power (both currents 0, `blocked` true, a \
            warning through the logger once).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_two_bus()
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        self.warn_when_blocked(time, log);
        Ok(())
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        // both buses balanced three-phase at unity power factor: P = sqrt(3) V I.
        self.transfer(converter::THREE_PHASE_WATTS_PER_VOLT_AMPERE);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, WarningCount, assert_close};

    type A = Harness<AcAcConverter>;

    const SQRT_3: f64 = 1.732_050_807_568_877_2;

    /// In = out + loss with P = sqrt(3) V I on each bus, to 1e-9 of the power moved.
    fn assert_balanced(a: &mut A) {
        let p_high = SQRT_3 * a.get("high.voltage") * a.get("high.current");
        let p_low = SQRT_3 * a.get("low.voltage") * a.get("low.current");
        let scale = a.get("power.command").abs().max(1e-300);
        assert!((p_high + p_low - a.get("power.loss")).abs() <= 1e-9 * scale);
        assert!(a.get("power.loss") >= 0.0);
    }

    #[test]
    fn the_constant_is_sqrt_3() {
        assert_eq!(SQRT_3, 3f64.sqrt());
        assert_eq!(converter::THREE_PHASE_WATTS_PER_VOLT_AMPERE, 3f64.sqrt());
    }

    #[test]
    fn rms_line_currents_at_unity_power_factor_in_both_directions() {
        let mut a = A::init(&[("power.command", 20_000.0)]);
        assert_close(a.get("high.current"), 20_000.0 / (SQRT_3 * 400.0), 1e-15);
        assert_close(a.get("low.current"), -0.97 * 20_000.0 / (SQRT_3 * 208.0), 1e-15);
        assert_close(a.get("power.loss"), 0.03 * 20_000.0, 1e-12);
        assert_balanced(&mut a);
        a.set("power.command", -15_000.0);
        assert_close(a.get("low.current"), 15_000.0 / (SQRT_3 * 208.0), 1e-15);
        assert_close(a.get("high.current"), -0.97 * 15_000.0 / (SQRT_3 * 400.0), 1e-15);
        assert_balanced(&mut a);
    }

    #[test]
    fn the_balance_holds_to_1e_9_over_a_sweep() {
        let mut a = A::init(&[("efficiency", 0.9)]);
        for p in [-2.0e5, -3.3, 0.0, 1e-3, 5.0e4] {
            for (vh, vl) in [(400.0, 208.0), (4160.0, 480.0), (1e-2, 1e-2)] {
                a.set("power.command", p);
                a.set("high.voltage", vh);
                a.set("low.voltage", vl);
                a.step(0.01);
                assert_balanced(&mut a);
                assert_close(a.get("power.loss"), 0.1 * p.abs(), 1e-12);
            }
        }
    }

    #[test]
    fn a_dead_bus_moves_nothing_and_bad_efficiency_is_refused() {
        let mut a = A::init(&[("power.command", -1000.0), ("high.voltage", 0.0)]);
        let mut log = WarningCount::default();
        a.step_logged(0.01, &mut log);
        assert!(a.get_bool("blocked"));
        assert_eq!((a.get("high.current"), a.get("low.current"), a.get("power.loss")), (0.0, 0.0, 0.0));
        assert_eq!(log.warnings, 1);
        assert!(log.messages[0].starts_with("AcAcConverter: power.command = -1000 W"), "{:?}", log.messages);
        let e = A::init_err(&[("efficiency", 0.0)]);
        assert!(e.contains("\"efficiency\" = 0 is invalid"), "{e}");
    }
}
