//! The engine physics both blocks share, written once: the normalized
//! performance map scaled by rated power and speed, the throttle lag, the
//! drag torque, the fuel flow and the parameter checks.
//!
//! Sources:
//! - IMPACT Toolbox v3.00 description (the IMPACT summary, section 2 "Engines"): the
//!   quasi-steady structure (throttle lag limited to 0..1 feeding a
//!   steady-state torque table over speed and throttle; tables scaled by rated
//!   power and speed; SFC table independent of the power rating; Coulomb plus
//!   speed-dependent drag while the shaft turns; speeds below
//!   epsilon = 2.2204e-16 are zero; fuel mass integrated down from its initial
//!   value; engine off when `on` is false or fuel is below epsilon).
//! - J. B. Heywood, "Internal Combustion Engine Fundamentals", McGraw-Hill,
//!   1988, chapter 2 ("Brake torque and power": P = 2 pi N T = T w;
//!   "Specific fuel consumption and efficiency": sfc = m_dot_f / P).

use std::path::{Path, PathBuf};

use fmu_runtime::table::{self, Table2D};
use fmu_runtime::{BlockError, Equation, Resource, Resources};
use serde::Deserialize;

/// Speeds below this are zero rpm; fuel below this (kg) is an empty tank.
/// IMPACT summary section 2: "shaft speeds less than epsilon, defined as 2.2204 E-16,
/// are considered zero rpm" and "when the mass of fuel remaining is less than
/// epsilon, the engine is shut off".
pub const EPSILON: f64 = 2.2204e-16;

/// The file name of the shipped notional map (the `mapFile` default).
pub const DEFAULT_MAP_FILE: &str = "diesel_300kW.json";

/// The shipped map, copied into each engine FMU's `resources/`.
pub const MAP_RESOURCE: Resource =
    Resource { file_name: DEFAULT_MAP_FILE, contents: include_str!("../resources/diesel_300kW.json") };

/// Default rated power: a notional 300 kW diesel for the ~20 t hybrid tracked vehicle.
pub const RATED_POWER_W: f64 = 300.0e3;
/// Default rated speed: 2400 rpm = 2400 * 2 pi / 60 rad/s.
pub const RATED_SPEED_RAD_S: f64 = 2400.0 * std::f64::consts::PI / 30.0;

/// Largest `h * |lambda|` accepted for the internal RK4 step, where lambda is
/// the fastest eigenvalue of the block's linearized dynamics. The classical
/// RK4's stability function R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 has
/// |R(z)| <= 1 on the negative real axis down to z = -2.785 (Hairer & Wanner,
/// "Solving Ordinary Differential Equations II", section IV.2); 2 leaves a margin.
pub const RK4_STABILITY_LIMIT: f64 = 2.0;

/// How close the normalized torque at (speed 1, throttle 1) must be to 1.
const NORMALIZATION_TOLERANCE: f64 = 1e-9;

/// The map file's JSON schema: two [`Table2D`] objects over the same kind of
/// axes, `x` = speed / ratedSpeed (1), `y` = throttle (1, covering 0..1).
/// `torque.z` is developed torque / rated torque (1 at x = 1, y = 1);
/// `sfc.z` is specific fuel consumption in kg/J. Other keys (a
/// `description`) are ignored.
#[derive(Deserialize)]
struct MapFile {
    torque: Table2D,
    sfc: Table2D,
}

/// The loaded map, with the file it came from (for error messages).
#[derive(Clone, Debug)]
pub struct EngineMap {
    pub file: PathBuf,
    /// Normalized developed torque over (normalized speed, throttle).
    pub torque: Table2D,
    /// Specific fuel consumption (kg/J) over (normalized speed, throttle).
    pub sfc: Table2D,
}

/// Rated point of the engine the map is scaled to.
#[derive(Clone, Copy, Debug)]
pub struct Rating {
    pub power_w: f64,
    pub speed_rad_s: f64,
}

impl Rating {
    /// T_rated = P_rated / w_rated (Heywood 1988, ch. 2, brake torque and power: P = T w).
    #[inline]
    pub fn torque_n_m(&self) -> f64 {
        self.power_w / self.speed_rad_s
    }
}

/// The developed quantities at one operating point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OperatingPoint {
    /// Developed (combustion) torque, before drag (N.m).
    pub torque_n_m: f64,
    /// Developed power T_dev * w (W), >= 0.
    pub power_w: f64,
    /// Specific fuel consumption (kg/J); 0 while the engine is off.
    pub sfc_kg_j: f64,
    /// Fuel drawn from the tank (kg/s), >= 0.
    pub fuel_mass_flow_kg_s: f64,
}

