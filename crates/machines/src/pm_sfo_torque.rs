//! Stator Flux Orientation Torque Vector Controller, PM machine (IMPACT
//! Toolbox v3.00, IMPACT summary section 3): feed-forward "brushless DC" control, ids
//! held at idCommand and iqs set for the commanded torque; the dq voltage
//! commands and frequency for PmsmDq through the Controlled Converter.
//! Equations in [`crate::pm`]; ports shared with the sibling controllers
//! in [`crate::sfo`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation};

use crate::pm;

block_variables! {
    /// ids held, iqs for the torque: the dq voltage commands of a PM machine.
    pub struct PmSfoTorque {
        /// Torque to apply to the shaft (negative: generate)
        #[input(name = "torque.command", unit = "N.m")]
        torque_command_n_m: f64 = 0.0,
        /// Measured mechanical shaft speed
        #[input(name = "shaft.speed", unit = "rad/s", display_unit = "rpm")]
        shaft_speed_rad_s: f64 = 0.0,

        use crate::sfo::sfo_parameters;  // the machine's constants, idCommand
        use crate::sfo::sfo_commands { inputs: (torque_command_n_m, shaft_speed_rad_s) };
    }
}

impl Block for PmSfoTorque {
    const IDENTIFIER: &'static str = "PmSfoTorque";
    const DESCRIPTION: &'static str = "Stator flux orientation torque controller for the PM machine: ids held, iqs for the torque, dq voltage commands";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Stator Flux Orientation Torque Vector Controller (PM Machine)",
        purpose: "A feed-forward torque controller for the steady-state PM machine (PmsmDq) through a Controlled \
            Converter, also known as \"brushless DC\" control: the d-axis (flux-producing) stator current is held \
            at idCommand (0 by default) and the q-axis (torque-producing) current is set for the commanded torque; \
            the steady-state machine equations at the measured speed give the dq voltages that drive these \
            currents. No feedback: there are no electrical dynamics to control in steady state. No voltage or \
            current limit: above the speed where the command exceeds the bus, use PmSfoTorqueFw.",
        equations: &[pm::EQ_FRAME, pm::EQ_SFO, pm::EQ_VOLTAGES, pm::EQ_TORQUE],
        default_data: pm::DERIVATION,
        limitations: concat!(
            "Steady state; the machine's constants must be those of the machine driven (the defaults are). ",
            "Without a voltage limit the commands may exceed what the converter can apply: the Controlled \
             Converter then saturates and the torque falls short. "
        ),
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_sfo().map(|_| ())
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        let machine = self.pm();
        let omega_e = machine.electrical_speed(self.shaft_speed_rad_s);
        self.command(machine.sfo(self.torque_command_n_m, self.id_command_a, omega_e), omega_e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::drive_machine;
    use crate::testing::{Harness, Value};

    #[test]
    fn it_drives_the_default_machine_to_the_commanded_torque() {
        for (t, w) in [(477.0, 300.0), (-250.0, 200.0), (100.0, 0.0), (30.0, -50.0)] {
            let mut c = Harness::<PmSfoTorque>::init(&[("torque.command", t), ("shaft.speed", w)]);
            let m = drive_machine(&mut c, w, 600.0);
            assert!(!m.saturated);
            assert!((m.torque_n_m - t).abs() < 1e-9 * t.abs().max(1.0), "{t} at {w}: {}", m.torque_n_m);
            assert!((m.ids_a - 0.0).abs() < 1e-9);
            assert_eq!(c.get("omegaE"), 4.0 * w);
        }
    }

    #[test]
    fn a_held_d_current_is_kept_and_the_torque_still_met() {
        let mut c =
            Harness::<PmSfoTorque>::init(&[("torque.command", 200.0), ("shaft.speed", 250.0), ("idCommand", -60.0)]);
        let m = drive_machine(&mut c, 250.0, 600.0);
        assert!((m.ids_a + 60.0).abs() < 1e-9 && (m.torque_n_m - 200.0).abs() < 1e-9);
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let e = Harness::<PmSfoTorque>::init_err_with(&[("poles", Value::Integer(0))]);
        assert!(e.contains("\"poles\"") && e.contains("0"), "{e}");
        // ids below -lambda_m / Ld would reverse the d-axis flux.
        let e = Harness::<PmSfoTorque>::init_err_with(&[("idCommand", Value::Real(-900.0))]);
        assert!(e.contains("\"idCommand\" = -900"), "{e}");
    }
}
