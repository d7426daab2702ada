//! Flywheel with Magnetic Bearings (IMPACT Toolbox v3.00, seed section 7):
//! the flywheel of [`super::flywheel`] carried by active magnetic bearings,
//! whose rotating losses ([`super::magnetic_losses`], the same equations as
//! the MagneticBearing block) drag on the rotor on top of its viscous drag,
//! and whose electric losses are reported for the electric supply.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Resource, Resources};

use super::flywheel::{INERTIA_KG_M2, SPEED_INITIAL_RAD_S, VISCOUS_DRAG_N_M_S_RAD};
use super::magnetic_losses::{self as mb, BearingLosses, BearingParameters, LossPoint};
use super::rotor;

/// Default bearing force: the weight of the notional 200 kg rotor, 200 kg * 9.81 m/s2.
pub const BEARING_FORCE_N: f64 = 1962.0;

/// The operating point of a flywheel on magnetic bearings, shared by the
/// plain and the reset variant.
#[derive(Clone, Copy, Debug, Default)]
pub struct MagFlywheelPoint {
    pub viscous_torque_n_m: f64,
    pub bearing: LossPoint,
    pub acceleration_rad_s2: f64,
    pub energy_j: f64,
    /// Viscous plus bearing rotating loss, taken from the stored energy.
    pub power_loss_w: f64,
}

/// Everything a magnetic-bearing flywheel computes from its state and inputs.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn evaluate(
    losses: &BearingLosses,
    bearing: BearingParameters,
    inertia_kg_m2: f64,
    viscous_drag_n_m_s_rad: f64,
    applied_n_m: f64,
    force_n: f64,
    speed_rad_s: f64,
) -> MagFlywheelPoint {
    let w = rotor::effective_speed(speed_rad_s);
    // Viscous drag T = b w (seed section 7, definition).
    let viscous_torque_n_m = viscous_drag_n_m_s_rad * w;
    // The magnetic bearing's rotating losses, as in the MagneticBearing block.
    let bearing_point = losses.at(bearing, force_n, w);
    // Newton's second law for rotation: J dw/dt = T - b w - T_bearing.
    let acceleration_rad_s2 =
        rotor::acceleration(inertia_kg_m2, w, applied_n_m, viscous_torque_n_m + bearing_point.torque_n_m);
    MagFlywheelPoint {
        viscous_torque_n_m,
        bearing: bearing_point,
        acceleration_rad_s2,
        energy_j: rotor::kinetic_energy(inertia_kg_m2, w),
        power_loss_w: viscous_torque_n_m * w + bearing_point.rotating_w,
    }
}

/// The parameter checks both magnetic-bearing flywheels share.
pub fn validate(
    losses: &BearingLosses,
    bearing: BearingParameters,
    inertia_kg_m2: f64,
    viscous_drag_n_m_s_rad: f64,
    max_step_s: f64,
) -> Result<(), BlockError> {
    mb::check_parameters("bearing.baseSpeed", bearing)?;
    let stiffness = viscous_drag_n_m_s_rad + mb::max_torque_slope(losses, bearing);
    rotor::check_rotor(inertia_kg_m2, stiffness, max_step_s)
}

pub const EQ_DRAG: Equation = Equation {
    text: "T_drag = viscousDrag * w + T_bearing(bearing.force, w); power.loss = viscousDrag * w^2 + P_rot",
    source: "seed section 7 (flywheel plus the magnetic bearing model); P = T w (definition)",
};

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