impl EngineMap {
    /// Reads the map named by the `mapFile` parameter (relative names are in
    /// the FMU's `resources/`) and checks the shape of both tables.
    pub fn load(resources: &Resources<'_>, map_file: &str) -> Result<Self, BlockError> {
        Self::load_path(&resources.resolve(map_file))
    }

    pub fn load_path(path: &Path) -> Result<Self, BlockError> {
        let file: MapFile = table::load(path)?;
        table::in_file(path, file.torque.check("torque"))?;
        table::in_file(path, file.sfc.check("sfc"))?;
        Ok(EngineMap { file: path.to_path_buf(), torque: file.torque, sfc: file.sfc })
    }

    fn error(&self, reason: String) -> BlockError {
        BlockError::Table { file: self.file.display().to_string(), reason }
    }

    /// Checks what the shape checks cannot: the throttle axes cover 0..1,
    /// the torque map is normalized (1 at speed 1, throttle 1, so that the
    /// developed power at the rated point is ratedPower), and no value is
    /// negative (developed power >= 0, fuel never flows back into the tank).
    /// Called from `validate`; allocates only to build an error.
    pub fn check(&self) -> Result<(), BlockError> {
        for (name, t) in [("torque", &self.torque), ("sfc", &self.sfc)] {
            let (y0, y1) = (t.y[0], t.y[t.y.len() - 1]);
            if y0 > 0.0 || y1 < 1.0 {
                return Err(self.error(format!("throttle axis \"{name}.y\" spans [{y0}, {y1}]; it must cover 0..1")));
            }
            for (i, row) in t.z.iter().enumerate() {
                if let Some(j) = row.iter().position(|&v| v < 0.0) {
                    return Err(self.error(format!("\"{name}.z[{i}][{j}]\" = {} is negative", row[j])));
                }
            }
        }
        let (x0, x1) = (self.torque.x[0], self.torque.x[self.torque.x.len() - 1]);
        if x0 > 1.0 || x1 < 1.0 {
            return Err(
                self.error(format!("speed axis \"torque.x\" spans [{x0}, {x1}]; it must contain the rated speed 1"))
            );
        }
        let rated = self.torque.eval(1.0, 1.0);
        if (rated - 1.0).abs() > NORMALIZATION_TOLERANCE {
            return Err(self.error(format!(
                "normalized torque at (speed 1, throttle 1) is {rated}, must be 1 \
                 (the map is scaled so that full throttle at rated speed develops ratedPower)"
            )));
        }
        Ok(())
    }

    /// The steepest slope of normalized torque over normalized speed,
    /// max |d tau_n / d x| over every segment of every throttle column; used
    /// to bound the speed dynamics' eigenvalue for the step-size check.
    pub fn max_speed_slope(&self) -> f64 {
        let t = &self.torque;
        let mut slope: f64 = 0.0;
        for i in 1..t.x.len() {
            let dx = t.x[i] - t.x[i - 1];
            for j in 0..t.y.len() {
                slope = slope.max(((t.z[i][j] - t.z[i - 1][j]) / dx).abs());
            }
        }
        slope
    }

    /// The developed torque, power, SFC and fuel flow at effective shaft
    /// speed `speed_rad_s` (already through [`effective_speed`]) and lagged
    /// throttle `throttle`. Allocation-free.
    #[inline]
    pub fn operating_point(&self, rating: Rating, speed_rad_s: f64, throttle: f64, running: bool) -> OperatingPoint {
        if !running {
            // IMPACT summary section 2: "Off stops fuel consumption and torque developed
            // from combustion."
            return OperatingPoint::default();
        }
        // Normalized speed x = w / w_rated (IMPACT summary: tables scaled with rated speed).
        let x = speed_rad_s / rating.speed_rad_s;
        // T_dev = T_rated * tau_n(x, theta) (IMPACT summary: tables scaled with rated
        // power and speed; T_rated = P_rated / w_rated, Heywood ch. 2).
        let torque_n_m = rating.torque_n_m() * self.torque.eval(x, throttle);
        // P_dev = T_dev * w (Heywood 1988, ch. 2: P = 2 pi N T with w = 2 pi N), >= 0.
        let power_w = (torque_n_m * speed_rad_s).max(0.0);
        // sfc from the table, independent of the rating (IMPACT summary section 2).
        let sfc_kg_j = self.sfc.eval(x, throttle);
        // m_dot_f = sfc * P (Heywood 1988, ch. 2, specific fuel consumption: sfc = m_dot_f / P).
        let fuel_mass_flow_kg_s = sfc_kg_j * power_w;
        OperatingPoint { torque_n_m, power_w, sfc_kg_j, fuel_mass_flow_kg_s }
    }
}

