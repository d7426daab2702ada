//! Stator Flux Orientation DC Current Controller, PM machine (IMPACT
//! Toolbox v3.00, IMPACT summary section 3): PmSfoTorque with the torque command
//! derived from a DC current command through the machine's equations and
//! the Controlled Converter's power balance, so that the chain draws
//! exactly the commanded DC current. Equations in [`crate::pm`] and
//! `loads::electrical::converter`; ports in [`crate::sfo`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation};

use loads::electrical::converter;

use crate::pm;

block_variables! {
    /// The SFO controller commanded by the DC current it should draw.
    pub struct PmSfoDcCurrent {
        use crate::sfo::dc_current_ports;  // busCurrent.command, shaft.speed, bus.voltage

        use crate::sfo::sfo_parameters;  // the machine's constants, idCommand
        use crate::sfo::converter_efficiency;
        use crate::sfo::sfo_commands { inputs: (bus_current_command_a, shaft_speed_rad_s, bus_voltage_v) };
        use crate::sfo::dc_current_outputs;  // torque.equivalent, current.limited
    }
}

impl Block for PmSfoDcCurrent {
    const IDENTIFIER: &'static str = "PmSfoDcCurrent";
    const DESCRIPTION: &'static str = "Stator flux orientation DC current controller for the PM machine: the torque that draws the commanded bus current";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Stator Flux Orientation DC Current Controller (PM Machine)",
        purpose: "The stator flux orientation controller of PmSfoTorque (ids held at idCommand, iqs for the torque) \
            commanded by the DC current to draw from the bus instead of a torque: the power bus.voltage * \
            busCurrent.command, through the Controlled Converter's efficiency in the direction of power flow, is \
            the machine power; the steady-state power balance of the machine (torque times speed plus copper loss) \
            then gives the equivalent torque, in closed form. Driving PmsmDq through the Controlled Converter, the \
            chain draws exactly the commanded current. A current the machine cannot draw or give at this speed (the \
            most it can give back is bounded by its copper loss) is replaced by the nearest it can (current.limited).",
        equations: &[
            pm::EQ_FRAME,
            pm::EQ_DC_CURRENT,
            converter::EQ_BALANCE,
            pm::EQ_SFO,
            pm::EQ_VOLTAGES,
            pm::EQ_TORQUE,
        ],
        default_data: pm::DERIVATION,
        limitations: "Steady state; the machine's constants and converterEfficiency must be those of the machine and \
            converter driven (the defaults are). No voltage limit: see PmSfoDcCurrentFw. With bus.voltage = 0 no \
            current can be drawn: the equivalent torque is that of zero DC power.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_sfo()?;
        converter::check_efficiency("converterEfficiency", self.converter_efficiency)
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let machine = self.pm();
        let omega_e = machine.electrical_speed(self.shaft_speed_rad_s);
        let (torque, reachable) = machine.sfo_torque_for_power(
            self.commanded_machine_power_w(self.converter_efficiency),
            self.id_command_a,
            self.shaft_speed_rad_s,
        );
        self.torque_equivalent_n_m = torque;
        self.current_limited = !(reachable && self.bus_can_carry());
        self.command(machine.sfo(torque, self.id_command_a, omega_e), omega_e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::drive_machine;
    use crate::testing::{Harness, Value};

    type B = Harness<PmSfoDcCurrent>;

    #[test]
    fn the_chain_draws_the_commanded_dc_current() {
        for (i, w, v) in [(150.0, 300.0, 600.0), (-120.0, 250.0, 600.0), (40.0, 80.0, 550.0), (3.0, 0.0, 600.0)] {
            let mut c = B::init(&[("busCurrent.command", i), ("shaft.speed", w), ("bus.voltage", v)]);
            assert!(!c.get_bool("current.limited"));
            let m = drive_machine(&mut c, w, v);
            assert!(!m.saturated);
            assert!((m.bus_current_a - i).abs() < 1e-9 * i.abs(), "{i} A at {w}: {}", m.bus_current_a);
            assert!((m.torque_n_m - c.get("torque.equivalent")).abs() < 1e-9 * m.torque_n_m.abs().max(1.0));
        }
    }

    #[test]
    fn more_regeneration_than_the_machine_can_give_is_limited() {
        // At 5 rad/s the machine cannot feed 500 A into the bus.
        let mut c = B::init(&[("busCurrent.command", -500.0), ("shaft.speed", 5.0)]);
        assert!(c.get_bool("current.limited"));
        let m = drive_machine(&mut c, 5.0, 600.0);
        assert!(m.bus_current_a < 0.0 && m.bus_current_a > -500.0, "{m:?}");
        // With no bus voltage nothing can be drawn; nothing is NaN.
        let mut c = B::init(&[("busCurrent.command", 100.0), ("shaft.speed", 300.0), ("bus.voltage", 0.0)]);
        assert!(c.get_bool("current.limited"));
        assert!(c.get("torque.equivalent").is_finite() && c.get("vqs.command").is_finite());
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let e = B::init_err_with(&[("converterEfficiency", Value::Real(0.0))]);
        assert!(e.contains("converterEfficiency"), "{e}");
        let e = B::init_err_with(&[("magnetFlux", Value::Real(0.0))]);
        assert!(e.contains("magnetFlux"), "{e}");
    }
}