block_variables! {
    /// A flywheel on active magnetic bearings.
    pub struct FlywheelMagBearing {
        #[input(name = "shaft.torque", unit = "N.m")]
        /// Net torque applied to the shaft by the connected machines (positive accelerates)
        shaft_torque_n_m: f64 = 0.0,
        #[input(name = "bearing.force", unit = "N", display_unit = "kN", min = 0.0, max = 5000.0)]
        /// Force the magnetic bearings carry (its magnitude is used)
        bearing_force_n: f64 = BEARING_FORCE_N,

        #[parameter(name = "inertia", unit = "kg.m2", min = 0.0)]
        /// Rotating inertia of the flywheel
        inertia_kg_m2: f64 = INERTIA_KG_M2,
        #[parameter(name = "viscousDrag", unit = "N.m.s/rad", min = 0.0)]
        /// Internal viscous drag coefficient (drag torque per unit speed), besides the bearings
        viscous_drag_n_m_s_rad: f64 = VISCOUS_DRAG_N_M_S_RAD,
        #[parameter(name = "speedInitial", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        /// Shaft speed at the start
        speed_initial_rad_s: f64 = SPEED_INITIAL_RAD_S,
        #[parameter(name = "bearing.lossFile")]
        /// Bearing electric and rotating losses over force (JSON; relative names are in the FMU's resources/)
        loss_file: String = mb::DEFAULT_LOSS_FILE,
        #[parameter(name = "bearing.baseSpeed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        /// Speed at which the rotating losses of the loss file were given
        base_speed_rad_s: f64 = mb::BASE_SPEED_RAD_S,
        #[parameter(name = "bearing.eddyFraction", unit = "1", min = 0.0, max = 1.0)]
        /// Share of the rotating loss at base speed that is eddy-current loss (the rest is hysteresis)
        eddy_fraction: f64 = mb::EDDY_FRACTION,
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        /// Largest internal RK4 step
        max_step_s: f64 = 0.01,

        #[output(name = "shaft.speed", unit = "rad/s", display_unit = "rpm", min = 0.0)]
        #[depends(shaft_speed_rad_s)]
        /// Shaft speed (a continuous state, never negative)
        shaft_speed_rad_s: f64 = SPEED_INITIAL_RAD_S,
        #[output(name = "energy", unit = "J", display_unit = "MJ")]
        #[depends(shaft_speed_rad_s)]
        /// Stored kinetic energy, inertia * speed^2 / 2
        energy_j: f64 = 0.0,
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        /// Power taken from the stored energy by drag: viscous plus bearing rotating losses
        power_loss_w: f64 = 0.0,
        #[output(name = "bearing.torque", unit = "N.m")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        /// Drag torque of the magnetic bearings (eddy plus hysteresis), opposing the rotation
        bearing_torque_n_m: f64 = 0.0,
        #[output(name = "bearing.powerLoss", unit = "W", display_unit = "kW")]
        #[depends(shaft_speed_rad_s, bearing_force_n)]
        /// Rotating loss of the magnetic bearings, bearing.torque * shaft.speed
        bearing_power_loss_w: f64 = 0.0,
        #[output(name = "bearing.powerElectric", unit = "W", display_unit = "kW")]
        #[depends(bearing_force_n)]
        /// Electric loss of the bearings' coils and amplifiers, drawn from their electric supply
        bearing_power_electric_w: f64 = 0.0,

        #[local(name = "der(shaft.speed)", unit = "rad/s2", derivative_of = "shaft.speed")]
        /// Shaft angular acceleration
        der_shaft_speed_rad_s2: f64 = 0.0,
        #[local(name = "drag.torque", unit = "N.m")]
        /// Viscous drag torque, opposing the rotation
        drag_torque_n_m: f64 = 0.0,
    }
}

impl FlywheelMagBearing {
    fn bearing(&self) -> BearingParameters {
        BearingParameters { base_speed_rad_s: self.base_speed_rad_s, eddy_fraction: self.eddy_fraction }
    }

    fn evaluate(&mut self, losses: &BearingLosses) {
        let p = evaluate(
            losses,
            self.bearing(),
            self.inertia_kg_m2,
            self.viscous_drag_n_m_s_rad,
            self.shaft_torque_n_m,
            self.bearing_force_n,
            self.shaft_speed_rad_s,
        );
        self.drag_torque_n_m = p.viscous_torque_n_m;
        self.der_shaft_speed_rad_s2 = p.acceleration_rad_s2;
        self.energy_j = p.energy_j;
        self.power_loss_w = p.power_loss_w;
        self.bearing_torque_n_m = p.bearing.torque_n_m;
        self.bearing_power_loss_w = p.bearing.rotating_w;
        self.bearing_power_electric_w = p.bearing.electric_w;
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
        equations: &[rotor::EQ_NEWTON, EQ_DRAG, rotor::EQ_VISCOUS, mb::EQ_INTERPOLATION, mb::EQ_SEPARATION,
            mb::EQ_TORQUE, rotor::EQ_ENERGY],
        default_data: DEFAULT_DATA,
        limitations: LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[mb::LOSS_RESOURCE];

    type Tables = BearingLosses;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<BearingLosses, BlockError> {
        BearingLosses::load(resources, &self.loss_file)
    }

    fn validate(&self, losses: &BearingLosses) -> Result<(), BlockError> {
        validate(losses, self.bearing(), self.inertia_kg_m2, self.viscous_drag_n_m_s_rad, self.max_step_s)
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
        assert_eq!(f.get("shaft.speed"), 0.0);
        assert_eq!(f.get("bearing.torque"), 0.0);
        assert_eq!(f.get("der(shaft.speed)"), 0.0);
    }

    #[test]
    fn bad_parameters_and_files_are_refused_with_their_names() {
        assert!(F::init_err(&[("bearing.baseSpeed", 0.0)]).contains("\"bearing.baseSpeed\" = 0 is invalid"));
        assert!(F::init_err(&[("inertia", 0.0)]).contains("\"inertia\" = 0 is invalid"));
        let e = F::init_err_with(&[("bearing.lossFile", Value::String("nowhere.json"))]);
        assert!(e.contains("nowhere.json") && e.contains("cannot be read"), "{e}");
        let bad = temp_file("fmb_bad.json", r#"{"electric": {"x": [0, 1], "y": [1, 2]}, "rotating": {"x": [0, 1], "y": [1]}}"#);
        let e = F::init_err_with(&[("bearing.lossFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("fmb_bad.json") && e.contains("rotating.y"), "{e}");
    }
}
