//! Flywheel (IMPACT Toolbox v3.00 summary, section 7): a rotor with internal
//! viscous drag, driven by the net torque applied to its shaft, answering
//! with its speed and reporting its stored energy. Its variables and
//! equations are in [`super::rotor`], shared with the reset and
//! magnetic-bearing variants.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation};

use super::rotor;

block_variables! {
    /// A rotor with viscous drag, loaded by the net torque on its shaft.
    pub struct Flywheel {
        // shaft.torque
        use super::rotor::torque_input;

        // inertia, viscousDrag, speedInitial, integrator.maxStep
        use super::rotor::viscous_flywheel_parameters;

        // shaft.speed, energy
        use super::rotor::speed_and_energy { speed_doc: "Shaft speed (a continuous state, never negative)" };
        // power.loss, and the equations of a flywheel with viscous drag
        use super::rotor::viscous_power_loss;

        // der(shaft.speed), drag.torque
        use super::rotor::acceleration_and_drag;
    }
}

pub const DEFAULT_DATA: &str = "Notional flywheel of a pulsed alternator on a ~20 t hybrid-electric tracked \
    vehicle: inertia 10 kg.m2 (a steel rotor of about 200 kg and 0.9 m diameter), starting at 1000 rad/s \
    (9549 rpm) with 5 MJ stored; viscous drag 0.01 N.m.s/rad (10 kW at 1000 rad/s, spin-down time constant \
    inertia / viscousDrag = 1000 s). Made up for this project, not measured data.";

pub const LIMITATIONS: &str = "A rigid rotor turning one way: shaft.speed >= 0, and a torque that would turn it \
    backwards at rest holds it at rest. No static friction, no bearing losses other than the viscous drag \
    (see FlywheelMagBearing), no windage (see Windage), no stress limit on the speed.";

impl Flywheel {
    /// Every algebraic variable and the derivative from the state and input
    /// ([`rotor::viscous_power_loss`]'s equations).
    #[inline]
    fn evaluate(&mut self) {
        let point = self.evaluate_viscous(self.rotor(), self.shaft_speed_rad_s, self.shaft_torque_n_m);
        self.energy_j = point.energy_j;
        self.store_acceleration_and_drag(point);
    }
}

impl Block for Flywheel {
    const IDENTIFIER: &'static str = "Flywheel";
    const DESCRIPTION: &'static str =
        "Flywheel: a rotor with internal viscous drag, torque in, speed and stored energy out";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Flywheel",
        purpose: "A mechanical flywheel with internal viscous drag torque. The connected machines (a charging \
            motor, a pulsed alternator, a coupling) send the net torque they apply to its shaft; the flywheel \
            integrates its speed over its inertia and answers with the speed (normal causality) and the kinetic \
            energy it stores.",
        equations: &[rotor::EQ_NEWTON, rotor::EQ_VISCOUS, rotor::EQ_ENERGY],
        default_data: DEFAULT_DATA,
        limitations: LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = rotor::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        self.check_rotor()
    }

    fn initialize(&mut self, _: &()) {
        self.shaft_speed_rad_s = self.speed_initial_rad_s;
        self.evaluate();
    }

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
    use crate::testing::{Harness, assert_close};
    use fmu_runtime::Model;

    type F = Harness<Flywheel>;

    #[test]
    fn the_declaration_is_valid_and_speed_is_the_only_state() {
        let info = fmu_runtime::describe::<Flywheel>().unwrap();
        assert_eq!(info.states.len(), 1);
        let speed = info.variable("shaft.speed").unwrap();
        assert_eq!(speed.depends_on, vec![speed.value_reference], "no feedthrough from the torque");
    }

    #[test]
    fn spin_down_is_exponential_with_time_constant_inertia_over_drag() {
        // J dw/dt = -b w  =>  w(t) = w0 exp(-b t / J).
        let (j, b, w0) = (2.0, 0.5, 800.0);
        let mut f = F::init(&[("inertia", j), ("viscousDrag", b), ("speedInitial", w0)]);
        for &t in &[1.0, 2.0, 4.0, 8.0] {
            f.run_to(t, 0.01);
            let exact = w0 * (-b * t / j).exp();
            assert_close(f.get("shaft.speed"), exact, 1e-11);
            assert_close(f.get("energy"), 0.5 * j * exact * exact, 1e-10);
            assert_close(f.get("power.loss"), b * exact * exact, 1e-10);
        }
    }

    #[test]
    fn a_constant_torque_settles_where_it_balances_the_drag() {
        // J dw/dt = T - b w  =>  w(t) = T/b + (w0 - T/b) exp(-b t / J).
        let (t_in, b, j) = (50.0, 0.01, 10.0);
        let mut f = F::init(&[("shaft.torque", t_in), ("speedInitial", 0.0)]);
        f.run_to(100.0, 0.05);
        let exact = t_in / b * (1.0 - (-b * 100.0 / j).exp());
        assert_close(f.get("shaft.speed"), exact, 1e-10);
        // Work-energy: dE/dt = (T - b w) w.
        let w = f.get("shaft.speed");
        assert_close(f.get("der(shaft.speed)") * j * w, (t_in - b * w) * w, 1e-10);
    }

    #[test]
    fn a_backward_torque_at_rest_holds_the_flywheel_at_rest() {
        let mut f = F::init(&[("shaft.torque", -100.0), ("speedInitial", 1.0)]);
        f.run(1.0, 0.01);
        rotor::assert_held_at_rest(&mut f);
        assert_eq!(f.get("energy"), 0.0);
    }

    #[test]
    fn bad_parameters_are_refused_with_their_names() {
        let mut i = F::fresh();
        assert!(i.set_real(&[F::vr("inertia")], &[-1.0]).unwrap_err().to_string().contains("inertia"));
        assert!(F::init_err(&[("inertia", 0.0)]).contains("\"inertia\" = 0 is invalid"));
        let e = F::init_err(&[("inertia", 1e-3), ("viscousDrag", 1.0)]);
        assert!(e.contains("integrator.maxStep"), "{e}");
        let mut f = F::init(&[]);
        let e = f.instance.set_real(&[F::vr("shaft.torque")], &[f64::NAN]).unwrap_err().to_string();
        assert!(e.contains("shaft.torque") && e.contains("finite"), "{e}");
    }
}
