//! Flywheel with Magnetic Bearings (IMPACT Toolbox v3.00 summary, section 7):
//! the flywheel of [`super::flywheel`] carried by active magnetic bearings,
//! whose rotating losses ([`super::magnetic_losses`], the same equations as
//! the MagneticBearing block) drag on the rotor on top of its viscous drag,
//! and whose electric losses are reported for the electric supply. Its
//! variables and equations are in [`super::rotor`] and
//! [`super::magnetic_losses`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Resource, Resources};

use super::magnetic_losses::{self as mb, BearingLosses};
use super::rotor;

block_variables! {
    /// A flywheel on active magnetic bearings.
    pub struct FlywheelMagBearing {
        // shaft.torque
        use super::rotor::torque_input;
        // bearing.force
        use super::rotor::bearing_force_input;

        // inertia, viscousDrag, speedInitial, bearing.lossFile, bearing.baseSpeed, bearing.eddyFraction,
        // integrator.maxStep
        use super::rotor::bearing_flywheel_parameters;

        // shaft.speed, energy
        use super::rotor::speed_and_energy { speed_doc: "Shaft speed (a continuous state, never negative)" };
        // power.loss, bearing.torque, bearing.powerLoss, bearing.powerElectric, and the equations of a
        // flywheel on magnetic bearings
        use super::rotor::bearing_drag;

        // der(shaft.speed), drag.torque
        use super::rotor::acceleration_and_drag;
    }
}

pub const DEFAULT_DATA: &str = "Notional flywheel of a pulsed alternator on a ~20 t hybrid-electric tracked \
    vehicle: inertia 10 kg.m2 (a steel rotor of about 200 kg and 0.9 m diameter), starting at 1000 rad/s \
    (9549 rpm) with 5 MJ stored; viscous drag 0.01 N.m.s/rad (10 kW at 1000 rad/s). Bearing force 1962 N, \
    the weight of the rotor. Bearings: notional active magnetic bearing set (magnetic_bearing_5kN.json, made \
    up for this project, not measured data): electric loss 40 W at no load rising quadratically to 415 W at \
    5 kN, rotating core loss at the base speed of 1000 rad/s 150 W at no load rising to 850 W at 5 kN; \
    eddyFraction 0.6.";

pub const LIMITATIONS: &str = "A rigid rotor turning one way: shaft.speed >= 0, held at rest against a backward \
    torque. The bearing force is an input (the weight and any gyroscopic or manoeuvre loads), not computed from \
    the rotor's motion. The hysteresis drag is constant in magnitude down to rest, so a coasting rotor on \
    magnetic bearings stops in finite time. Bearing loss tables are clamped at their ends.";

impl FlywheelMagBearing {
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

impl Block for FlywheelMagBearing {
    const IDENTIFIER: &'static str = "FlywheelMagBearing";
    const DESCRIPTION: &'static str =
        "Flywheel with magnetic bearings: viscous drag plus the bearings' eddy and hysteresis losses";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Flywheel with Magnetic Bearings",
        purpose: "The Flywheel block (net shaft torque in, speed and stored energy out, internal viscous drag) \
            carried by active magnetic bearings: the bearings' rotating losses for the present bearing force, \
            scaled from the base speed (eddy currents with speed squared, hysteresis with speed), drag on the \
            rotor on top of the viscous drag; their electric losses are reported as bearing.powerElectric for \
            the electric supply. The bearing equations are those of the MagneticBearing block.",
        equations: &[
            rotor::EQ_NEWTON,
            rotor::EQ_BEARING_DRAG,
            rotor::EQ_VISCOUS,
            mb::EQ_INTERPOLATION,
            mb::EQ_SEPARATION,
            mb::EQ_TORQUE,
            rotor::EQ_ENERGY,
        ],
        default_data: DEFAULT_DATA,
        limitations: LIMITATIONS,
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
        self.evaluate(losses);
    }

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
    use crate::testing::{Harness, Value, assert_close, temp_file};

    type F = Harness<FlywheelMagBearing>;

    /// Closed form of J dw/dt = -(b + c) w - T_h (linear plus constant drag):
    /// w(t) = (w0 + k) exp(-(b + c) t / J) - k, k = T_h / (b + c).
    fn coast(j: f64, b: f64, c: f64, t_h: f64, w0: f64, t: f64) -> f64 {
        let k = t_h / (b + c);
        (w0 + k) * (-(b + c) * t / j).exp() - k
    }

    #[test]
    fn coasting_follows_the_closed_form_with_eddy_and_hysteresis_drag() {
        let (j, b, w0, force) = (10.0, 0.01, 1000.0, 2000.0);
        let mut f = F::init(&[("bearing.force", force)]);
        let p_rot = f.tables().rotating.eval(force);
        assert_eq!(p_rot, 262.0);
        // Eddy: c w with c = 0.6 P / w_b^2; hysteresis: T_h = 0.4 P / w_b.
        let (c, t_h) = (0.6 * p_rot / 1.0e6, 0.4 * p_rot / 1.0e3);
        for &t in &[1.0, 5.0, 10.0] {
            f.run_to(t, 0.01);
            assert_close(f.get("shaft.speed"), coast(j, b, c, t_h, w0, t), 1e-11);
        }
        let w = f.get("shaft.speed");
        // The flywheel loses the bearing's power on top of the viscous drag.
        assert_close(f.get("power.loss"), b * w * w + f.get("bearing.powerLoss"), 1e-13);
        assert_close(f.get("bearing.powerLoss"), c * w * w + t_h * w, 1e-12);
        assert_close(f.get("bearing.powerElectric"), 100.0, 1e-15);
        // The energy balance: dE/dt = J w dw/dt = -power.loss (no torque applied).
        assert_close(j * w * f.get("der(shaft.speed)"), -f.get("power.loss"), 1e-12);
    }

    #[test]
    fn the_hysteresis_drag_stops_a_coasting_rotor_in_finite_time_and_it_stays_at_rest() {
        let (j, b, w0, force) = (10.0, 0.01, 50.0, 5000.0);
        let mut f = F::init(&[("bearing.force", force), ("speedInitial", w0)]);
        let (c, t_h) = (0.6 * 850.0 / 1.0e6, 0.4 * 850.0 / 1.0e3);
        let t_stop = j / (b + c) * ((w0 + t_h / (b + c)) / (t_h / (b + c))).ln();
        f.run_to((t_stop * 100.0).floor() / 100.0 - 0.01, 0.01);
        assert!(f.get("shaft.speed") > 0.0);
        f.run(1.0, 0.01);
        rotor::assert_held_at_rest(&mut f);
        assert_eq!(f.get("bearing.torque"), 0.0);
    }

    #[test]
    fn bad_parameters_and_files_are_refused_with_their_names() {
        assert!(F::init_err(&[("bearing.baseSpeed", 0.0)]).contains("\"bearing.baseSpeed\" = 0 is invalid"));
        assert!(F::init_err(&[("inertia", 0.0)]).contains("\"inertia\" = 0 is invalid"));
        let e = F::init_err_with(&[("bearing.lossFile", Value::String("nowhere.json"))]);
        assert!(e.contains("nowhere.json") && e.contains("cannot be read"), "{e}");
        let bad = temp_file(
            "fmb_bad.json",
            r#"{"electric": {"x": [0, 1], "y": [1, 2]}, "rotating": {"x": [0, 1], "y": [1]}}"#,
        );
        let e = F::init_err_with(&[("bearing.lossFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("fmb_bad.json") && e.contains("rotating.y"), "{e}");
    }
}