/// Speeds below epsilon are zero (IMPACT summary section 2); a shaft turning backwards
/// is treated as standing (the engine cannot run in reverse).
#[inline]
pub fn effective_speed(speed_rad_s: f64) -> f64 {
    if speed_rad_s < EPSILON { 0.0 } else { speed_rad_s }
}

/// T_drag = T_coulomb + b w while the shaft turns, 0 at rest (IMPACT summary section 2:
/// "a constant Coulombic drag torque and a speed-dependent drag torque ...
/// active when the engine shaft is turning"). `speed_rad_s` is effective.
#[inline]
pub fn drag_torque(speed_rad_s: f64, coulomb_n_m: f64, viscous_n_m_s_rad: f64) -> f64 {
    if speed_rad_s > 0.0 { coulomb_n_m + viscous_n_m_s_rad * speed_rad_s } else { 0.0 }
}

/// The engine burns fuel only when switched on and with fuel in the tank
/// (IMPACT summary section 2: off, or fuel below epsilon, shuts the engine off).
#[inline]
pub fn is_running(on: bool, fuel_mass_kg: f64) -> bool {
    on && fuel_mass_kg > EPSILON
}

/// d theta / dt = (theta_cmd - theta) / tau, theta_cmd = clamp(throttle, 0, 1)
/// while running and 0 while off (IMPACT summary section 2: first-order lag with
/// limits so that combustion rates stay in 0..1; the limit on theta itself
/// is the state's declared [0, 1], applied by the runtime's integrator).
#[inline]
pub fn throttle_lag_derivative(throttle_cmd: f64, lagged: f64, time_constant_s: f64, running: bool) -> f64 {
    let target = if running { throttle_cmd.clamp(0.0, 1.0) } else { 0.0 };
    (target - lagged) / time_constant_s
}

/// d m_fuel / dt = -m_dot_f, and no flow from an empty tank (IMPACT summary section 2:
/// "the mass of fuel consumed is subtracted from the initial mass of fuel").
/// The check here keeps every RK4 stage consistent; the runtime clamps the
/// state to >= 0 after the sub-step.
#[inline]
pub fn fuel_mass_derivative(fuel_mass_kg: f64, fuel_mass_flow_kg_s: f64) -> f64 {
    if fuel_mass_kg > EPSILON { -fuel_mass_flow_kg_s } else { 0.0 }
}

/// The parameter checks both engines share (those a min/max cannot say).
/// Values are finite here: the runtime refuses NaN and infinities on set.
pub fn validate_common(
    map: &EngineMap,
    rating: Rating,
    throttle_time_constant_s: f64,
    max_step_s: f64,
) -> Result<(), BlockError> {
    if rating.power_w <= 0.0 {
        return Err(BlockError::InvalidParameter { name: "ratedPower", value: rating.power_w, reason: "must be > 0" });
    }
    if rating.speed_rad_s <= 0.0 {
        return Err(BlockError::InvalidParameter {
            name: "ratedSpeed",
            value: rating.speed_rad_s,
            reason: "must be > 0 (the map is normalized by it)",
        });
    }
    if throttle_time_constant_s <= 0.0 {
        return Err(BlockError::InvalidParameter {
            name: "throttleTimeConstant",
            value: throttle_time_constant_s,
            reason: "must be > 0 (a first-order lag needs a time constant)",
        });
    }
    if max_step_s / throttle_time_constant_s > RK4_STABILITY_LIMIT {
        return Err(BlockError::InvalidParameter {
            name: "integrator.maxStep",
            value: max_step_s,
            reason: "must be <= 2 * throttleTimeConstant for the RK4 sub-steps to be stable",
        });
    }
    map.check()
}

