//! Mobility (IMPACT Toolbox v3.00 summary, section 9): the reference speed (and
//! an operating-mode code) as a function of time and of the vehicle's
//! distance along its path, leg by leg from a mission file, and a weapon
//! trigger at the start of each leg that carries a weapon event.
//!
//! The IMPACT summary's standard mission format is not public; ours is JSON legs and
//! two-column CSV drive cycles, described in `docs/mission-format.md`.

use std::path::{Path, PathBuf};

use fmu_runtime::block_variables;
use fmu_runtime::table::{self, Table1D};
use fmu_runtime::variables::Variability;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log, Resource, Resources};
use serde::Deserialize;

/// The file name of the shipped notional combat mission.
pub const DEFAULT_MISSION_FILE: &str = "mission_combat_notional.json";

pub const MISSION_RESOURCES: [Resource; 5] = [
    Resource { file_name: DEFAULT_MISSION_FILE, contents: include_str!("../resources/mission_combat_notional.json") },
    Resource { file_name: "mission_epa_udds.json", contents: include_str!("../resources/mission_epa_udds.json") },
    Resource { file_name: "mission_epa_hwfet.json", contents: include_str!("../resources/mission_epa_hwfet.json") },
    Resource { file_name: "epa_udds.csv", contents: include_str!("../resources/epa_udds.csv") },
    Resource { file_name: "epa_hwfet.csv", contents: include_str!("../resources/epa_hwfet.csv") },
];

/// A time-speed trace as written in a mission file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TraceSpec {
    time: Vec<f64>,
    speed: Vec<f64>,
}

/// One leg as written in a mission file (docs/mission-format.md).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LegSpec {
    #[serde(default)]
    name: String,
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    duration: Option<f64>,
    distance: Option<f64>,
    speed: Option<f64>,
    trace: Option<TraceSpec>,
    cycle: Option<String>,
    #[serde(default)]
    weapon: bool,
    #[serde(default)]
    mode: i32,
}

/// The mission file: its legs, in order; other top-level keys are ignored.
#[derive(Deserialize)]
struct MissionSpec {
    legs: Vec<LegSpec>,
}

/// What ends a leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LegEnd {
    /// The leg lasts this long (s).
    Duration(f64),
    /// The leg ends when the vehicle has driven this far since its start (m).
    Distance(f64),
}

/// Where a leg ends, for a leg that started at a given time and distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlannedEnd {
    /// At this time (s).
    Time(f64),
    /// At this distance driven since the mission's start (m).
    Distance(f64),
}

impl LegEnd {
    /// The planned end of a leg that started at `start_time_s` and `start_distance_m`.
    #[inline]
    pub fn planned(self, start_time_s: f64, start_distance_m: f64) -> PlannedEnd {
        match self {
            LegEnd::Duration(d) => PlannedEnd::Time(start_time_s + d),
            LegEnd::Distance(x) => PlannedEnd::Distance(start_distance_m + x),
        }
    }
}

/// The reference speed over a leg.
#[derive(Clone, Debug, PartialEq)]
pub enum LegSpeed {
    /// A constant reference speed (m/s).
    Constant(f64),
    /// Speed (m/s) over the time since the leg's start (s), held at its ends.
    Trace(Table1D),
}

/// One leg of a loaded mission.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    pub name: String,
    pub end: LegEnd,
    pub speed: LegSpeed,
    pub weapon: bool,
    pub mode: i32,
}

impl Leg {
    /// The reference speed `time_in_leg_s` after the leg's start.
    #[inline]
    pub fn speed_at(&self, time_in_leg_s: f64) -> f64 {
        match &self.speed {
            LegSpeed::Constant(v) => *v,
            LegSpeed::Trace(t) => t.eval(time_in_leg_s),
        }
    }
}

/// Where the mission stands: the leg and where (in time and distance) it began.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MissionPoint {
    /// 0-based; `legs.len()` once the last leg is over.
    pub leg: usize,
    pub leg_start_time_s: f64,
    pub leg_start_distance_m: f64,
}

/// A loaded mission.
#[derive(Clone, Debug)]
pub struct Mission {
    pub file: PathBuf,
    pub legs: Vec<Leg>,
}

/// The runtime's relative time tolerance, used for leg ends too: a leg due
/// to end at a communication point (up to the rounding of a sum of steps)
/// ends there.
#[inline]
fn tolerance(x: f64) -> f64 {
    1e-9 * x.abs().max(1.0)
}

