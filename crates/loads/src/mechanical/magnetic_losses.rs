//! The losses of an active magnetic bearing, shared by the magnetic bearing
//! block and the two flywheels on magnetic bearings, with the bearing
//! parameters all three declare (`bearing_parameters`).
//!
//! IMPACT summary section 7 ("Active Magnetic Bearing"): the electric losses and the
//! rotating losses are interpolated linearly over the bearing force at a
//! base speed; the rotating losses are eddy-current and hysteresis losses in
//! the rotor core, the eddy part proportional to speed squared and the
//! hysteresis part proportional to speed. That separation of iron losses
//! (hysteresis ~ f, classical eddy current ~ f^2 at a given flux density)
//! is the one of G. Bertotti, "Hysteresis in Magnetism", Academic Press
//! 1998 (the chapter on magnetic losses: loss separation), and of
//! electrical-machines texts (e.g. Fitzgerald, Kingsley & Umans, "Electric
//! Machinery", 6th ed., ch. 1, AC excitation and core loss); the rotor flux
//! alternates at a frequency proportional to the shaft speed.

use std::path::PathBuf;

use fmu_runtime::table::{self, Table1D};
use fmu_runtime::{BlockError, Equation, Resource, Resources, variable_group};
use serde::Deserialize;

use super::sign;

/// The file name of the shipped notional loss data.
pub const DEFAULT_LOSS_FILE: &str = "magnetic_bearing_5kN.json";

pub const LOSS_RESOURCE: Resource =
    Resource { file_name: DEFAULT_LOSS_FILE, contents: include_str!("../../resources/magnetic_bearing_5kN.json") };

/// Base speed of the shipped data: 1000 rad/s (about 9549 rpm).
pub const BASE_SPEED_RAD_S: f64 = 1000.0;
/// Share of the rotating loss at base speed that is eddy-current loss (notional).
pub const EDDY_FRACTION: f64 = 0.6;

/// The loss file's JSON schema: `electric` and `rotating`, each a
/// [`Table1D`] with `x` = bearing force (N, >= 0, increasing) and `y` =
/// loss (W, >= 0); `rotating` at the base speed. Other keys are ignored.
#[derive(Deserialize)]
struct LossFile {
    electric: Table1D,
    rotating: Table1D,
}

/// The loaded loss data and where it came from.
#[derive(Clone, Debug)]
pub struct BearingLosses {
    pub file: PathBuf,
    /// Electric loss (coils and amplifiers) over force, W.
    pub electric: Table1D,
    /// Rotating (core) loss over force at the base speed, W.
    pub rotating: Table1D,
}

/// The bearing's operating point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LossPoint {
    /// Drag torque on the shaft, opposing its rotation.
    pub torque_n_m: f64,
    /// Rotating loss taken from the shaft: eddy + hysteresis (= torque * speed).
    pub rotating_w: f64,
    pub eddy_w: f64,
    pub hysteresis_w: f64,
    /// Electric loss drawn by coils and amplifiers to hold the force.
    pub electric_w: f64,
}

/// The bearing model's parameters.
#[derive(Clone, Copy, Debug)]
pub struct BearingParameters {
    pub base_speed_rad_s: f64,
    pub eddy_fraction: f64,
}