/// Documentation equations shared by both blocks.
pub const EQ_LAG: Equation = Equation {
    text: "theta = throttleLagged; d(theta)/dt = (theta_cmd - theta) / throttleTimeConstant, \
           theta_cmd = clamp(throttle, 0, 1) while running, 0 while off; theta held to [0, 1]",
    source: "IMPACT summary section 2 (first-order throttle lag with limits 0..1)",
};
pub const EQ_SPEED: Equation = Equation {
    text: "w = shaft speed if shaft speed >= 2.2204e-16 rad/s, else 0",
    source: "IMPACT summary section 2 (speeds below epsilon are zero rpm)",
};
pub const EQ_TORQUE: Equation = Equation {
    text: "torque = T_dev = (ratedPower / ratedSpeed) * tau_n(w / ratedSpeed, theta), tau_n(1, 1) = 1",
    source: "IMPACT summary section 2 (table scaled by rated power and speed); Heywood 1988, ch. 2, brake torque and power (P = T w)",
};
pub const EQ_DRAG: Equation = Equation {
    text: "T_drag = dragCoulomb + dragViscous * w if w > 0, else 0",
    source: "IMPACT summary section 2 (Coulomb and speed-dependent drag while turning)",
};
pub const EQ_POWER: Equation =
    Equation { text: "P_dev = T_dev * w", source: "Heywood 1988, ch. 2, brake torque and power (P = 2 pi N T)" };
pub const EQ_FUEL: Equation = Equation {
    text: "fuel.massFlow = sfc(w / ratedSpeed, theta) * P_dev; d(fuel.mass)/dt = -fuel.massFlow; fuel.mass >= 0",
    source: "Heywood 1988, ch. 2, specific fuel consumption (sfc = m_dot_f / P); IMPACT summary section 2 (SFC table \
             independent of rating, \
             fuel subtracted from the initial mass)",
};
pub const EQ_OFF: Equation = Equation {
    text: "running = on and fuel.mass > 2.2204e-16; not running: T_dev = 0, fuel.massFlow = 0, sfc = 0",
    source: "IMPACT summary section 2 (off stops fuel consumption and developed torque; shut-off when fuel < epsilon)",
};

/// Default data basis, shared by both blocks' documentation.
pub const DEFAULT_DATA: &str = "Notional 300 kW diesel rated at 2400 rpm (251.3 rad/s), rated torque 1194 N.m, \
    sized for a ~20 t hybrid-electric tracked combat vehicle whose diesel drives a generator. \
    Map diesel_300kW.json (normalized, made up for this project, not measured data): full-throttle torque \
    rising from 0.5 at standstill to a peak of 1.25 at 0.6 of rated speed (25 % torque backup, typical of a \
    turbocharged diesel), 1 at rated speed, then a governor droop to 0 at 1.15 of rated speed; torque \
    proportional to throttle (throttle = combustion rate as a fraction of the full steady-state rating). \
    SFC 204..220 g/(kW.h) at full load (best near 0.7 of rated speed), rising to about 260 g/(kW.h) at \
    quarter load and 2x at zero throttle. Throttle time constant 0.3 s (turbocharger and air/fuel \
    equilibrium). Drag 40 N.m + 0.25 N.m.s/rad (about 103 N.m, 9 % of rated torque, at rated speed). \
    Fuel 600 kg (about 715 l of diesel at 0.84 kg/l).";

