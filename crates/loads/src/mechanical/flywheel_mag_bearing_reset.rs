//! Flywheel with Magnetic Bearings and Reset Speed (IMPACT Toolbox v3.00 summary,
//!  section 7): the magnetic-bearing flywheel of
//! [`super::flywheel_mag_bearing`] with the energy reset of
//! [`super::flywheel_reset`]. No equation is written here: the variables,
//! the drag and the reset are in [`super::rotor`] and
//! [`super::magnetic_losses`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Log, Resource, Resources};

use super::magnetic_losses::{self as mb, BearingLosses};
use super::rotor;

block_variables! {
    /// A flywheel on active magnetic bearings whose stored energy can be stepped by a trigger.
    pub struct FlywheelMagBearingReset {
        // shaft.torque
        use super::rotor::torque_input;
        // bearing.force
        use super::rotor::bearing_force_input;
        // reset, resetEnergy, and the reset itself
        use super::rotor::reset_inputs;

        // inertia, viscousDrag, speedInitial, bearing.lossFile, bearing.baseSpeed, bearing.eddyFraction,
        // integrator.maxStep
        use super::rotor::bearing_flywheel_parameters;

        // shaft.speed, energy
        use super::rotor::speed_and_energy { speed_doc: "Shaft speed (a continuous state, never negative; stepped by a reset)" };
        // power.loss, bearing.torque, bearing.powerLoss, bearing.powerElectric, and the equations of a
        // flywheel on magnetic bearings
        use super::rotor::bearing_drag;

        // der(shaft.speed), drag.torque
        use super::rotor::acceleration_and_drag;
        // resetEnergyTotal
        use super::rotor::reset_energy_total;
    }
}

pub const DEFAULT_DATA: &str = "Notional flywheel of a pulsed alternator on a ~20 t hybrid-electric tracked \
    vehicle: inertia 10 kg.m2 (a steel rotor of about 200 kg and 0.9 m diameter), starting at 1000 rad/s \
    (9549 rpm) with 5 MJ stored; viscous drag 0.01 N.m.s/rad (10 kW at 1000 rad/s). resetEnergy 1 MJ, a \
    notional shot (1000 rad/s to 894.4 rad/s on one reset). Bearing force 1962 N, the weight of the rotor. \
    Bearings: notional active magnetic bearing set (magnetic_bearing_5kN.json, made up for this project, not \
    measured data): electric loss 40 W at no load rising quadratically to 415 W at 5 kN, rotating core loss at \
    the base speed of 1000 rad/s 150 W at no load rising to 850 W at 5 kN; eddyFraction 0.6.";

impl FlywheelMagBearingReset {
    /// Every algebraic variable and the derivative from the state and inputs
    /// ([`rotor::bearing_drag`]'s equations).
    #[inline]
    fn evaluate(&mut self, losses: &BearingLosses) {
        let point = self.evaluate_on_bearings(
            losses,
            self.bearing(),
            self.rotor(),
            self.shaft_speed_rad_s,
            self.shaft_torque_n_m,
            self.bearing_force_n,
        );
        self.energy_j = point.energy_j;
        self.store_acceleration_and_drag(point);
    }
}

impl Block for FlywheelMagBearingReset {
    const IDENTIFIER: &'static str = "FlywheelMagBearingReset";
    const DESCRIPTION: &'static str =
        "Flywheel with magnetic bearings and reset speed: bearing losses plus a triggered step in stored energy";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Flywheel with Magnetic Bearings and Reset Speed",
        purpose: "The FlywheelMagBearing block (a flywheel with viscous drag on active magnetic bearings whose \
            eddy and hysteresis losses drag on the rotor) with the reset of FlywheelReset: at a communication \
            point where the Boolean `reset` is true, the stored energy changes by `resetEnergy` within that step \
            and the speed follows from the new energy, as a pulsed alternator gives up the energy of a shot.",
        equations: &[
            rotor::EQ_NEWTON,
            rotor::EQ_BEARING_DRAG,
            rotor::EQ_VISCOUS,
            mb::EQ_INTERPOLATION,
            mb::EQ_SEPARATION,
            mb::EQ_TORQUE,
            rotor::EQ_ENERGY,
            rotor::EQ_RESET,
        ],
        default_data: DEFAULT_DATA,
        limitations: rotor::RESET_LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = rotor::DEFAULT_EXPERIMENT;
    const RESOURCES: &'static [Resource] = &[mb::LOSS_RESOURCE];

    type Tables = BearingLosses;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<BearingLosses, BlockError> {
        self.load_losses(resources)
    }

    fn validate(&self, losses: &BearingLosses) -> Result<(), BlockError> {
        self.check_rotor(losses)
    }

    fn initialize(&mut self, losses: &BearingLosses) {
        self.shaft_speed_rad_s = self.speed_initial_rad_s;
        self.reset_energy_total_j = 0.0;
        self.evaluate(losses);
    }

    fn discrete_update(&mut self, time: f64, _: &BearingLosses, log: &mut dyn Log) -> Result<(), BlockError> {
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

    fn derivatives(&mut self, _time: f64, losses: &BearingLosses) {
        self.evaluate(losses);
    }

    fn outputs(&mut self, _time: f64, losses: &BearingLosses) {
        self.evaluate(losses);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mechanical::flywheel_mag_bearing::FlywheelMagBearing;
    use crate::mechanical::rotor::{INERTIA_KG_M2, RESET_ENERGY_J};
    use crate::testing::{Harness, assert_close};

    type F = Harness<FlywheelMagBearingReset>;

    #[test]
    fn a_reset_removes_reset_energy_on_top_of_the_drag_losses() {
        // Over one step with a reset, E(t+h) = E(t) - dE - integral of power.loss:
        // compared with a twin that has no reset, from the same post-reset speed.
        let h = 0.01;
        let mut f = F::init(&[("bearing.force", 3000.0)]);
        f.run(0.5, h);
        let e_before = f.get("energy");
        f.set_bool("reset", true);
        f.step(h);
        f.set_bool("reset", false);
        let w_after_reset = (2.0 * (e_before - RESET_ENERGY_J) / INERTIA_KG_M2).sqrt();
        let mut twin =
            Harness::<FlywheelMagBearing>::init(&[("bearing.force", 3000.0), ("speedInitial", w_after_reset)]);
        twin.step(h);
        assert_close(f.get("shaft.speed"), twin.get("shaft.speed"), 1e-14);
        assert_close(f.get("resetEnergyTotal"), RESET_ENERGY_J, 1e-15);
        // The drag over that step: the loss integral, trapezoid of power.loss, to O(h^3).
        let e_after = f.get("energy");
        let loss_j = e_before - RESET_ENERGY_J - e_after;
        let p1 = f.get("power.loss");
        let w0 = w_after_reset;
        let p0 = 0.01 * w0 * w0 + f.tables().at(f.instance.block.bearing(), 3000.0, w0).rotating_w;
        assert_close(loss_j, 0.5 * h * (p0 + p1), 1e-6);
    }

    #[test]
    fn more_than_is_stored_is_an_error_naming_the_variable() {
        let mut f = F::init(&[("resetEnergy", 5.1e6)]);
        f.set_bool("reset", true);
        let e = f.step_err(0.01);
        assert!(e.contains("\"resetEnergy\" = 5100000") && e.contains("more energy"), "{e}");
    }
}
