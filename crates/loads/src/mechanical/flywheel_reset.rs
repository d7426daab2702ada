//! Flywheel with Reset Speed (IMPACT Toolbox v3.00, seed section 7): the
//! flywheel of [`super::flywheel`] whose stored energy changes by a given
//! amount within one communication step when triggered, the way a pulsed
//! alternator gives up the energy of a shot. Rotor physics and the reset
//! are in [`super::rotor`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Log, Resources};

use super::flywheel::{INERTIA_KG_M2, SPEED_INITIAL_RAD_S, VISCOUS_DRAG_N_M_S_RAD};
use super::rotor;

/// Default energy of one reset: a notional 1 MJ shot (a fifth of the 5 MJ stored at the start).
pub const RESET_ENERGY_J: f64 = 1.0e6;

pub const RESET_LIMITATIONS: &str = "The energy change of a reset is instantaneous: it is applied at the \
    communication point where `reset` is true, before the step is integrated, and the speed output shows it \
    at the end of that step. A trigger held true for several steps resets once per step. A reset that asks \
    for more energy than is stored is an error (fmi2Error, with the variable and value in the log), never a \
    negative energy.";

block_variables! {
    /// A flywheel whose stored energy can be stepped by a trigger.
    pub struct FlywheelReset {
        #[input(name = "shaft.torque", unit = "N.m")]
        /// Net torque applied to the shaft by the connected machines (positive accelerates)
        shaft_torque_n_m: f64 = 0.0,
        #[input(name = "reset")]
        /// Trigger: at a communication point where it is true, resetEnergy is taken out within that step
        reset: bool = false,
        #[input(name = "resetEnergy", unit = "J", display_unit = "MJ")]
        /// Energy taken out of the flywheel by one reset (positive takes out, negative puts in)
        reset_energy_j: f64 = RESET_ENERGY_J,

        #[parameter(name = "inertia", unit = "kg.m2", min = 0.0)]
        /// Rotating inertia of the flywheel
        inertia_kg_m2: f64 = INERTIA_KG_M2,
        #[parameter(name = "viscousDrag", unit = "N.m.s/rad", min = 0.0)]
        /// Internal viscous drag coefficient (drag torque per unit speed)
        viscous_drag_n_m_s_rad: f64 = VISCOUS_DRAG_N_M_S_RAD,
        #[parameter(name = "speedInitial", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        /// Shaft speed at the start
        speed_initial_rad_s: f64 = SPEED_INITIAL_RAD_S,
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        /// Largest internal RK4 step
        max_step_s: f64 = 0.01,

        #[output(name = "shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        #[depends(shaft_speed_rad_s)]
        /// Shaft speed (a continuous state, never negative; stepped by a reset)
        shaft_speed_rad_s: f64 = SPEED_INITIAL_RAD_S,
        #[output(name = "energy", unit = "J", display_unit = "MJ")]
        #[depends(shaft_speed_rad_s)]
        /// Stored kinetic energy, inertia * speed^2 / 2
        energy_j: f64 = 0.0,
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s)]
        /// Power lost to the viscous drag, viscousDrag * speed^2
        power_loss_w: f64 = 0.0,

        #[local(name = "der(shaft.speed)", unit = "rad/s2", derivative_of = "shaft.speed")]
        /// Shaft angular acceleration
        der_shaft_speed_rad_s2: f64 = 0.0,
        #[local(name = "drag.torque", unit = "N.m")]
        /// Viscous drag torque, opposing the rotation
        drag_torque_n_m: f64 = 0.0,
        #[local(name = "resetEnergyTotal", unit = "J", display_unit = "MJ",
                variability = Some(fmu_runtime::variables::Variability::Discrete))]
        /// Sum of the energy taken out by every reset so far
        reset_energy_total_j: f64 = 0.0,
    }
}

impl FlywheelReset {
    fn evaluate(&mut self) {
        let w = rotor::effective_speed(self.shaft_speed_rad_s);
        // Viscous drag T = b w (seed section 7, definition).
        self.drag_torque_n_m = self.viscous_drag_n_m_s_rad * w;
        // Newton's second law for rotation, held at rest against a backward torque.
        self.der_shaft_speed_rad_s2 =
            rotor::acceleration(self.inertia_kg_m2, w, self.shaft_torque_n_m, self.drag_torque_n_m);
        // E = J w^2 / 2; P_loss = T_drag w.
        self.energy_j = rotor::kinetic_energy(self.inertia_kg_m2, w);
        self.power_loss_w = self.drag_torque_n_m * w;
    }
}

impl Block for FlywheelReset {
    const IDENTIFIER: &'static str = "FlywheelReset";
    const DESCRIPTION: &'static str =
        "Flywheel with reset speed: a trigger steps the stored energy by resetEnergy within one step (pulsed alternator)";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Flywheel with Reset Speed",
        purpose: "The Flywheel block (a rotor with internal viscous drag, net shaft torque in, speed and stored \
            energy out) with a reset: at a communication point where the Boolean `reset` is true, the stored \
            energy changes by `resetEnergy` within that step and the speed follows from the new energy, after \
            which the speed integration continues. This mimics a pulsed alternator, whose energy extraction in \
            a shot is much faster than the simulation's time step.",
        equations: &[rotor::EQ_NEWTON, rotor::EQ_VISCOUS, rotor::EQ_ENERGY, rotor::EQ_RESET],
        default_data: DEFAULT_DATA,
        limitations: RESET_LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };

    type Tables = ();

    fn load_tables(&self, _: &Resources<'_>) -> Result<(), BlockError> {
        Ok(())
    }

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        rotor::check_rotor(self.inertia_kg_m2, self.viscous_drag_n_m_s_rad, self.max_step_s)
    }

    fn initialize(&mut self, _: &()) {
        self.shaft_speed_rad_s = self.speed_initial_rad_s;
        self.reset_energy_total_j = 0.0;
        self.evaluate();
    }


    fn discrete_update(&mut self, time: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        if self.reset {
            // Seed section 7: the energy of the pulse leaves within this step;
            // w = sqrt(2 (E - dE) / J), and the integration restarts from it.
            self.shaft_speed_rad_s =
                rotor::reset_speed("resetEnergy", self.inertia_kg_m2, self.shaft_speed_rad_s, self.reset_energy_j)?;
            self.reset_energy_total_j += self.reset_energy_j;
            log.event(format_args!("FlywheelReset: reset at t = {time} s, {} J taken out", self.reset_energy_j));
        }
        Ok(())
    }

    fn derivatives(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }

    fn outputs(&mut self, _time: f64, _: &()) {
        self.evaluate();
    }
}

/// The flywheel's notional data and the reset's.
pub const DEFAULT_DATA: &str = "Notional flywheel of a pulsed alternator on a ~20 t hybrid-electric tracked \
    vehicle: inertia 10 kg.m2 (a steel rotor of about 200 kg and 0.9 m diameter), starting at 1000 rad/s \
    (9549 rpm) with 5 MJ stored; viscous drag 0.01 N.m.s/rad (10 kW at 1000 rad/s, spin-down time constant \
    inertia / viscousDrag = 1000 s). resetEnergy 1 MJ: a notional shot of a pulsed weapon, a fifth of the \
    5 MJ stored at 1000 rad/s, so that the flywheel goes from 1000 rad/s to 894.4 rad/s on one reset. Made \
    up for this project, not measured data.";

#[cfg(test)]
mod tests {
    use super::*;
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