/// Limitations shared by both blocks' documentation.
pub const LIMITATIONS: &str = "Quasi-steady: torque and SFC are steady-state map values at the lagged throttle; \
    no starter, idle governor or combustion dynamics beyond the first-order lag. The map is clamped at its \
    ends (no extrapolation): above 1.15 of rated speed the developed torque is 0 (governor cut-off). \
    Negative shaft speeds are treated as zero (the engine does not run backwards). Drag is zero at rest, \
    as the IMPACT summary says, so there is no static friction. While the engine is off the throttle lag relaxes to 0, \
    so a restart ramps up through the lag. The empty-tank warning is sent at the communication point \
    after the tank ran dry.";

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> EngineMap {
        EngineMap::load_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("resources").join(DEFAULT_MAP_FILE)).unwrap()
    }

    fn rating() -> Rating {
        Rating { power_w: RATED_POWER_W, speed_rad_s: RATED_SPEED_RAD_S }
    }

    #[test]
    fn the_shipped_map_is_valid_and_normalized() {
        let m = shipped();
        m.check().unwrap();
        assert_eq!(m.torque.eval(1.0, 1.0), 1.0);
        // The shipped resource is the file on disk.
        let text = std::fs::read_to_string(&m.file).unwrap();
        assert_eq!(text, MAP_RESOURCE.contents);
    }

    #[test]
    fn rated_point_develops_rated_power() {
        let op = shipped().operating_point(rating(), RATED_SPEED_RAD_S, 1.0, true);
        assert!((op.power_w - RATED_POWER_W).abs() < 1e-9 * RATED_POWER_W, "{}", op.power_w);
        assert!((op.torque_n_m - 300.0e3 / (80.0 * std::f64::consts::PI)).abs() < 1e-9);
        // 220 g/(kW.h) at rated, shipped as 6.111e-8 kg/J.
        assert!((op.sfc_kg_j * 3.6e9 - 220.0).abs() < 0.1, "{}", op.sfc_kg_j * 3.6e9);
        assert_eq!(op.fuel_mass_flow_kg_s, op.sfc_kg_j * op.power_w);
    }

    #[test]
    fn rated_power_is_the_peak_of_the_full_throttle_curve() {
        let m = shipped();
        let p = |x: f64| m.operating_point(rating(), x * RATED_SPEED_RAD_S, 1.0, true).power_w;
        for k in 0..=1200 {
            let x = k as f64 / 1000.0;
            assert!(p(x) <= RATED_POWER_W * (1.0 + 1e-12), "P({x}) = {}", p(x));
        }
    }

    #[test]
    fn off_develops_nothing_and_burns_nothing() {
        assert_eq!(shipped().operating_point(rating(), 200.0, 1.0, false), OperatingPoint::default());
        assert!(!is_running(false, 10.0));
        assert!(!is_running(true, 0.0));
        assert!(!is_running(true, 1e-16));
        assert!(is_running(true, 1e-3));
    }

    #[test]
    fn small_and_negative_speeds_are_zero_and_drag_only_while_turning() {
        assert_eq!(effective_speed(1e-16), 0.0);
        assert_eq!(effective_speed(-5.0), 0.0);
        assert_eq!(effective_speed(3e-16), 3e-16);
        assert_eq!(drag_torque(0.0, 40.0, 0.25), 0.0);
        assert_eq!(drag_torque(100.0, 40.0, 0.25), 65.0);
    }

    #[test]
    fn the_lag_command_is_clamped_and_relaxes_to_zero_when_off() {
        assert_eq!(throttle_lag_derivative(2.0, 0.5, 0.5, true), 1.0);
        assert_eq!(throttle_lag_derivative(-1.0, 0.5, 0.5, true), -1.0);
        assert_eq!(throttle_lag_derivative(1.0, 0.5, 0.5, false), -1.0);
        assert_eq!(fuel_mass_derivative(0.0, 0.3), 0.0);
        assert_eq!(fuel_mass_derivative(1.0, 0.3), -0.3);
    }

    #[test]
    fn parameter_checks_name_the_parameter() {
        let m = shipped();
        let e = validate_common(&m, Rating { power_w: 0.0, ..rating() }, 0.3, 5e-3).unwrap_err();
        assert!(e.to_string().contains("ratedPower"), "{e}");
        let e = validate_common(&m, Rating { speed_rad_s: 0.0, ..rating() }, 0.3, 5e-3).unwrap_err();
        assert!(e.to_string().contains("ratedSpeed"), "{e}");
        let e = validate_common(&m, rating(), 0.0, 5e-3).unwrap_err();
        assert!(e.to_string().contains("throttleTimeConstant"), "{e}");
        let e = validate_common(&m, rating(), 1e-3, 5e-3).unwrap_err();
        assert!(e.to_string().contains("integrator.maxStep"), "{e}");
        validate_common(&m, rating(), 0.3, 5e-3).unwrap();
    }

    #[test]
    fn a_map_not_normalized_or_not_covering_the_throttle_range_is_refused() {
        let mut m = shipped();
        m.torque.z[8][4] = 0.9;
        let e = m.check().unwrap_err().to_string();
        assert!(e.contains(DEFAULT_MAP_FILE) && e.contains("(speed 1, throttle 1) is 0.9"), "{e}");
        let mut m = shipped();
        m.sfc.y = vec![0.1, 0.25, 0.5, 0.75, 1.0];
        let e = m.check().unwrap_err().to_string();
        assert!(e.contains("sfc.y") && e.contains("cover 0..1"), "{e}");
        let mut m = shipped();
        m.sfc.z[3][2] = -1e-8;
        assert!(m.check().unwrap_err().to_string().contains("sfc.z[3][2]"));
    }

    #[test]
    fn rk4_stability_limit_is_inside_the_real_stability_interval() {
        let r = |z: f64| 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        assert!(r(-RK4_STABILITY_LIMIT).abs() <= 1.0);
        assert!(r(-2.78).abs() <= 1.0 && r(-2.79).abs() > 1.0);
    }

    #[test]
    fn the_steepest_speed_slope_is_the_governor_droop() {
        // (1.0 - 0.6) / 0.05 = 8 at full throttle.
        assert!((shipped().max_speed_slope() - 8.0).abs() < 1e-9);
    }
}