/// Reads a two-column CSV drive cycle (time s, speed m/s); `#` comment lines,
/// blank lines and one header line are skipped. The message says what is
/// wrong, and on which line.
pub fn parse_cycle_csv(text: &str) -> Result<Table1D, String> {
    let mut time = Vec::new();
    let mut speed = Vec::new();
    let mut header_seen = false;
    for (k, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let numbers: Option<Vec<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
        match numbers {
            Some(n) if n.len() == 2 => {
                time.push(n[0]);
                speed.push(n[1]);
            }
            None if !header_seen && time.is_empty() && fields.len() == 2 => header_seen = true,
            _ => {
                return Err(format!("line {}: expected two numbers \"time,speed\" (s, m/s), found \"{line}\"", k + 1));
            }
        }
    }
    if time.is_empty() {
        return Err("holds no \"time,speed\" rows".into());
    }
    Ok(Table1D { x: time, y: speed })
}

/// Checks a trace: at least two points, time from 0 strictly increasing,
/// speeds finite and >= 0.
fn check_trace(t: &Table1D, what: &str) -> Result<(), String> {
    t.check(what)?;
    if t.x[0] != 0.0 {
        return Err(format!("{what}: time starts at {} s, not at 0 (the start of its leg)", t.x[0]));
    }
    if let Some(k) = t.y.iter().position(|v| *v < 0.0) {
        return Err(format!("{what}: speed {} m/s at time {} s is negative", t.y[k], t.x[k]));
    }
    Ok(())
}

impl Mission {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let spec: MissionSpec = table::load(&path)?;
        let legs = spec
            .legs
            .into_iter()
            .enumerate()
            .map(|(i, leg)| Self::leg_from(&path, i, leg))
            .collect::<Result<Vec<_>, BlockError>>()?;
        if legs.is_empty() {
            return Err(BlockError::Table { file: path.display().to_string(), reason: "\"legs\" holds no leg".into() });
        }
        Ok(Mission { file: path, legs })
    }

    fn leg_from(mission: &Path, i: usize, spec: LegSpec) -> Result<Leg, BlockError> {
        let in_mission = |reason: String| BlockError::Table {
            file: mission.display().to_string(),
            reason: format!("legs[{i}] (\"{}\"): {reason}", spec.name),
        };
        let speed = match (spec.speed, &spec.trace, &spec.cycle) {
            (Some(v), None, None) => {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(in_mission(format!("\"speed\" = {v} m/s: a reference speed is finite and >= 0")));
                }
                LegSpeed::Constant(v)
            }
            (None, Some(trace), None) => {
                let t = Table1D { x: trace.time.clone(), y: trace.speed.clone() };
                check_trace(&t, "trace").map_err(in_mission)?;
                LegSpeed::Trace(t)
            }
            (None, None, Some(cycle)) => {
                let base = mission.parent().unwrap_or(Path::new("."));
                let csv = Resources { dir: base }.resolve(cycle);
                let csv_name = csv.display().to_string();
                let text = std::fs::read_to_string(&csv)
                    .map_err(|e| in_mission(format!("cycle file \"{csv_name}\" cannot be read: {e}")))?;
                let t = parse_cycle_csv(&text)
                    .and_then(|t| check_trace(&t, "the cycle").map(|()| t))
                    .map_err(|reason| BlockError::Table { file: csv_name.clone(), reason })?;
                LegSpeed::Trace(t)
            }
            _ => {
                return Err(in_mission(
                    "give exactly one of \"speed\" (m/s), \"trace\" ({\"time\": [s], \"speed\": [m/s]}) and \
                     \"cycle\" (a CSV file)"
                        .into(),
                ));
            }
        };
        let end = match (spec.duration, spec.distance, &speed) {
            (Some(d), None, _) if d.is_finite() && d > 0.0 => LegEnd::Duration(d),
            (None, Some(x), _) if x.is_finite() && x > 0.0 => LegEnd::Distance(x),
            (Some(d), None, _) => return Err(in_mission(format!("\"duration\" = {d} s: a leg lasts > 0 s"))),
            (None, Some(x), _) => return Err(in_mission(format!("\"distance\" = {x} m: a leg is > 0 m long"))),
            (None, None, LegSpeed::Trace(t)) => LegEnd::Duration(t.x[t.x.len() - 1]),
            (None, None, LegSpeed::Constant(_)) => {
                return Err(in_mission("a constant-speed leg needs a \"duration\" (s) or a \"distance\" (m)".into()));
            }
            (Some(_), Some(_), _) => {
                return Err(in_mission("give a \"duration\" or a \"distance\", not both".into()));
            }
        };
        Ok(Leg { name: spec.name, end, speed, weapon: spec.weapon, mode: spec.mode })
    }

    /// The mission point at `time_s` and `distance_m`: from `from`, every leg
    /// that is over by then is passed. A leg ended by its duration hands on
    /// its planned end time (no drift with the step size) and the present
    /// distance; one ended by its distance, its planned end distance and the
    /// present time.
    #[inline]
    pub fn advance(&self, from: MissionPoint, time_s: f64, distance_m: f64) -> MissionPoint {
        let mut p = from;
        while p.leg < self.legs.len() {
            match self.legs[p.leg].end.planned(p.leg_start_time_s, p.leg_start_distance_m) {
                PlannedEnd::Time(end_s) => {
                    if time_s < end_s - tolerance(end_s) {
                        break;
                    }
                    p.leg_start_time_s = end_s;
                    p.leg_start_distance_m = distance_m;
                }
                PlannedEnd::Distance(end_m) => {
                    if distance_m < end_m - tolerance(end_m) {
                        break;
                    }
                    p.leg_start_distance_m = end_m;
                    p.leg_start_time_s = time_s;
                }
            }
            p.leg += 1;
        }
        p
    }
}

