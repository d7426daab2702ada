//! Automatic Transmission (IMPACT Toolbox v3.00 summary, section 7): a set of
//! gear ratios with shifting determined by the engine speed and the throttle
//! setting. Each gear is the gear pair of [`super::coupling`]; the gear is a
//! discrete state that changes only at communication points, between an
//! upshift and a downshift schedule that are checked, when the schedule is
//! loaded, never to hunt between two gears.

use std::path::PathBuf;

use fmu_runtime::block_variables;
use fmu_runtime::table::{self, Table1D};
use fmu_runtime::variables::Variability;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log, Resource, Resources};
use serde::Deserialize;

use super::coupling;

/// The file name of the shipped notional schedule.
pub const DEFAULT_SCHEDULE_FILE: &str = "transmission_5speed.json";

pub const SCHEDULE_RESOURCE: Resource =
    Resource { file_name: DEFAULT_SCHEDULE_FILE, contents: include_str!("../../resources/transmission_5speed.json") };

/// Idle of the notional diesel, 700 rpm: the default engine speed input.
const IDLE_SPEED_RAD_S: f64 = 700.0 * std::f64::consts::PI / 30.0;

/// Relative tolerance on "minTimeInGear has passed" (communication points
/// are sums of step sizes).
const TIME_TOLERANCE: f64 = 1e-9;

/// The schedule file's JSON schema: `ratios` (drive / load speed, gear 1
/// first, > 0 and decreasing), `upshift[i]` and `downshift[i]` for
/// i = 0..n-2, each a [`Table1D`] of engine speed (rad/s) over throttle:
/// above `upshift[i]` gear i+1 shifts up to i+2, below `downshift[i]` gear
/// i+2 shifts down to i+1. Other keys are ignored.
#[derive(Deserialize)]
struct ScheduleFile {
    ratios: Vec<f64>,
    upshift: Vec<Table1D>,
    downshift: Vec<Table1D>,
}

/// The loaded gear set and shift schedule.
#[derive(Clone, Debug)]
pub struct Schedule {
    pub file: PathBuf,
    pub ratios: Vec<f64>,
    pub upshift: Vec<Table1D>,
    pub downshift: Vec<Table1D>,
}

