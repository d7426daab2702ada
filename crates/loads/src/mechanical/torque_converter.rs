//! Torque Converter (IMPACT Toolbox v3.00 summary, section 7): a hydrodynamic
//! pump and turbine; the capacity factor and the torque ratio, tabulated
//! over the speed ratio, give both shafts' torques from both shafts' speeds.
//! No explicit efficiency or compliance: the tables carry the variable
//! efficiency (IMPACT summary).
//!
//! Source: T. D. Gillespie, "Fundamentals of Vehicle Dynamics", SAE 1992,
//! chapter 2 ("Automatic Transmissions", torque converter): the capacity
//! factor K = N_e / sqrt(T_e) of the pump and the torque ratio
//! T_t / T_p, both functions of the speed ratio N_t / N_e; the efficiency
//! is speed ratio x torque ratio; the coupling point is where the torque
//! ratio falls to 1 and the stator starts to freewheel.

use std::path::PathBuf;

use fmu_runtime::block_variables;
use fmu_runtime::table::{self, Table1D};
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Resource, Resources};
use serde::Deserialize;

/// The file name of the shipped notional tables.
pub const DEFAULT_TABLE_FILE: &str = "torque_converter_300kW.json";

pub const TABLE_RESOURCE: Resource =
    Resource { file_name: DEFAULT_TABLE_FILE, contents: include_str!("../../resources/torque_converter_300kW.json") };

/// Idle of the notional diesel, 700 rpm = 700 pi / 30 rad/s: the default pump speed.
const IDLE_SPEED_RAD_S: f64 = 700.0 * std::f64::consts::PI / 30.0;

/// Tolerance on the efficiency check speed ratio x torque ratio <= 1.
const EFFICIENCY_TOLERANCE: f64 = 1e-12;

/// The table file's JSON schema: two [`Table1D`] over the speed ratio
/// (turbine / pump speed, covering exactly 0..1): `capacityFactor` K in
/// (rad/s)/sqrt(N.m), > 0, and `torqueRatio` turbine / pump torque, > 0.
#[derive(Deserialize)]
struct TableFile {
    #[serde(rename = "capacityFactor")]
    capacity_factor: Table1D,
    #[serde(rename = "torqueRatio")]
    torque_ratio: Table1D,
}

/// The loaded converter characteristics.
#[derive(Clone, Debug)]
pub struct Characteristics {
    pub file: PathBuf,
    pub capacity_factor: Table1D,
    pub torque_ratio: Table1D,
}