const EQ_LEGS: Equation = Equation {
    text: "leg i lasts from its start (t_i, s_i) until t >= t_i + duration_i (a time leg; then t_{i+1} = t_i + \
           duration_i, s_{i+1} = distance(t)) or distance >= s_i + distance_i (a distance leg; then s_{i+1} = s_i + \
           distance_i, t_{i+1} = t); t_1 = 0, s_1 = 0; a trace or cycle leg without either lasts its trace's \
           length; legs are passed at each communication point (on the distance input there) and at each output \
           time (on the distance held from the last communication point: no output but leg.distance feeds \
           through from distance); leg.time = t - t_i, leg.distance = distance - s_i",
    source: "IMPACT summary section 9 (reference speed as a function of time and/or vehicle position); the leg logic is \
             this project's mission format (docs/mission-format.md)",
};
const EQ_SPEED: Equation = Equation {
    text: "speed.reference = speed_i (constant leg) or trace_i(t - t_i) (trace or cycle leg: linear interpolation, \
           held at its ends); 0 once finished",
    source: "definition (linear interpolation in the time-speed trace)",
};
const EQ_TRIGGER: Equation = Equation {
    text: "weapon.trigger = true at the first output time of each leg that carries a weapon event, false at every \
           other: exactly one communication step per weapon leg (also a weapon leg passed within one step)",
    source: "IMPACT summary section 9 (trigger a non-mobility event, the weapon, in synchronization with the beginning of a \
             mobility event); blocks.md (a trigger lasts exactly one communication step)",
};

block_variables! {
    /// The reference speed and weapon trigger of each leg of a mission.
    pub struct MissionMobility {
        /// Distance the vehicle has driven along its path (from the vehicle dynamics), for legs defined by distance
        #[input(name = "distance", unit = "m", display_unit = "km")]
        distance_m: f64 = 0.0,

        /// Mission: legs of duration or distance, each with a speed, trace or drive cycle (JSON, docs/mission-format.md; relative names are in the FMU's resources/)
        #[parameter(name = "missionFile")]
        mission_file: String = DEFAULT_MISSION_FILE,

        /// Reference speed of the present leg (to the driver or the hybrid controller)
        #[output(name = "speed.reference", unit = "m/s", display_unit = "km/h")]
        speed_reference_m_s: f64 = 0.0,
        /// True for exactly one communication step at the start of each leg that carries a weapon event
        #[output(name = "weapon.trigger")]
        weapon_trigger: bool = false,
        /// Number of the present leg (1-based; the last leg's once finished)
        #[output(name = "leg")]
        leg: i32 = 1,
        /// Operating-mode code of the present leg from the mission file (0 when it gives none, and once finished)
        #[output(name = "mode")]
        mode: i32 = 0,
        /// True once the last leg is over (the reference speed is then 0)
        #[output(name = "finished")]
        finished: bool = false,
        /// Time since the present leg began (since the mission finished, once finished)
        #[output(name = "leg.time", unit = "s")]
        leg_time_s: f64 = 0.0,
        /// Distance driven since the present leg began (since the mission finished, once finished)
        #[output(name = "leg.distance", unit = "m", display_unit = "km")]
        #[depends(distance_m)]
        leg_distance_m: f64 = 0.0,

        /// 0-based index of the leg the mission stood in at the last communication point
        #[local(name = "legIndex")]
        leg_index: i32 = 0,
        /// Time at which that leg began
        #[local(name = "legStartTime", unit = "s", variability = Some(Variability::Discrete))]
        leg_start_time_s: f64 = 0.0,
        /// Distance at which that leg began
        #[local(name = "legStartDistance", unit = "m", variability = Some(Variability::Discrete))]
        leg_start_distance_m: f64 = 0.0,
        /// 0-based index of the last leg whose start the outputs have shown (-1 before the first output)
        #[local(name = "legReported")]
        leg_reported: i32 = -1,
        /// The distance input as it was at the last communication point, which the outputs switch the legs on
        #[local(name = "distanceHeld", unit = "m", variability = Some(Variability::Discrete))]
        distance_held_m: f64 = 0.0,
    }
}

