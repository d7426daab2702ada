//! DC to DC Converter (IMPACT Toolbox v3.00 summary, section 7): a solid-state
//! converter between two DC buses, modelled as a power transformer with an
//! efficiency that accounts for the direction of power flow. The power to
//! move is commanded; the currents on each bus follow from the power
//! balance. Its ports, the balance and the dead-bus rule are declared once
//! in [`super::converter`]'s `two_bus_converter` group, shared with the
//! AC to AC Converter.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log};

use super::converter;

/// Default efficiency: 0.93, a notional isolated (dual-active-bridge) DC-DC
/// converter of a few kW between a 600 V main bus and the 28 V vehicle bus
/// (MIL-STD-1275) at its rated point.
pub const EFFICIENCY: f64 = 0.93;
/// Default high-bus voltage: the notional 600 V main DC bus.
pub const HIGH_VOLTAGE_V: f64 = 600.0;
/// Default low-bus voltage: the 28 V vehicle bus of MIL-STD-1275.
pub const LOW_VOLTAGE_V: f64 = 28.0;

block_variables! {
    /// Power moved between two DC buses with a direction-dependent efficiency.
    pub struct DcDcConverter {
        use crate::electrical::converter::two_bus_converter {
            high_voltage_doc: "Voltage of the high DC bus, from the block that holds it",
            high_voltage: (crate::electrical::dc_dc_converter::HIGH_VOLTAGE_V),
            low_voltage_doc: "Voltage of the low DC bus, from the block that holds it",
            low_voltage: (crate::electrical::dc_dc_converter::LOW_VOLTAGE_V),
            efficiency: (crate::electrical::dc_dc_converter::EFFICIENCY),
            high_current_doc: "Current drawn from the high bus (negative while the converter feeds it)",
            low_current_doc: "Current drawn from the low bus (negative while the converter feeds it)",
        };
    }
}

const EQ_CURRENTS: Equation = Equation {
    text: "high.current = P_high / high.voltage; low.current = -P_low / low.voltage \
           (each drawn from its bus: the receiving bus's current is negative)",
    source: "P = V I on a DC bus (definition of electric power); IMPACT summary section 7 (DC to DC Converter: the currents \
             are determined to conserve power)",
};

