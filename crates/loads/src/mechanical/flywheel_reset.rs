//! Flywheel with Reset Speed (IMPACT Toolbox v3.00 summary, section 7): the
//! flywheel of [`super::flywheel`] whose stored energy changes by a given
//! amount within one communication step when triggered, the way a pulsed
//! alternator gives up the energy of a shot. Its variables and equations,
//! the reset's among them, are in [`super::rotor`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Log};

use super::rotor;

block_variables! {
    /// A flywheel whose stored energy can be stepped by a trigger.
    pub struct FlywheelReset {
        // shaft.torque
        use super::rotor::torque_input;
        // reset, resetEnergy, and the reset itself
        use super::rotor::reset_inputs;

        // inertia, viscousDrag, speedInitial, integrator.maxStep
        use super::rotor::viscous_flywheel_parameters;

        // shaft.speed, energy
        use super::rotor::speed_and_energy { speed_doc: "Shaft speed (a continuous state, never negative; stepped by a reset)" };
        // power.loss, and the equations of a flywheel with viscous drag
        use super::rotor::viscous_power_loss;

        // der(shaft.speed), drag.torque
        use super::rotor::acceleration_and_drag;
        // resetEnergyTotal
        use super::rotor::reset_energy_total;
    }
}

/// The flywheel's notional data and the reset's.
pub const DEFAULT_DATA: &str = "Notional flywheel of a pulsed alternator on a ~20 t hybrid-electric tracked \
    vehicle: inertia 10 kg.m2 (a steel rotor of about 200 kg and 0.9 m diameter), starting at 1000 rad/s \
    (9549 rpm) with 5 MJ stored; viscous drag 0.01 N.m.s/rad (10 kW at 1000 rad/s, spin-down time constant \
    inertia / viscousDrag = 1000 s). resetEnergy 1 MJ: a notional shot of a pulsed weapon, a fifth of the \
    5 MJ stored at 1000 rad/s, so that the flywheel goes from 1000 rad/s to 894.4 rad/s on one reset. Made \
    up for this project, not measured data.";

impl FlywheelReset {
    /// Every algebraic variable and the derivative from the state and input
    /// ([`rotor::viscous_power_loss`]'s equations).
    #[inline]
    fn evaluate(&mut self) {
        let point = self.evaluate_viscous(self.rotor(), self.shaft_speed_rad_s, self.shaft_torque_n_m);
        self.energy_j = point.energy_j;
        self.store_acceleration_and_drag(point);
    }
}

impl Block for FlywheelReset {
    const IDENTIFIER: &'static str = "FlywheelReset";
    const DESCRIPTION: &'static str = "Flywheel with reset speed: a trigger steps the stored energy by resetEnergy within one step (pulsed alternator)";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Flywheel with Reset Speed",
        purpose: "The Flywheel block (a rotor with internal viscous drag, net shaft torque in, speed and stored \
            energy out) with a reset: at a communication point where the Boolean `reset` is true, the stored \
            energy changes by `resetEnergy` within that step and the speed follows from the new energy, after \
            which the speed integration continues. This mimics a pulsed alternator, whose energy extraction in \
            a shot is much faster than the simulation's time step.",
        equations: &[rotor::EQ_NEWTON, rotor::EQ_VISCOUS, rotor::EQ_ENERGY, rotor::EQ_RESET],
        default_data: DEFAULT_DATA,
        limitations: rotor::RESET_LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = rotor::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_rotor()
    }

    fn initialize(&mut self, _: &()) {
        self.shaft_speed_rad_s = self.speed_initial_rad_s;
        self.reset_energy_total_j = 0.0;
        self.evaluate();
    }

    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        if let Some(reset) = self.reset_when_triggered(self.inertia_kg_m2, self.shaft_speed_rad_s, time, log)? {
            self.shaft_speed_rad_s = reset.speed_rad_s;
            self.reset_energy_total_j += reset.energy_j;
        }
        Ok(())
    }

    // Model Exchange: `reset` is a Boolean, set at an event, where
    // discrete_update takes the energy out once; rest is the speed's
    // bound 0, an event of the runtime's. Nothing to sample at steps.
    const SAMPLES_AT_INTEGRATOR_STEPS: bool = false;

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanical::rotor::RESET_ENERGY_J;
    use crate::testing::{Harness, Value, assert_close};

    type F = Harness<FlywheelReset>;

    #[test]
    fn a_reset_takes_exactly_reset_energy_out_within_one_step() {
        // No drag: the stored energy changes only by the reset.
        let mut f = F::init(&[("viscousDrag", 0.0)]);
        let e0 = f.get("energy");
        assert_close(e0, 5.0e6, 1e-15);
        f.step(0.01);
        assert_eq!(f.get("energy"), e0);
        f.set_bool("reset", true);
        f.step(0.01);
        assert_close(f.get("energy"), e0 - RESET_ENERGY_J, 1e-14);
        assert_close(f.get("shaft.speed"), (2.0 * 4.0e6 / 10.0f64).sqrt(), 1e-14);
        // Trigger released: nothing more happens.
        f.set_bool("reset", false);
        f.run(1.0, 0.01);
        assert_close(f.get("energy"), e0 - RESET_ENERGY_J, 1e-14);
        assert_eq!(f.get("resetEnergyTotal"), RESET_ENERGY_J);
    }

    #[test]
    fn with_drag_the_reset_adds_to_the_spin_down() {
        // Reset at t = 1 s: w(1+) = sqrt(w(1)^2 - 2 dE / J), then exponential decay again.
        let (j, b, w0, de) = (10.0, 0.5, 1000.0, 2.0e6);
        let mut f = F::init_with(&[("viscousDrag", Value::Real(b)), ("resetEnergy", Value::Real(de))]);
        f.run_to(1.0, 0.01);
        let w1 = w0 * (-b / j).exp();
        assert_close(f.get("shaft.speed"), w1, 1e-11);
        f.set_bool("reset", true);
        f.step(0.01);
        f.set_bool("reset", false);
        f.run_to(2.0, 0.01);
        let w1_plus = (w1 * w1 - 2.0 * de / j).sqrt();
        let exact = w1_plus * (-b * 1.0 / j).exp();
        assert_close(f.get("shaft.speed"), exact, 1e-11);
    }

    #[test]
    fn a_negative_reset_energy_puts_energy_in() {
        let mut f = F::init(&[("viscousDrag", 0.0), ("resetEnergy", -3.0e6)]);
        f.set_bool("reset", true);
        f.step(0.01);
        assert_close(f.get("energy"), 8.0e6, 1e-14);
    }

    #[test]
    fn asking_for_more_than_is_stored_is_an_error_naming_the_variable_and_value() {
        let mut f = F::init(&[("viscousDrag", 0.0), ("resetEnergy", 6.0e6)]);
        let before = f.get("energy");
        f.set_bool("reset", true);
        let e = f.step_err(0.01);
        assert!(e.contains("\"resetEnergy\" = 6000000") && e.contains("more energy than the flywheel stores"), "{e}");
        assert_eq!(f.instance.block.shaft_speed_rad_s, 1000.0, "the state is left as it was");
        assert_eq!(before, 5.0e6);
        // Taking out exactly everything stops the flywheel.
        let mut f = F::init(&[("viscousDrag", 0.0), ("resetEnergy", 5.0e6)]);
        f.set_bool("reset", true);
        f.step(0.01);
        assert_eq!(f.get("shaft.speed"), 0.0);
        assert_eq!(f.get("energy"), 0.0);
    }
}