impl MissionMobility {
    #[inline]
    fn point(&self) -> MissionPoint {
        MissionPoint {
            leg: self.leg_index as usize,
            leg_start_time_s: self.leg_start_time_s,
            leg_start_distance_m: self.leg_start_distance_m,
        }
    }

    /// Where the present leg ends (`None` after the last leg).
    #[inline]
    fn planned_end(&self, mission: &Mission) -> Option<PlannedEnd> {
        let leg = mission.legs.get(self.leg_index as usize)?;
        Some(leg.end.planned(self.leg_start_time_s, self.leg_start_distance_m))
    }
}

impl Block for MissionMobility {
    const IDENTIFIER: &'static str = "MissionMobility";
    const DESCRIPTION: &'static str = "Mission mobility: reference speed leg by leg over time and distance from a mission file, weapon trigger at weapon legs";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Mobility",
        purpose: "The mission mobility block gives the reference speed (and an operating-mode code) as a function \
            of time and of the vehicle's distance along its path, leg by leg from a mission file, and triggers the \
            weapon in synchronization with the start of each leg that carries a weapon event (weapon.trigger, \
            true for exactly one communication step, to PulsedWeapon trigger). A leg lasts a duration or a \
            distance (the vehicle's distance input), and its speed is a constant, a time-speed trace or a drive \
            cycle from a two-column CSV file. The format is this project's own (the IMPACT summary's standard mission format \
            is not public): see docs/mission-format.md. The mission files in resources/ can be replaced.",
        equations: &[EQ_LEGS, EQ_SPEED, EQ_TRIGGER],
        default_data: "mission_combat_notional.json (default; NOTIONAL, made up for this project): a one-hour \
            combat mission of the ~20 t vehicle: start-up halt, a 12 km road march at 15 m/s, cross-country legs \
            at 5 to 9 m/s, three firing halts with weapon events, a dash as a time-speed trace, a road march back. \
            mission_epa_udds.json and mission_epa_hwfet.json: the EPA UDDS (1369 s, 11.99 km) and HWFET (765 s, \
            16.51 km) drive cycles, epa_udds.csv and epa_hwfet.csv (time s, speed m/s), from the U.S. EPA \
            Dynamometer Drive Schedules (40 CFR 86 Appendix I; 40 CFR 600 Appendix I), at their published 0.1 mph \
            resolution converted with 1 mph = 0.44704 m/s.",
        limitations: "The reference is an open-loop command: the block does not drive the vehicle, a driver or \
            controller does. A distance leg ends at the first communication point where the distance input has \
            reached its end, so it ends up to one step (v h) late, and shows from the next output time on (the \
            outputs other than leg.distance do not feed through from distance, so every master, whatever order \
            it reads and sets the ports of a communication point in, sees each weapon trigger); a time leg ends \
            on time. Speeds are >= 0 (no \
            reversing legs). Only the weapon event is triggered (as in the IMPACT summary); the mode is passed through, not \
            interpreted. After the last leg the reference is 0 and finished is true.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 3600.0, step_size: 1.0 };
    const RESOURCES: &'static [Resource] = &MISSION_RESOURCES;

    type Tables = Mission;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<Mission, BlockError> {
        Mission::load(resources, &self.mission_file)
    }