impl BearingLosses {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: LossFile = table::load(&path)?;
        let losses = BearingLosses { file: path, electric: f.electric, rotating: f.rotating };
        losses.check()?;
        Ok(losses)
    }

    /// Shapes, force axes from 0 and losses >= 0; every message names the file.
    pub fn check(&self) -> Result<(), BlockError> {
        let file = &self.file;
        for (name, t) in [("electric", &self.electric), ("rotating", &self.rotating)] {
            table::in_file(file, t.check(name))?;
            if t.x[0] != 0.0 {
                return table::in_file(
                    file,
                    Err(format!("\"{name}.x\" (force, N) must start at 0, starts at {}", t.x[0])),
                );
            }
            if let Some((i, bad)) = t.y.iter().enumerate().find(|(_, v)| **v < 0.0) {
                return table::in_file(file, Err(format!("\"{name}.y[{i}]\" = {bad}: a loss cannot be negative")));
            }
        }
        Ok(())
    }

    /// The largest rotating loss at base speed (for the integrator's step check).
    pub fn max_rotating_w(&self) -> f64 {
        self.rotating.y.iter().fold(0.0, |a: f64, &b| a.max(b))
    }

    /// The losses at `force_n` and `speed_rad_s`. The force enters by its
    /// magnitude; the torque opposes the rotation and is 0 at rest.
    #[inline]
    pub fn at(&self, p: BearingParameters, force_n: f64, speed_rad_s: f64) -> LossPoint {
        let force_n = force_n.abs();
        // IMPACT summary section 7: linear interpolation over the force at base speed.
        let rotating_base_w = self.rotating.eval(force_n);
        let electric_w = self.electric.eval(force_n);
        let x = speed_rad_s / p.base_speed_rad_s;
        // Loss separation: P_eddy ~ w^2, P_hyst ~ w (Bertotti 1998, loss separation).
        let eddy_w = p.eddy_fraction * rotating_base_w * x * x;
        let hysteresis_w = (1.0 - p.eddy_fraction) * rotating_base_w * x.abs();
        // T = P / w: the eddy torque grows with speed, the hysteresis torque
        // is constant in magnitude; both oppose the rotation.
        let torque_n_m = (p.eddy_fraction * rotating_base_w * x + (1.0 - p.eddy_fraction) * rotating_base_w * sign(x))
            / p.base_speed_rad_s;
        LossPoint { torque_n_m, rotating_w: eddy_w + hysteresis_w, eddy_w, hysteresis_w, electric_w }
    }
}

/// `baseSpeed` must be > 0 (the losses are scaled by speed / baseSpeed).
pub fn check_parameters(base_speed_name: &'static str, p: BearingParameters) -> Result<(), BlockError> {
    if p.base_speed_rad_s > 0.0 {
        Ok(())
    } else {
        Err(BlockError::InvalidParameter {
            name: base_speed_name,
            value: p.base_speed_rad_s,
            reason: "must be > 0 (the rotating losses are scaled by speed / base speed)",
        })
    }
}

/// The largest slope dT/dw of the bearing torque away from zero speed: the
/// eddy part, eddyFraction * P_rot,max / baseSpeed^2 (for the RK4 check).
pub fn max_torque_slope(losses: &BearingLosses, p: BearingParameters) -> f64 {
    p.eddy_fraction * losses.max_rotating_w() / (p.base_speed_rad_s * p.base_speed_rad_s)
}

variable_group! {
    /// The bearing's loss file, base speed and eddy-current share, named
    /// `prefix` + lossFile, baseSpeed, eddyFraction (the flywheels say
    /// "bearing."); the loss file's description is the block's.
    pub(crate) group bearing_parameters(prefix, loss_file_doc) {
        #[doc = $loss_file_doc]
        #[parameter(name = concat!($prefix, "lossFile"))]
        loss_file: String = crate::mechanical::magnetic_losses::DEFAULT_LOSS_FILE,
        /// Speed at which the rotating losses of the loss file were given
        #[parameter(name = concat!($prefix, "baseSpeed"), unit = "rad/s", display_unit = "rpm", min = 0.0)]
        base_speed_rad_s: f64 = crate::mechanical::magnetic_losses::BASE_SPEED_RAD_S,
        /// Share of the rotating loss at base speed that is eddy-current loss (the rest is hysteresis)
        #[parameter(name = concat!($prefix, "eddyFraction"), unit = "1", min = 0.0, max = 1.0)]
        eddy_fraction: f64 = crate::mechanical::magnetic_losses::EDDY_FRACTION,
    }
    impl {
        #[inline]
        fn bearing(&self) -> crate::mechanical::magnetic_losses::BearingParameters {
            crate::mechanical::magnetic_losses::BearingParameters {
                base_speed_rad_s: self.base_speed_rad_s,
                eddy_fraction: self.eddy_fraction,
            }
        }

        /// The loss data named by the loss file parameter.
        fn load_losses(
            &self,
            resources: &fmu_runtime::Resources<'_>,
        ) -> Result<crate::mechanical::magnetic_losses::BearingLosses, fmu_runtime::BlockError> {
            crate::mechanical::magnetic_losses::BearingLosses::load(resources, &self.loss_file)
        }

        /// The base speed must be > 0 ([`crate::mechanical::magnetic_losses::check_parameters`]).
        fn check_base_speed(&self) -> Result<(), fmu_runtime::BlockError> {
            crate::mechanical::magnetic_losses::check_parameters(concat!($prefix, "baseSpeed"), self.bearing())
        }
    }
}