impl Block for DcDcConverter {
    const IDENTIFIER: &'static str = "DcDcConverter";
    const DESCRIPTION: &'static str =
        "DC to DC converter: commanded power moved between two DC buses with an efficiency in the direction of flow";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "DC to DC Converter",
        purpose: "A solid-state converter that inverts, transforms and rectifies electricity between two DC buses, \
            modelled as a power transformer with a constant efficiency applied in the direction of power flow. \
            power.command is the power drawn from the sending bus: positive from the high bus to the low bus, \
            negative back; the receiving bus gets efficiency times as much. The currents on each bus follow from \
            the power balance at the bus voltages, each drawn from its bus (bus convention: positive drawing, \
            negative feeding), so the receiving bus's current is negative. The switching frequency is taken as \
            high, so there is no ripple. The controller that sends power.command must keep the bus voltages in \
            their ranges: the currents conserve power and grow as the voltages fall.",
        equations: &[converter::EQ_TWO_BUS_BALANCE, EQ_CURRENTS, converter::EQ_TWO_BUS_BLOCKED],
        default_data: "Efficiency 0.93, a notional isolated DC-DC converter of a few kW between the 600 V main \
            bus and the 28 V vehicle bus (MIL-STD-1275) of a ~20 t hybrid-electric tracked vehicle; \
            high.voltage 600 V and low.voltage 28 V as start values. Made up for this project, not measured data.",
        limitations: "Constant efficiency, independent of load, of the direction's magnitude and of the voltage \
            ratio (the IMPACT summary's own limitation); no current or power rating; averaged (no ripple, no dynamics). \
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
        // both buses DC: P = V I.
        self.transfer(converter::DC_WATTS_PER_VOLT_AMPERE);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, WarningCount, assert_close};

    type D = Harness<DcDcConverter>;

    /// In = out + loss at the bus terminals, to 1e-9 of the power moved.
    fn assert_balanced(d: &mut D) {
        let (vh, vl) = (d.get("high.voltage"), d.get("low.voltage"));
        let (ih, il, loss) = (d.get("high.current"), d.get("low.current"), d.get("power.loss"));
        let scale = d.get("power.command").abs().max(1e-300);
        assert!((vh * ih + vl * il - loss).abs() <= 1e-9 * scale, "{vh} {ih} {vl} {il} {loss}");
        assert!(loss >= 0.0);
    }

    #[test]
    fn high_to_low_the_low_bus_receives_eta_p() {
        let mut d = D::init(&[("power.command", 3000.0)]);
        assert_close(d.get("high.current"), 3000.0 / 600.0, 1e-15);
        assert_close(d.get("low.current"), -0.93 * 3000.0 / 28.0, 1e-15);
        assert_close(d.get("power.loss"), 0.07 * 3000.0, 1e-12);
        assert!(!d.get_bool("blocked"));
        assert_balanced(&mut d);
    }

    #[test]
    fn low_to_high_the_high_bus_receives_eta_times_what_the_low_bus_gives() {
        let mut d = D::init(&[("power.command", -2000.0), ("high.voltage", 580.0), ("low.voltage", 27.0)]);
        assert_close(d.get("low.current"), 2000.0 / 27.0, 1e-15);
        assert_close(d.get("high.current"), -0.93 * 2000.0 / 580.0, 1e-15);
        assert_close(d.get("power.loss"), 0.07 * 2000.0, 1e-12);
        assert_balanced(&mut d);
    }

    #[test]
    fn the_balance_holds_to_1e_9_in_both_directions_over_a_sweep() {
        let mut d = D::init(&[("efficiency", 0.81)]);
        for p in [-1.0e5, -4321.5, -1.0, -1e-6, 0.0, 1e-6, 2.5, 777.7, 3.0e5] {
            for (vh, vl) in [(600.0, 28.0), (750.0, 24.0), (1.0e-3, 1.0e-3), (1.0e4, 300.0)] {
                d.set("power.command", p);
                d.set("high.voltage", vh);
                d.set("low.voltage", vl);
                d.step(0.01);
                assert_balanced(&mut d);
                // The sending bus draws, the receiving one is fed.
                assert!(d.get("high.current") * p >= 0.0 && d.get("low.current") * p <= 0.0);
                assert_close(d.get("power.loss"), 0.19 * p.abs(), 1e-12);
            }
        }
    }

    #[test]
    fn a_dead_bus_moves_nothing_and_says_so_once() {
        let mut d = D::init(&[("power.command", 3000.0)]);
        let mut log = WarningCount::default();
        d.set("low.voltage", 0.0);
        d.step_logged(0.01, &mut log);
        assert!(d.get_bool("blocked"));
        assert_eq!((d.get("high.current"), d.get("low.current"), d.get("power.loss")), (0.0, 0.0, 0.0));
        d.set("low.voltage", -5.0);
        d.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(log.messages[0].contains("DcDcConverter: power.command = 3000 W") && log.messages[0].contains("0 V"));
        // Up again: moving, and the warning re-armed.
        d.set("low.voltage", 28.0);
        d.step_logged(0.01, &mut log);
        assert!(!d.get_bool("blocked"));
        assert_close(d.get("high.current"), 5.0, 1e-15);
        d.set("high.voltage", 0.0);
        d.step_logged(0.01, &mut log);
        assert_eq!(log.warnings, 2);
        // No command, nothing to block.
        d.set("power.command", 0.0);
        d.step(0.01);
        assert!(!d.get_bool("blocked"));
        assert_eq!(d.get("high.current"), 0.0);
    }

    #[test]
    fn bad_efficiencies_are_refused_with_their_names() {
        let e = D::init_err_with(&[("efficiency", Value::Real(0.0))]);
        assert!(e.contains("\"efficiency\" = 0 is invalid") && e.contains("(0, 1]"), "{e}");
        let e = D::init_err(&[("efficiency", 1.2)]);
        assert!(e.contains("efficiency"), "{e}");
        D::init(&[("efficiency", 1.0)]);
    }
}