    fn initialize(&mut self, _: &Mission) {
        // The first leg starts at the mission's origin: time 0 and distance 0 (the vehicle's distance output
        // starts at 0), so the distances of the mission file are read on the vehicle's own distance.
        self.leg_index = 0;
        self.leg_start_time_s = 0.0;
        self.leg_start_distance_m = 0.0;
        self.leg_reported = -1;
        self.distance_held_m = self.distance_m;
    }

    // Model Exchange: a time leg's end is a time event and a distance leg's
    // end a state event (of the distance input), so the next leg starts
    // exactly on time. The steps are still sampled: weapon.trigger lasts
    // from one step to the next, as it lasts one communication step.
    const EVENT_INDICATORS: usize = 1;

    /// Positive until the present distance leg's end distance is reached
    /// (1 on a time leg and after the last leg).
    fn event_indicators(&self, _time: f64, mission: &Mission, z: &mut [f64]) {
        z[0] = match self.planned_end(mission) {
            Some(PlannedEnd::Distance(end_m)) => end_m - self.distance_m,
            _ => 1.0,
        };
    }

    /// The present time leg's planned end.
    fn next_event_time(&self, _time: f64, mission: &Mission) -> Option<f64> {
        match self.planned_end(mission)? {
            PlannedEnd::Time(end_s) => Some(end_s),
            PlannedEnd::Distance(_) => None,
        }
    }

    fn discrete_update(&mut self, time: f64, mission: &Mission, log: &mut dyn Log) -> Result<(), BlockError> {
        // The leg shown at the last output time has been reported (its trigger, if any, was sent).
        self.leg_reported = self.leg - 1;
        let from = self.point();
        let now = mission.advance(from, time, self.distance_m);
        if now.leg != from.leg {
            if now.leg < mission.legs.len() {
                log.event(format_args!(
                    "MissionMobility: leg {} \"{}\" starts at t = {time} s, distance = {} m",
                    now.leg + 1,
                    mission.legs[now.leg].name,
                    self.distance_m
                ));
            } else {
                log.event(format_args!("MissionMobility: mission finished at t = {time} s"));
            }
        }
        self.leg_index = now.leg as i32;
        self.leg_start_time_s = now.leg_start_time_s;
        self.leg_start_distance_m = now.leg_start_distance_m;
        self.distance_held_m = self.distance_m;
        Ok(())
    }

    fn outputs(&mut self, time: f64, mission: &Mission) {
        // The legs over by this output time are passed here too, so a time leg's successor shows on time;
        // on the distance held at the last communication point, not the input now: what a master reads at
        // a communication point must not change when it sets distance there afterwards (a master that
        // reads and sets connection by connection, as fmpy's FMU container does, would otherwise read the
        // trigger of a distance leg as false, then set the distance that starts the leg, and the step would
        // count the trigger as shown: lost). A distance leg still switches at the communication point where
        // the distance reaches its end (in discrete_update), shown from the next output time on.
        let now = mission.advance(self.point(), time, self.distance_held_m);
        let last = mission.legs.len() - 1;
        self.finished = now.leg > last;
        self.leg_time_s = time - now.leg_start_time_s;
        self.leg_distance_m = self.distance_m - now.leg_start_distance_m;
        let shown = now.leg.min(last);
        self.leg = shown as i32 + 1;
        if self.finished {
            self.speed_reference_m_s = 0.0;
            self.mode = 0;
        } else {
            let leg = &mission.legs[shown];
            self.speed_reference_m_s = leg.speed_at(time - now.leg_start_time_s);
            self.mode = leg.mode;
        }
        // IMPACT summary section 9: the weapon event at the start of its leg, for one step: any weapon leg begun since
        // the last reported output (a leg passed within one step included).
        let first_new = (self.leg_reported + 1) as usize;
        self.weapon_trigger = first_new <= shown && mission.legs[first_new..=shown].iter().any(|l| l.weapon);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, assert_close, temp_file};

    type M = Harness<MissionMobility>;

    fn with_mission(name: &str, json: &str) -> M {
        let p = temp_file(name, json);
        M::init_with(&[("missionFile", Value::String(p.to_str().unwrap()))])
    }

    fn mission_err(name: &str, json: &str) -> String {
        let p = temp_file(name, json);
        M::init_err_with(&[("missionFile", Value::String(p.to_str().unwrap()))])
    }