pub const EQ_INTERPOLATION: Equation = Equation {
    text: "P_el = electric(|F|), P_rot,b = rotating(|F|): linear interpolation over the force, clamped at the table ends",
    source: "IMPACT summary section 7 (electric and rotating losses interpolated for the force at the base speed)",
};

pub const EQ_SEPARATION: Equation = Equation {
    text: "x = w / baseSpeed; P_eddy = eddyFraction * P_rot,b * x^2; P_hyst = (1 - eddyFraction) * P_rot,b * |x|; \
           P_rot = P_eddy + P_hyst",
    source: "IMPACT summary section 7 (eddy losses ~ speed^2, hysteresis ~ speed); Bertotti, Hysteresis in Magnetism (1998), \
             loss separation; Fitzgerald, Kingsley & Umans, Electric Machinery, ch. 1 (core loss)",
};

pub const EQ_TORQUE: Equation = Equation {
    text: "T_bearing = (eddyFraction * P_rot,b * x + (1 - eddyFraction) * P_rot,b * sign(x)) / baseSpeed \
           (= P_rot / w, opposing the rotation; 0 at rest)",
    source: "P = T w (definition)",
};

pub const DEFAULT_DATA: &str = "Notional active magnetic bearing set for a flywheel rotor of about 200 kg \
    (magnetic_bearing_5kN.json, made up for this project, not measured data): force 0..5 kN; electric loss \
    (bias current, coil copper and amplifier losses) 40 W at no load rising quadratically to 415 W at 5 kN; \
    rotating core loss at the base speed of 1000 rad/s (9549 rpm) 150 W at no load rising to 850 W at 5 kN \
    (core losses grow with the square of the flux density, which grows with the force). \
    eddyFraction 0.6: 60 % of the rotating loss at base speed is eddy-current loss, 40 % hysteresis.";

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn shipped() -> BearingLosses {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
        BearingLosses::load(&Resources { dir: &dir }, DEFAULT_LOSS_FILE).unwrap()
    }

    const P: BearingParameters = BearingParameters { base_speed_rad_s: BASE_SPEED_RAD_S, eddy_fraction: EDDY_FRACTION };

    #[test]
    fn the_shipped_file_is_the_resource_and_valid() {
        let l = shipped();
        assert_eq!(std::fs::read_to_string(&l.file).unwrap(), LOSS_RESOURCE.contents);
        assert_eq!(l.max_rotating_w(), 850.0);
    }

    #[test]
    fn at_base_speed_the_rotating_loss_is_the_table_value() {
        let l = shipped();
        for f in [0.0, 1500.0, 2000.0, 4999.0] {
            let p = l.at(P, f, BASE_SPEED_RAD_S);
            assert!((p.rotating_w - l.rotating.eval(f)).abs() < 1e-9);
            assert!((p.torque_n_m * BASE_SPEED_RAD_S - p.rotating_w).abs() < 1e-9);
            assert_eq!(p.electric_w, l.electric.eval(f));
        }
    }

    #[test]
    fn eddy_scales_with_speed_squared_and_hysteresis_with_speed() {
        let l = shipped();
        let a = l.at(P, 2000.0, 300.0);
        let b = l.at(P, 2000.0, 600.0);
        assert!((b.eddy_w - 4.0 * a.eddy_w).abs() < 1e-9 * b.eddy_w);
        assert!((b.hysteresis_w - 2.0 * a.hysteresis_w).abs() < 1e-9 * b.hysteresis_w);
        // Torque opposes rotation in both directions and vanishes at rest.
        let n = l.at(P, 2000.0, -300.0);
        assert_eq!(n.torque_n_m, -a.torque_n_m);
        assert_eq!(n.rotating_w, a.rotating_w);
        assert_eq!(l.at(P, 2000.0, 0.0).torque_n_m, 0.0);
        // The force enters by its magnitude.
        assert_eq!(l.at(P, -2000.0, 300.0), a);
    }

    #[test]
    fn a_negative_loss_or_a_force_axis_not_from_zero_is_refused() {
        let mut l = shipped();
        l.rotating.y[2] = -1.0;
        assert!(l.check().unwrap_err().to_string().contains("\"rotating.y[2]\" = -1"));
        let mut l = shipped();
        l.electric.x[0] = 10.0;
        assert!(l.check().unwrap_err().to_string().contains("must start at 0"));
    }
}