impl Characteristics {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: TableFile = table::load(&path)?;
        let c = Characteristics { file: path, capacity_factor: f.capacity_factor, torque_ratio: f.torque_ratio };
        table::in_file(&c.file, c.check())?;
        Ok(c)
    }

    /// Shapes, the speed-ratio axis 0..1, positive values, and no speed
    /// ratio where turbine power would exceed pump power.
    pub fn check(&self) -> Result<(), String> {
        for (name, t) in [("capacityFactor", &self.capacity_factor), ("torqueRatio", &self.torque_ratio)] {
            t.check(name)?;
            let (first, last) = (t.x[0], t.x[t.x.len() - 1]);
            if first != 0.0 || last != 1.0 {
                return Err(format!("\"{name}.x\" (speed ratio) must run from 0 to 1, runs from {first} to {last}"));
            }
            if let Some((i, bad)) = t.y.iter().enumerate().find(|(_, v)| **v <= 0.0) {
                return Err(format!("\"{name}.y[{i}]\" = {bad} must be > 0"));
            }
        }
        // Efficiency = SR * TR(SR) <= 1 (Gillespie ch. 2). On a segment where
        // TR = a + b SR, SR * TR is a parabola: check the ends and the vertex.
        let tr = &self.torque_ratio;
        for i in 0..tr.x.len() - 1 {
            let (s0, s1) = (tr.x[i], tr.x[i + 1]);
            let b = (tr.y[i + 1] - tr.y[i]) / (s1 - s0);
            let a = tr.y[i] - b * s0;
            let mut candidates = [s0, s1, s0];
            if b < 0.0 {
                candidates[2] = (-a / (2.0 * b)).clamp(s0, s1);
            }
            for s in candidates {
                let eta = s * (a + b * s);
                if eta > 1.0 + EFFICIENCY_TOLERANCE {
                    return Err(format!(
                        "\"torqueRatio\" gives an efficiency speed ratio x torque ratio = {eta} > 1 at speed ratio {s}"
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Both shafts' torques and what was looked up.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConverterPoint {
    /// Torque the pump takes from the engine (opposing positive pump speed).
    pub pump_torque_n_m: f64,
    /// Torque the turbine delivers to the transmission.
    pub turbine_torque_n_m: f64,
    /// Turbine / pump speed (0 while the pump is at rest).
    pub speed_ratio: f64,
    /// Turbine / pump torque in use.
    pub torque_ratio: f64,
    /// Pump power in minus turbine power out (>= 0).
    pub power_loss_w: f64,
}

impl Characteristics {
    /// The converter at a pump and a turbine speed. Negative pump speeds
    /// are taken as 0 (the engine does not turn backwards).
    #[inline]
    pub fn at(&self, pump_speed_rad_s: f64, turbine_speed_rad_s: f64) -> ConverterPoint {
        let wp = pump_speed_rad_s.max(0.0);
        let wt = turbine_speed_rad_s;
        let mut p = ConverterPoint::default();
        if wt <= wp {
            if wp == 0.0 {
                return p; // both at rest, or the turbine turned back with the pump at rest: no circulation modelled
            }
            // Gillespie ch. 2: SR = w_t / w_p; T_p = (w_p / K(SR))^2; T_t = TR(SR) T_p.
            // A turbine turning backwards (SR < 0) is clamped to the stall point.
            let sr = wt / wp;
            let k = self.capacity_factor.eval(sr);
            p.speed_ratio = sr;
            p.torque_ratio = self.torque_ratio.eval(sr);
            p.pump_torque_n_m = (wp / k) * (wp / k);
            p.turbine_torque_n_m = p.torque_ratio * p.pump_torque_n_m;
        } else {
            // Overrun (turbine faster than pump, engine braking): the turbine
            // drives the pump as a fluid coupling, the stator freewheeling
            // (torque ratio 1), with the capacity factor at the inverse speed
            // ratio; both torques brake the turbine and drive the pump.
            let sr_inverse = wp / wt;
            let k = self.capacity_factor.eval(sr_inverse);
            let t = (wt / k) * (wt / k);
            p.speed_ratio = if wp > 0.0 { wt / wp } else { 0.0 };
            p.torque_ratio = 1.0;
            p.pump_torque_n_m = -t;
            p.turbine_torque_n_m = -t;
        }
        // P_loss = T_p w_p - T_t w_t (P = T w).
        p.power_loss_w = p.pump_torque_n_m * wp - p.turbine_torque_n_m * wt;
        p
    }
}

const EQ_SPEED_RATIO: Equation = Equation {
    text: "SR = turbine.speed / pump.speed (pump.speed < 0 taken as 0; SR < 0 clamped to the stall point SR = 0)",
    source: "Gillespie, Fundamentals of Vehicle Dynamics (1992), ch. 2, torque converter (speed ratio)",
};
const EQ_CAPACITY: Equation = Equation {
    text: "T_p = (pump.speed / K(SR))^2, K = capacityFactor table, the torque the pump absorbs; pump.torque = -T_p, \
           the torque applied to the engine's shaft (negative while the pump loads it)",
    source: "Gillespie (1992), ch. 2: capacity factor K = N_e / sqrt(T_e)",
};
const EQ_TORQUE_RATIO: Equation = Equation {
    text: "turbine.torque = TR(SR) * T_p, TR = torqueRatio table; efficiency = SR * TR(SR) <= 1 (checked)",
    source: "Gillespie (1992), ch. 2: torque ratio and efficiency of the torque converter",
};
const EQ_OVERRUN: Equation = Equation {
    text: "turbine.speed > pump.speed: T = (turbine.speed / K(pump.speed / turbine.speed))^2, \
           T_p = turbine.torque = -T (pump.torque = T drives the engine)",
    source: "modelling choice stated here: in overrun the converter is a fluid coupling driven from the turbine \
             (stator freewheeling, torque ratio 1; Gillespie ch. 2: above the coupling point TR = 1)",
};
const EQ_LOSS: Equation = Equation {
    text: "power.loss = T_p * pump.speed - turbine.torque * turbine.speed = -pump.torque * pump.speed - \
           turbine.torque * turbine.speed (>= 0)",
    source: "conservation of energy (P = T w)",
};

block_variables! {
    /// A hydrodynamic torque converter with both shaft speeds in.
    pub struct TorqueConverter {
        /// Pump (impeller) speed: the engine speed
        #[input(name = "pump.speed", unit = "rad/s", display_unit = "rpm")]
        pump_speed_rad_s: f64 = IDLE_SPEED_RAD_S,
        /// Turbine speed: the transmission input speed
        #[input(name = "turbine.speed", unit = "rad/s", display_unit = "rpm")]
        turbine_speed_rad_s: f64 = 0.0,

        /// Capacity factor and torque ratio over the speed ratio (JSON; relative names are in the FMU's resources/)
        #[parameter(name = "tableFile")]
        table_file: String = DEFAULT_TABLE_FILE,

        /// Torque the pump applies to the engine's shaft, positive in the direction of positive speed (negative while it loads the engine)
        #[output(name = "pump.torque", unit = "N.m")]
        #[depends(pump_speed_rad_s, turbine_speed_rad_s)]
        pump_torque_n_m: f64 = 0.0,
        /// Torque the turbine delivers to the transmission
        #[output(name = "turbine.torque", unit = "N.m")]
        #[depends(pump_speed_rad_s, turbine_speed_rad_s)]
        turbine_torque_n_m: f64 = 0.0,
        /// Turbine speed / pump speed (0 while the pump is at rest)
        #[output(name = "speedRatio", unit = "1")]
        #[depends(pump_speed_rad_s, turbine_speed_rad_s)]
        speed_ratio: f64 = 0.0,
        /// Turbine torque / pump torque in use (1 in overrun)
        #[output(name = "torqueRatio", unit = "1")]
        #[depends(pump_speed_rad_s, turbine_speed_rad_s)]
        torque_ratio: f64 = 0.0,
        /// Power dissipated in the fluid (>= 0)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(pump_speed_rad_s, turbine_speed_rad_s)]
        power_loss_w: f64 = 0.0,
    }
}

impl Block for TorqueConverter {
    const IDENTIFIER: &'static str = "TorqueConverter";
    const DESCRIPTION: &'static str =
        "Torque converter: pump and turbine torques from capacity-factor and torque-ratio tables over speed ratio";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Torque Converter",
        purpose: "A hydrodynamic torque converter between an engine (pump side) and a transmission (turbine side), \
            multiplying the engine's torque at low speed ratio. Both shaft speeds come in; the torque the pump \
            applies to the engine's shaft and the turbine's torque on the transmission go out, both under the one \
            sign rule of every shaft port (positive in the direction of positive speed: pump.torque is negative \
            while the pump loads the engine, so it connects to EngineSpeedOut's shaft.torque without a sign \
            change). The capacity factor K (pump \
            speed / sqrt(pump torque)) and the torque ratio are tables over the speed ratio, so the efficiency \
            (speed ratio x torque ratio) varies with the operating point; there is no separate efficiency and no \
            compliance.",
        equations: &[EQ_SPEED_RATIO, EQ_CAPACITY, EQ_TORQUE_RATIO, EQ_OVERRUN, EQ_LOSS],
        default_data: "Notional converter for the notional 300 kW / 2400 rpm diesel of the engines library \
            (torque_converter_300kW.json, made up for this project, not measured data): capacity factor 5 \
            (rad/s)/sqrt(N.m) at stall (47.7 rpm/sqrt(N.m)), putting the full-throttle stall point near 1800 rpm \
            and 1420 N.m, rising to 6.6 at the coupling point and steeply towards speed ratio 1 (150 there); \
            torque ratio 2.2 at stall falling piecewise linearly to 1 at the coupling point, speed ratio 0.85, and 1 \
            above it. Efficiency peaks at about 0.85 near speed ratio 0.84 below the coupling point, then rises \
            with the speed ratio in the coupling range.",
        limitations: "Steady-state characteristics: no fluid inertia, no lock-up clutch, no compliance. K at speed \
            ratio 1 is finite in a table, so a small torque remains at zero slip and the torque changes sign with \
            a small step when the turbine overtakes the pump. Overrun uses the same K table at the inverse speed \
            ratio with torque ratio 1, an approximation (real converters have a separate, lower overrun \
            capacity). A negative pump speed is taken as 0; a turbine turning backwards is held at the stall \
            point of the tables, and with the pump at rest no torque is transmitted.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[TABLE_RESOURCE];

    type Tables = Characteristics;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<Characteristics, BlockError> {
        Characteristics::load(resources, &self.table_file)
    }

    fn outputs(&mut self, _time: f64, c: &Characteristics) {
        let p = c.at(self.pump_speed_rad_s, self.turbine_speed_rad_s);
        // Applied to the engine's shaft: the negative of what the pump absorbs (blocks.md sign rule).
        self.pump_torque_n_m = -p.pump_torque_n_m;
        self.turbine_torque_n_m = p.turbine_torque_n_m;
        self.speed_ratio = p.speed_ratio;
        self.torque_ratio = p.torque_ratio;
        self.power_loss_w = p.power_loss_w;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, assert_close, temp_file};

    type T = Harness<TorqueConverter>;

    fn at(pump: f64, turbine: f64) -> T {
        T::init(&[("pump.speed", pump), ("turbine.speed", turbine)])
    }

    #[test]
    fn the_stall_point_matches_the_tables() {
        // 1800 rpm at stall: T_p = (188.5 / 5)^2, T_t = 2.2 T_p.
        let w = 1800.0 * std::f64::consts::PI / 30.0;
        let mut t = at(w, 0.0);
        assert_close(-t.get("pump.torque"), (w / 5.0).powi(2), 1e-14);
        assert_close(t.get("turbine.torque"), 2.2 * -t.get("pump.torque"), 1e-14);
        assert!((-t.get("pump.torque") - 1421.2).abs() < 0.1, "{}", -t.get("pump.torque"));
        assert_eq!(t.get("power.loss"), -t.get("pump.torque") * w, "at stall all pump power is lost");
    }

    #[test]
    fn the_coupling_point_matches_the_tables() {
        let mut t = at(200.0, 170.0);
        assert_close(t.get("speedRatio"), 0.85, 1e-15);
        assert_eq!(t.get("torqueRatio"), 1.0);
        assert_close(-t.get("pump.torque"), (200.0 / 6.6f64).powi(2), 1e-14);
        assert_eq!(t.get("turbine.torque"), -t.get("pump.torque"));
        // Efficiency SR * TR = 0.85: loss = 0.15 of the pump power.
        assert_close(t.get("power.loss"), 0.15 * -t.get("pump.torque") * 200.0, 1e-12);
    }

    #[test]
    fn between_breakpoints_turbine_torque_is_torque_ratio_times_pump_torque() {
        let mut t = at(250.0, 0.0);
        for &sr in &[0.05, 0.33, 0.62, 0.77, 0.93] {
            t.set("turbine.speed", 250.0 * sr);
            let c = t.tables().clone();
            let (k, tr) = (c.capacity_factor.eval(sr), c.torque_ratio.eval(sr));
            assert_close(-t.get("pump.torque"), (250.0 / k).powi(2), 1e-13);
            assert_close(t.get("turbine.torque"), tr * -t.get("pump.torque"), 1e-13);
            assert!(t.get("power.loss") >= 0.0);
        }
    }

    #[test]
    fn in_overrun_the_turbine_drives_the_pump_and_power_is_still_lost() {
        let mut t = at(100.0, 200.0);
        let k = t.tables().capacity_factor.eval(0.5);
        assert_close(-t.get("pump.torque"), -(200.0 / k).powi(2), 1e-14);
        assert_eq!(t.get("turbine.torque"), -t.get("pump.torque"));
        assert_close(t.get("power.loss"), (200.0 / k).powi(2) * 100.0, 1e-13);
        assert_close(t.get("speedRatio"), 2.0, 1e-15);
        // At rest: nothing.
        let mut t = at(0.0, 0.0);
        assert_eq!((-t.get("pump.torque"), t.get("turbine.torque")), (0.0, 0.0));
    }

    #[test]
    fn a_table_with_an_efficiency_above_one_or_a_short_axis_is_refused() {
        let bad = temp_file(
            "tc_eta.json",
            r#"{"capacityFactor": {"x": [0, 1], "y": [5, 50]},
            "torqueRatio": {"x": [0, 0.5, 1], "y": [2.2, 2.1, 1]}}"#,
        );
        let e = T::init_err_with(&[("tableFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("tc_eta.json") && e.contains("efficiency") && e.contains("> 1"), "{e}");
        let bad = temp_file(
            "tc_axis.json",
            r#"{"capacityFactor": {"x": [0, 0.9], "y": [5, 50]},
            "torqueRatio": {"x": [0, 1], "y": [2, 1]}}"#,
        );
        let e = T::init_err_with(&[("tableFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("must run from 0 to 1"), "{e}");
        let bad = temp_file(
            "tc_zero.json",
            r#"{"capacityFactor": {"x": [0, 1], "y": [0, 50]},
            "torqueRatio": {"x": [0, 1], "y": [2, 1]}}"#,
        );
        let e = T::init_err_with(&[("tableFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("\"capacityFactor.y[0]\" = 0 must be > 0"), "{e}");
    }
}