    #[test]
    fn time_legs_give_their_speeds_and_switch_on_time() {
        let mut m = with_mission(
            "m_time.json",
            r#"{"legs": [{"duration": 1.0, "speed": 3.0, "mode": 4},
                         {"trace": {"time": [0, 2], "speed": [0, 10]}},
                         {"duration": 0.5, "speed": 1.0, "weapon": true}]}"#,
        );
        let mut rows =
            vec![(m.instance.time(), m.get("speed.reference"), m.get_int("leg"), m.get_bool("weapon.trigger"))];
        for _ in 0..40 {
            m.step(0.1);
            rows.push((m.instance.time(), m.get("speed.reference"), m.get_int("leg"), m.get_bool("weapon.trigger")));
        }
        for &(t, v, leg, trigger) in &rows {
            let (v_expected, leg_expected) = if t < 1.0 - 1e-9 {
                (3.0, 1)
            } else if t < 3.0 - 1e-9 {
                (5.0 * (t - 1.0), 2)
            } else if t < 3.5 - 1e-9 {
                (1.0, 3)
            } else {
                (0.0, 3)
            };
            assert_eq!(leg, leg_expected, "t = {t}");
            assert_close(v, v_expected, 1e-12);
            assert_eq!(trigger, (t - 3.0).abs() < 1e-9, "t = {t}");
        }
        assert_close(m.get("leg.time"), 4.0 - 3.5, 1e-12);
        assert!(m.get_bool("finished"));
        assert_eq!(m.get_int("mode"), 0);
    }

    #[test]
    fn distance_legs_switch_where_the_distance_says() {
        let mut m = with_mission(
            "m_dist.json",
            r#"{"legs": [{"distance": 100, "speed": 10}, {"distance": 50, "speed": 5, "weapon": true},
                         {"distance": 1000, "speed": 3}]}"#,
        );
        assert!(!m.get_bool("weapon.trigger"));
        let mut triggers = 0;
        let mut legs = vec![];
        for k in 1..=30 {
            // The vehicle drives 7 m per step.
            m.set("distance", 7.0 * k as f64);
            m.step(0.5);
            triggers += m.get_bool("weapon.trigger") as i32;
            legs.push((7.0 * k as f64, m.get_int("leg")));
        }
        for &(d, leg) in &legs {
            let expected = if d < 100.0 {
                1
            } else if d < 150.0 {
                2
            } else {
                3
            };
            // A distance leg ends at the communication point where the distance has reached its end.
            assert_eq!(leg, expected, "distance {d}");
        }
        assert_eq!(triggers, 1);
        assert_eq!(m.get("legStartDistance"), 150.0, "the planned end distance, not the overshoot");
        assert_eq!(m.get("leg.distance"), 7.0 * 30.0 - 150.0);
    }

    #[test]
    fn a_master_that_reads_the_outputs_before_it_sets_the_distance_sees_every_trigger() {
        // fmpy's FMU container exchanges connection by connection: here the mission's outputs are read
        // at each communication point before the vehicle's distance is set there (found running the
        // demonstration vehicle in it: 5 of the combat mission's 15 shots fired).
        let json = r#"{"legs": [{"distance": 100, "speed": 10}, {"distance": 50, "speed": 5, "weapon": true},
                                {"distance": 60, "speed": 3}, {"distance": 1000, "speed": 4, "weapon": true}]}"#;
        let mut m = with_mission("m_read_first.json", json);
        let (mut triggers, mut legs) = (0, vec![]);
        for k in 1..=40 {
            let (trigger, leg, reference) = (m.get_bool("weapon.trigger"), m.get_int("leg"), m.get("speed.reference"));
            triggers += trigger as i32;
            legs.push(leg);
            m.set("distance", 7.0 * k as f64);
            // Setting the distance changes nothing a master has read at this point.
            assert_eq!(
                (m.get_bool("weapon.trigger"), m.get_int("leg"), m.get("speed.reference")),
                (trigger, leg, reference)
            );
            m.step(0.5);
        }
        assert_eq!(triggers, 2, "legs seen: {legs:?}");
        // Each distance leg shows from the output time after the point where its start distance was set.
        // 105 m, set at the 15th point (index 14), switches the leg there; read at the next one.
        assert_eq!(legs.iter().position(|&l| l == 2), Some(15));
    }

    #[test]
    fn a_weapon_leg_passed_within_one_step_still_triggers_once() {
        let mut m = with_mission(
            "m_skip.json",
            r#"{"legs": [{"duration": 1, "speed": 1}, {"duration": 0.1, "speed": 0, "weapon": true},
                         {"duration": 5, "speed": 2}]}"#,
        );
        m.step(0.6);
        assert!(!m.get_bool("weapon.trigger"));
        m.step(0.6);
        assert_eq!(m.get_int("leg"), 3);
        assert!(m.get_bool("weapon.trigger"));
        m.step(0.6);
        assert!(!m.get_bool("weapon.trigger"));
    }

    #[test]
    fn the_first_leg_with_a_weapon_triggers_at_the_start() {
        let mut m = with_mission("m_first.json", r#"{"legs": [{"duration": 1, "speed": 0, "weapon": true}]}"#);
        assert!(m.get_bool("weapon.trigger"));
        m.step(0.25);
        assert!(!m.get_bool("weapon.trigger"));
    }

    #[test]
    fn the_shipped_cycles_are_the_epa_schedules() {
        // EPA's published figures: UDDS 1369 s, 7.45 mi, top 56.7 mph; HWFET 765 s, 10.26 mi, top 59.9 mph.
        for (file, duration, miles, top_mph) in
            [("epa_udds.csv", 1369.0, 7.45, 56.7), ("epa_hwfet.csv", 765.0, 10.26, 59.9)]
        {
            let text = MISSION_RESOURCES.iter().find(|r| r.file_name == file).unwrap().contents;
            let t = parse_cycle_csv(text).unwrap();
            check_trace(&t, file).unwrap();
            assert_eq!(t.x.len(), duration as usize + 1);
            assert_eq!(t.x[t.x.len() - 1], duration);
            let metres: f64 = t.y.iter().sum::<f64>(); // 1 s samples
            assert!((metres / 1609.344 - miles).abs() < 0.005, "{file}: {} mi", metres / 1609.344);
            let top = t.y.iter().cloned().fold(0.0, f64::max);
            assert_close(top / 0.44704, top_mph, 1e-9);
        }
        let mut m = M::init_with(&[("missionFile", Value::String("mission_epa_udds.json"))]);
        m.run_to(1369.0, 1.0);
        assert!(m.get_bool("finished"));
    }

    #[test]
    fn bad_missions_are_refused_naming_the_file_and_the_fault() {
        let e = mission_err("m_none.json", r#"{"legs": []}"#);
        assert!(e.contains("m_none.json") && e.contains("\"legs\" holds no leg"), "{e}");
        let e = mission_err("m_both.json", r#"{"legs": [{"name": "x", "duration": 1, "speed": 1, "cycle": "a.csv"}]}"#);
        assert!(e.contains("legs[0] (\"x\"): give exactly one of"), "{e}");
        let e = mission_err("m_noend.json", r#"{"legs": [{"speed": 1}]}"#);
        assert!(e.contains("needs a \"duration\""), "{e}");
        let e = mission_err("m_twoends.json", r#"{"legs": [{"speed": 1, "duration": 1, "distance": 3}]}"#);
        assert!(e.contains("not both"), "{e}");
        let e = mission_err("m_neg.json", r#"{"legs": [{"speed": -1, "duration": 1}]}"#);
        assert!(e.contains("\"speed\" = -1 m/s"), "{e}");
        let e = mission_err("m_typo.json", r#"{"legs": [{"speed": 1, "duraton": 1}]}"#);
        assert!(e.contains("m_typo.json") && e.contains("unknown field `duraton`"), "{e}");
        let e = mission_err("m_trace.json", r#"{"legs": [{"trace": {"time": [1, 2], "speed": [0, 1]}}]}"#);
        assert!(e.contains("time starts at 1 s"), "{e}");
        let e = mission_err("m_nocsv.json", r#"{"legs": [{"cycle": "no_such_cycle.csv"}]}"#);
        assert!(e.contains("no_such_cycle.csv") && e.contains("cannot be read"), "{e}");
        let csv = temp_file("m_bad_cycle.csv", "time,speed\n0,0\n1,abc\n");
        let e = mission_err("m_badcsv.json", &format!(r#"{{"legs": [{{"cycle": "{}"}}]}}"#, csv.display()));
        assert!(e.contains("m_bad_cycle.csv") && e.contains("line 3: expected two numbers"), "{e}");
        let e = mission_err("m_malformed.json", r#"{"legs": [{"speed": 1"#);
        assert!(e.contains("m_malformed.json") && e.contains("malformed JSON"), "{e}");
    }
}