impl Schedule {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: ScheduleFile = table::load(&path)?;
        let s = Schedule { file: path, ratios: f.ratios, upshift: f.upshift, downshift: f.downshift };
        table::in_file(&s.file, s.check())?;
        Ok(s)
    }

    pub fn gears(&self) -> usize {
        self.ratios.len()
    }

    /// The ratio of `gear` (1-based), clamped to the gears there are.
    #[inline]
    pub fn ratio(&self, gear: i32) -> f64 {
        self.ratios[(gear.max(1) as usize - 1).min(self.ratios.len() - 1)]
    }

    /// Shapes, ratios, positive speeds, and the two conditions that keep
    /// the shifting from hunting (checked at every breakpoint of both
    /// tables: the differences of piecewise-linear tables are linear
    /// between the union of their breakpoints, and constant outside).
    pub fn check(&self) -> Result<(), String> {
        let n = self.ratios.len();
        if n < 2 {
            return Err(format!("\"ratios\" needs at least 2 gears, has {n}"));
        }
        if let Some((i, r)) = self.ratios.iter().enumerate().find(|(_, r)| !(r.is_finite() && **r > 0.0)) {
            return Err(format!("\"ratios[{i}]\" = {r} must be > 0"));
        }
        if let Some(i) = (1..n).find(|&i| self.ratios[i] >= self.ratios[i - 1]) {
            return Err(format!(
                "\"ratios\" must decrease from gear 1 up: ratios[{}] = {} then ratios[{i}] = {}",
                i - 1,
                self.ratios[i - 1],
                self.ratios[i]
            ));
        }
        for (name, tables) in [("upshift", &self.upshift), ("downshift", &self.downshift)] {
            if tables.len() != n - 1 {
                return Err(format!("\"{name}\" needs {} tables (one per pair of gears), has {}", n - 1, tables.len()));
            }
            for (i, t) in tables.iter().enumerate() {
                t.check(&format!("{name}[{i}]"))?;
                if let Some((j, v)) = t.y.iter().enumerate().find(|(_, v)| **v <= 0.0) {
                    return Err(format!("\"{name}[{i}].y[{j}]\" = {v}: a shift speed must be > 0"));
                }
            }
        }
        for i in 0..n - 1 {
            // 1. After the upshift i+1 -> i+2 at engine speed w_up, the engine
            //    speed (same load speed) is w_up * r[i+1] / r[i]; it must lie
            //    above the downshift speed back to i+1 (and so, conversely, a
            //    downshift lands below the upshift speed).
            let step = self.ratios[i + 1] / self.ratios[i];
            for theta in union(&self.upshift[i].x, &self.downshift[i].x) {
                let (up, down) = (self.upshift[i].eval(theta), self.downshift[i].eval(theta));
                if down >= up * step {
                    return Err(format!(
                        "at throttle {theta}, downshift[{i}] (gear {} -> {}) = {down} rad/s is not below \
                         upshift[{i}] x ratio step = {up} x {step} = {} rad/s: the transmission would hunt \
                         between gears {} and {}",
                        i + 2,
                        i + 1,
                        up * step,
                        i + 1,
                        i + 2
                    ));
                }
            }
            // 2. In one gear, the downshift speed lies below the upshift speed.
            if i + 1 < n - 1 {
                for theta in union(&self.downshift[i].x, &self.upshift[i + 1].x) {
                    let (down, up) = (self.downshift[i].eval(theta), self.upshift[i + 1].eval(theta));
                    if down >= up {
                        return Err(format!(
                            "at throttle {theta}, gear {}: downshift[{i}] = {down} rad/s is not below \
                             upshift[{}] = {up} rad/s",
                            i + 2,
                            i + 1
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The sorted union of two axes (allocates: used only when loading).
fn union(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut u: Vec<f64> = a.iter().chain(b).copied().collect();
    u.sort_by(f64::total_cmp);
    u.dedup();
    u
}

/// The engine speeds at which `gear` shifts up and down at `throttle`
/// (clamped to 0..1); `None` where the gear has no neighbour that way.
#[inline]
pub fn shift_speeds(schedule: &Schedule, gear: i32, throttle: f64) -> (Option<f64>, Option<f64>) {
    let theta = throttle.clamp(0.0, 1.0);
    let up = (gear < schedule.gears() as i32).then(|| schedule.upshift[(gear - 1) as usize].eval(theta));
    let down = (gear > 1).then(|| schedule.downshift[(gear - 2) as usize].eval(theta));
    (up, down)
}

/// The shift decision at a communication point: +1, -1 or 0.
#[inline]
pub fn shift(schedule: &Schedule, gear: i32, throttle: f64, engine_speed_rad_s: f64) -> i32 {
    // IMPACT summary section 7: shifting on engine speed and throttle. On the shift
    // speed itself the shift is due: a Model Exchange event locator stops
    // exactly there, where the indicator crosses zero.
    match shift_speeds(schedule, gear, throttle) {
        (Some(up), _) if engine_speed_rad_s >= up => 1,
        (_, Some(down)) if engine_speed_rad_s <= down => -1,
        _ => 0,
    }
}

const EQ_SHIFT: Equation = Equation {
    text: "at each communication point or event, once minTimeInGear has passed since the last shift: gear -> gear + 1 if \
           engineSpeed >= upshift[gear](throttle); gear -> gear - 1 if engineSpeed <= downshift[gear - 1](throttle); \
           one gear at a time (in Model Exchange at the crossing itself, a state event, and at the dwell's end, a \
           time event)",
    source: "IMPACT summary section 7 (shifting determined by engine speed and throttle setting); schedules over throttle \
             as in Gillespie, Fundamentals of Vehicle Dynamics (1992), ch. 2 (automatic transmissions)",
};
const EQ_HYSTERESIS: Equation = Equation {
    text: "checked when the schedule is loaded: downshift[g](theta) < upshift[g](theta) * ratio[g+1] / ratio[g] and \
           downshift[g](theta) < upshift[g+1](theta) for every throttle theta",
    source: "definition (no hunting: the engine speed after a shift at a given load speed, w * ratio[g+1] / ratio[g], \
             lies on the far side of the threshold back)",
};
const EQ_GEAR: Equation = Equation {
    text: "ratio = ratios[gear]; drive.speed = ratio * load.speed; load.torque = efficiency * ratio * drive.torque \
           while power flows to the load, ratio * drive.torque / efficiency when it flows back",
    source: "Gillespie (1992), ch. 2 (T_out = N eta T_in); IMPACT summary section 7 (efficiency in the direction of power flow)",
};

block_variables! {
    /// A stepped automatic transmission shifting on engine speed and throttle.
    pub struct AutomaticTransmission {
        // drive.torque, load.speed
        use super::coupling::shafts_in {
            drive_torque_doc: "Torque sent by the drive side (engine or torque-converter turbine)",
            load_speed_doc: "Output shaft speed sent by the load side (final drive, sprocket)",
        };
        /// Throttle setting, 0..1 (values outside are clamped)
        #[input(name = "throttle", unit = "1", min = 0.0, max = 1.0)]
        throttle: f64 = 0.0,
        /// Engine speed the shift schedule is read at
        #[input(name = "engineSpeed", unit = "rad/s", display_unit = "rpm", min = 0.0, max = 260.0)]
        engine_speed_rad_s: f64 = IDLE_SPEED_RAD_S,

        /// Gear ratios and shift schedules (JSON; relative names are in the FMU's resources/)
        #[parameter(name = "scheduleFile")]
        schedule_file: String = DEFAULT_SCHEDULE_FILE,
        /// Mechanical efficiency in every gear, applied in the direction of positive power flow
        #[parameter(name = "efficiency", unit = "1", min = 0.0, max = 1.0)]
        efficiency: f64 = 0.94,
        /// Gear at the start
        #[parameter(name = "gearInitial", min = 1.0)]
        gear_initial: i32 = 1,
        /// Shortest time between two shifts
        #[parameter(name = "minTimeInGear", unit = "s", min = 0.0)]
        min_time_in_gear_s: f64 = 0.5,

        // drive.speed, load.torque, and the gear pair's equations
        use super::coupling::shafts_out;
        /// Gear engaged (1 = lowest; a discrete state, changed at communication points)
        #[output(name = "gear")]
        #[depends()]
        gear: i32 = 1,
        /// Ratio of the gear engaged, drive speed / load speed
        #[output(name = "ratio", unit = "1")]
        #[depends()]
        ratio: f64 = 4.0,
        /// Power lost in the gears (>= 0)
        #[output(name = "power.loss", unit = "W", display_unit = "kW")]
        #[depends(drive_torque_n_m, load_speed_rad_s)]
        power_loss_w: f64 = 0.0,

        /// Time of the last shift
        #[local(name = "lastShiftTime", unit = "s", variability = Some(Variability::Discrete))]
        last_shift_time_s: f64 = 0.0,
        /// True once the transmission has shifted
        #[local(name = "hasShifted")]
        has_shifted: bool = false,
    }
}

impl Block for AutomaticTransmission {
    const IDENTIFIER: &'static str = "AutomaticTransmission";
    const DESCRIPTION: &'static str =
        "Automatic transmission: gear ratios, shifting on engine speed and throttle with hysteresis, no hunting";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Automatic Transmission",
        purpose: "A stepped automatic transmission. Each gear is a rigid gear pair with a constant efficiency, \
            normal causality: the drive side (engine or torque-converter turbine) sends its torque, the load \
            side its speed. The gear changes at communication points, one gear at a time, when the engine speed \
            crosses the upshift or the downshift schedule at the present throttle. The two schedules are \
            separated (hysteresis) so that the engine speed after a shift lies on the far side of the threshold \
            back, and the schedule file is refused if they are not; minTimeInGear adds a dwell between shifts.",
        equations: &[EQ_GEAR, EQ_SHIFT, EQ_HYSTERESIS, coupling::EQ_LOSS],
        default_data: "Notional five-speed transmission for a ~20 t tracked vehicle with the notional 300 kW / \
            2400 rpm diesel (transmission_5speed.json, made up for this project, not measured data): ratios 4.0, \
            2.4, 1.6, 1.1, 0.8; upshift at 1400 rpm with the throttle closed, 1800 rpm at half and 2300 rpm at full \
            throttle; downshift at 750, 1000 and 1300 rpm; the largest ratio step (1 to 2, 0.6) keeps the engine \
            speed after any upshift at least 80 rpm above the downshift speed. Efficiency 0.94 in every gear, \
            minTimeInGear 0.5 s.",
        limitations: "Instantaneous shifts: no torque interruption, no clutch slip, no shift transient; the gear \
            is decided at the communication point from the inputs held there, and shows in the outputs of that \
            step. One efficiency for all gears. The hysteresis check assumes a rigid drive (engine speed = \
            ratio x load speed); behind a slipping torque converter, minTimeInGear is the remaining guard.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 10.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[SCHEDULE_RESOURCE];

    type Tables = Schedule;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<Schedule, BlockError> {
        Schedule::load(resources, &self.schedule_file)
    }

    fn validate(&self, s: &Schedule) -> Result<(), BlockError> {
        coupling::check_efficiency("efficiency", self.efficiency)?;
        if self.gear_initial as usize > s.gears() {
            return Err(BlockError::InvalidParameter {
                name: "gearInitial",
                value: self.gear_initial as f64,
                reason: "is not a gear of the schedule file (1 up to the number of ratios)",
            });
        }
        Ok(())
    }

    fn initialize(&mut self, s: &Schedule) {
        self.gear = self.gear_initial.clamp(1, s.gears() as i32);
        self.has_shifted = false;
        self.last_shift_time_s = 0.0;
    }

    fn discrete_update(&mut self, time: f64, s: &Schedule, log: &mut dyn Log) -> Result<(), BlockError> {
        let dwell_over = !self.has_shifted
            || time - self.last_shift_time_s >= self.min_time_in_gear_s - TIME_TOLERANCE * time.abs().max(1.0);
        if !dwell_over {
            return Ok(());
        }
        let change = shift(s, self.gear, self.throttle, self.engine_speed_rad_s);
        if change != 0 {
            let from = self.gear;
            self.gear += change;
            self.has_shifted = true;
            self.last_shift_time_s = time;
            log.event(format_args!(
                "AutomaticTransmission: gear {from} -> {} at t = {time} s (engine speed {} rad/s, throttle {})",
                self.gear, self.engine_speed_rad_s, self.throttle
            ));
        }
        Ok(())
    }

    // Model Exchange: the shift points as state events and the end of the
    // dwell in a gear as a time event, so each shift happens where the
    // schedule puts it, not at the next integrator step.
    const EVENT_INDICATORS: usize = 2;
    const SAMPLES_AT_INTEGRATOR_STEPS: bool = false;

    /// Positive while no shift is due: `z0 = upshift[gear](throttle) -
    /// engineSpeed`, `z1 = engineSpeed - downshift[gear - 1](throttle)` (the
    /// conditions of [`shift`]); 1 where the gear has no neighbour.
    fn event_indicators(&self, _time: f64, s: &Schedule, z: &mut [f64]) {
        let (up, down) = shift_speeds(s, self.gear, self.throttle);
        z[0] = up.map_or(1.0, |up| up - self.engine_speed_rad_s);
        z[1] = down.map_or(1.0, |down| self.engine_speed_rad_s - down);
    }

    /// The end of the dwell after a shift: a shift that fell due within it
    /// happens then.
    fn next_event_time(&self, _time: f64, _: &Schedule) -> Option<f64> {
        self.has_shifted.then_some(self.last_shift_time_s + self.min_time_in_gear_s)
    }

    fn outputs(&mut self, _time: f64, s: &Schedule) {
        self.ratio = s.ratio(self.gear);
        self.power_loss_w = self.transmit(self.ratio, self.efficiency, self.drive_torque_n_m, self.load_speed_rad_s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, assert_close, temp_file};

    type A = Harness<AutomaticTransmission>;

    const RATIOS: [f64; 5] = [4.0, 2.4, 1.6, 1.1, 0.8];

    /// Drives the transmission with a rigid engine (engineSpeed = drive.speed
    /// of the previous step, as a master would pass it on) through a load
    /// speed and throttle profile; returns the gear after every step.
    fn sweep(a: &mut A, h: f64, profile: impl Fn(f64) -> (f64, f64)) -> Vec<i32> {
        let mut gears = Vec::new();
        let t_end = 200.0;
        let n = (t_end / h) as usize;
        for k in 0..n {
            let t = k as f64 * h;
            let (load_speed, throttle) = profile(t / t_end);
            a.set("load.speed", load_speed);
            a.set("throttle", throttle);
            let w = a.get("drive.speed");
            a.set("engineSpeed", w);
            a.step(h);
            let g = a.get_int("gear");
            // The speed and torque relations hold in every gear.
            assert_eq!(a.get("ratio"), RATIOS[g as usize - 1]);
            assert_eq!(a.get("drive.speed"), RATIOS[g as usize - 1] * load_speed);
            gears.push(g);
        }
        gears
    }

    /// The gear changes, in order.
    fn shifts(gears: &[i32]) -> Vec<i32> {
        let mut out = vec![gears[0]];
        for &g in gears {
            if g != *out.last().unwrap() {
                out.push(g);
            }
        }
        out
    }

    #[test]
    fn a_slow_sweep_goes_through_every_gear_up_and_down_without_hunting() {
        let mut a = A::init(&[("drive.torque", 500.0)]);
        // Load speed 5 -> 220 -> 5 rad/s, throttle 0.2 -> 0.6 -> 0.2 over 200 s.
        let gears = sweep(&mut a, 0.01, |x| {
            let tri = 1.0 - (2.0 * x - 1.0).abs();
            (5.0 + 215.0 * tri, 0.2 + 0.4 * tri)
        });
        assert_eq!(shifts(&gears), vec![1, 2, 3, 4, 5, 4, 3, 2, 1]);
    }

    #[test]
    fn a_sweep_at_full_throttle_also_reaches_top_gear_and_comes_back() {
        let mut a = A::init(&[]);
        let gears = sweep(&mut a, 0.01, |x| (5.0 + 300.0 * (1.0 - (2.0 * x - 1.0).abs()), 1.0));
        assert_eq!(shifts(&gears), vec![1, 2, 3, 4, 5, 4, 3, 2, 1]);
    }

    #[test]
    fn the_torque_relation_holds_in_each_gear_and_in_both_directions_of_power_flow() {
        for (g, r) in RATIOS.iter().enumerate() {
            // Engine at 150 rad/s: between the half-throttle shift speeds, so the gear holds.
            let load_speed = 150.0 / r;
            let mut a = A::init_with(&[
                ("gearInitial", Value::Integer(g as i32 + 1)),
                ("drive.torque", Value::Real(300.0)),
                ("load.speed", Value::Real(load_speed)),
                ("engineSpeed", Value::Real(150.0)),
                ("throttle", Value::Real(0.5)),
            ]);
            a.step(0.01);
            assert_eq!(a.get_int("gear"), g as i32 + 1, "steady in gear");
            assert_close(a.get("drive.speed"), 150.0, 1e-14);
            assert_close(a.get("load.torque"), 0.94 * r * 300.0, 1e-14);
            a.set("drive.torque", -300.0);
            assert_close(a.get("load.torque"), -r * 300.0 / 0.94, 1e-14);
            // Power back from the load: the drive side gets 0.94 of it.
            assert_close(-300.0 * 150.0, 0.94 * a.get("load.torque") * load_speed, 1e-14);
            assert!(a.get("power.loss") > 0.0);
        }
    }

    #[test]
    fn kickdown_shifts_down_when_the_throttle_opens() {
        // In 3rd at 120 rad/s engine speed: above the half-throttle downshift
        // (104.7), below the full-throttle one (136.1).
        let mut a = A::init_with(&[
            ("gearInitial", Value::Integer(3)),
            ("throttle", Value::Real(0.5)),
            ("engineSpeed", Value::Real(120.0)),
        ]);
        a.step(0.01);
        assert_eq!(a.get_int("gear"), 3);
        a.set("throttle", 1.0);
        a.step(0.01);
        assert_eq!(a.get_int("gear"), 2);
        // The engine speed in 2nd, 120 * 2.4 / 1.6 = 180, is below the full-throttle upshift: it stays.
        a.set("engineSpeed", 180.0);
        a.run(2.0, 0.01);
        assert_eq!(a.get_int("gear"), 2);
    }

    #[test]
    fn one_gear_per_min_time_in_gear() {
        let mut a = A::init(&[("engineSpeed", 250.0), ("throttle", 0.0)]);
        let mut times = Vec::new();
        let mut last = a.get_int("gear");
        for _ in 0..300 {
            a.step(0.01);
            if a.get_int("gear") != last {
                last = a.get_int("gear");
                times.push(a.instance.time());
            }
        }
        assert_eq!(last, 5);
        assert_eq!(times.len(), 4);
        for w in times.windows(2) {
            assert_close(w[1] - w[0], 0.5, 1e-9);
        }
    }

    #[test]
    fn a_schedule_that_would_hunt_is_refused_naming_the_gears() {
        let bad = temp_file(
            "at_hunt.json",
            r#"{"ratios": [3.0, 1.5],
            "upshift": [{"x": [0, 1], "y": [200, 250]}], "downshift": [{"x": [0, 1], "y": [90, 130]}]}"#,
        );
        let e = A::init_err_with(&[("scheduleFile", Value::String(bad.to_str().unwrap()))]);
        assert!(
            e.contains("at_hunt.json") && e.contains("would hunt between gears 1 and 2") && e.contains("throttle 1"),
            "{e}"
        );
        let bad = temp_file(
            "at_ratios.json",
            r#"{"ratios": [1.5, 3.0],
            "upshift": [{"x": [0, 1], "y": [200, 250]}], "downshift": [{"x": [0, 1], "y": [90, 100]}]}"#,
        );
        let e = A::init_err_with(&[("scheduleFile", Value::String(bad.to_str().unwrap()))]);
        assert!(e.contains("must decrease"), "{e}");
        let e = A::init_err_with(&[("gearInitial", Value::Integer(6))]);
        assert!(e.contains("\"gearInitial\" = 6 is invalid"), "{e}");
        assert!(A::init_err(&[("efficiency", 0.0)]).contains("\"efficiency\" = 0"));
    }
}
