//! Pulsed Weapon (IMPACT Toolbox v3.00 summary, section 9): the command
//! generator of a pulsed weapon. A trigger (from MissionMobility's
//! `weapon.trigger`) starts a time-based shot sequence read from a shot
//! file; each shot asks for its energy during exactly one communication
//! step; a new trigger while a sequence runs restarts it from its first shot.

use std::path::PathBuf;

use fmu_runtime::block_variables;
use fmu_runtime::table;
use fmu_runtime::variables::Variability;
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Equation, Log, Resource, Resources};
use serde::Deserialize;

/// The file name of the shipped notional shot sequence.
pub const DEFAULT_SHOT_FILE: &str = "shots_railgun_burst.json";

pub const SHOT_RESOURCE: Resource =
    Resource { file_name: DEFAULT_SHOT_FILE, contents: include_str!("../resources/shots_railgun_burst.json") };

/// The shot file's JSON schema: `offset[k]` (s after the trigger) and
/// `energy[k]` (J) of shot k; other keys (a `description`) are ignored.
#[derive(Deserialize)]
struct ShotFile {
    offset: Vec<f64>,
    energy: Vec<f64>,
}

/// A loaded shot sequence.
#[derive(Clone, Debug)]
pub struct ShotSequence {
    pub file: PathBuf,
    /// Time of each shot after the trigger (s), strictly increasing from >= 0.
    pub offset_s: Vec<f64>,
    /// Energy of each shot (J, > 0).
    pub energy_j: Vec<f64>,
}

impl ShotSequence {
    pub fn load(resources: &Resources<'_>, file_name: &str) -> Result<Self, BlockError> {
        let path = resources.resolve(file_name);
        let f: ShotFile = table::load(&path)?;
        let s = ShotSequence { file: path, offset_s: f.offset, energy_j: f.energy };
        table::in_file(&s.file, s.check())?;
        Ok(s)
    }

    pub fn check(&self) -> Result<(), String> {
        if self.offset_s.is_empty() {
            return Err("\"offset\" holds no shot".into());
        }
        if self.energy_j.len() != self.offset_s.len() {
            return Err(format!(
                "\"energy\" has {} values for {} shots in \"offset\"",
                self.energy_j.len(),
                self.offset_s.len()
            ));
        }
        for (k, &t) in self.offset_s.iter().enumerate() {
            if !t.is_finite() || t < 0.0 {
                return Err(format!("\"offset[{k}]\" = {t} s: an offset after the trigger is finite and >= 0"));
            }
            if k > 0 && t <= self.offset_s[k - 1] {
                return Err(format!(
                    "\"offset\" is not strictly increasing: {} s then {t} s at index {k} (one shot at a time)",
                    self.offset_s[k - 1]
                ));
            }
        }
        if let Some(k) = self.energy_j.iter().position(|e| !(e.is_finite() && *e > 0.0)) {
            return Err(format!("\"energy[{k}]\" = {} J: a shot's energy is finite and > 0", self.energy_j[k]));
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.offset_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.offset_s.is_empty()
    }
}

/// A shot due at `due_s` has fired by the communication point `time_s`
/// when it is due before it; the margin (the runtime's relative time
/// tolerance) keeps a shot due exactly at a communication point, up to the
/// rounding of a sum of steps, in the step that starts there.
#[inline]
fn due_before(due_s: f64, time_s: f64) -> bool {
    due_s < time_s - 1e-9 * time_s.abs().max(1.0)
}

const EQ_SEQUENCE: Equation = Equation {
    text: "a trigger is a rising edge of `trigger` at a communication point t_trig; shot k is due at \
           t_trig + offset[k] and fires in the communication step [t, t + h) that holds its due time: \
           shot.energy = energyScale * energy[k] and shot.fire = true at the end of that step, for that one step",
    source: "IMPACT summary section 9 (a time-based shot sequence begins on the weapon trigger; each shot signal lasts one \
             time step; the output is the energy of the current shot); definition of the timing",
};
const EQ_RESTART: Equation = Equation {
    text: "a trigger while a sequence runs restarts it: t_trig = t, next shot = shot 0; shotsFired counts every \
           shot fired since the start; active = a sequence runs in the step (from its trigger to its last shot)",
    source: "IMPACT summary section 9 (the sequence continues through its last shot unless interrupted by another trigger)",
};

block_variables! {
    /// The shot sequence of a pulsed weapon, started by a one-step trigger.
    pub struct PulsedWeapon {
        /// Multiplier on every shot energy of the shot file (1 = as in the file): a variable-energy weapon's setting
        #[input(name = "energyScale", unit = "1", min = 0.0)]
        energy_scale: f64 = 1.0,
        /// Weapon trigger (MissionMobility's weapon.trigger): a rising edge starts, or restarts, the shot sequence
        #[input(name = "trigger")]
        trigger: bool = false,

        /// Shot sequence: offsets after the trigger (s) and shot energies (J) (JSON; relative names are in the FMU's resources/)
        #[parameter(name = "shotFile")]
        shot_file: String = DEFAULT_SHOT_FILE,

        /// Energy of the shot fired in the last step (0 in a step without a shot)
        #[output(name = "shot.energy", unit = "J", display_unit = "MJ")]
        #[depends(energy_scale)]
        shot_energy_j: f64 = 0.0,
        /// True during exactly the one communication step in which a shot fires (to PulseFormingNetwork fire)
        #[output(name = "shot.fire")]
        #[depends()]
        shot_fire: bool = false,
        /// Shots fired since the start of the simulation
        #[output(name = "shotsFired")]
        #[depends()]
        shots_fired: i32 = 0,
        /// True while a shot sequence runs (from its trigger through the step of its last shot)
        #[output(name = "active")]
        #[depends()]
        active: bool = false,

        /// Communication point of the trigger that started the running sequence
        #[local(name = "sequenceStart", unit = "s", variability = Some(Variability::Discrete))]
        sequence_start_s: f64 = 0.0,
        /// Index of the first shot of the running sequence not fired before the present step
        #[local(name = "nextShot")]
        next_shot: i32 = 0,
        /// Number of shots of the running sequence due before the last output time
        #[local(name = "shotsDue")]
        shots_due: i32 = 0,
        /// Shots fired before the present step
        #[local(name = "shotsFiredBefore")]
        shots_fired_before: i32 = 0,
        /// The trigger at the previous communication point (for the rising edge)
        #[local(name = "triggerPrevious")]
        trigger_previous: bool = false,
        /// True while a sequence runs
        #[local(name = "running")]
        running: bool = false,
        /// True once the warning about shots closer than a step has been sent
        #[local(name = "mergeWarned")]
        merge_warned: bool = false,
        /// Time of the latest communication point or event: a shot due exactly then is asked for from then on
        #[local(name = "lastUpdate", unit = "s", variability = Some(Variability::Discrete))]
        last_update_s: f64 = 0.0,
    }
}

impl Block for PulsedWeapon {
    const IDENTIFIER: &'static str = "PulsedWeapon";
    const DESCRIPTION: &'static str = "Pulsed weapon: on a trigger, a time-based shot sequence, each shot's energy for exactly one communication step";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Pulsed Weapon",
        purpose: "The command generator of a pulsed weapon. A rising edge of `trigger` (MissionMobility's \
            weapon.trigger, true for one step at the start of a leg with a weapon event) starts the shot sequence \
            of the shot file: shot k is due offset[k] seconds after the trigger, and in the communication step \
            that holds its due time, shot.energy is its energy (times energyScale) and shot.fire is true, for \
            that step only; the step's end value is what the master reads and passes on (shot.fire to \
            PulseFormingNetwork fire). A trigger while a sequence runs restarts it from its first shot. \
            shotsFired counts the shots, active says that a sequence runs.",
        equations: &[EQ_SEQUENCE, EQ_RESTART],
        default_data: "NOTIONAL shot file shots_railgun_burst.json (made up for this project): a burst of five \
            2 MJ shots at 0, 8, 16, 24 and 32 s after the trigger (10 MJ in 32 s, 0.31 MW on average, what a 5 MJ \
            flywheel alternator or a 300 kW charger can resupply). File format: {\"offset\": [s, strictly \
            increasing from >= 0], \"energy\": [J, > 0]}.",
        limitations: "A shot fires in the step that holds its due time, reported at that step's end: with a \
            communication step h, a shot is at most h late (in Model Exchange each due time is a time event, and the shot \
            is asked for from exactly then until the next event). Shots closer together than a step fire in the same \
            step, their energies summed into one shot.energy (and counted each in shotsFired), with one warning. \
            The trigger is edge-triggered: a trigger held true starts one sequence, not one per step. No weapon \
            readiness (a PFN not yet charged still gets its fire command).",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 40.0, step_size: 0.1 };
    const RESOURCES: &'static [Resource] = &[SHOT_RESOURCE];

    type Tables = ShotSequence;

    fn load_tables(&self, resources: &Resources<'_>) -> Result<ShotSequence, BlockError> {
        ShotSequence::load(resources, &self.shot_file)
    }

    fn initialize(&mut self, _: &ShotSequence) {
        self.running = false;
        self.trigger_previous = false;
        self.next_shot = 0;
        self.shots_due = 0;
        self.shots_fired_before = 0;
        self.sequence_start_s = 0.0;
        self.merge_warned = false;
        self.last_update_s = 0.0;
    }

    fn discrete_update(&mut self, time: f64, shots: &ShotSequence, log: &mut dyn Log) -> Result<(), BlockError> {
        if self.energy_scale < 0.0 {
            return Err(BlockError::Physics {
                variable: "energyScale",
                value: self.energy_scale,
                reason: "is negative (a multiplier on the shot energies is >= 0)",
            });
        }
        // The step that ended at `time`: its shots (counted by `outputs` at its end) are now fired.
        if self.running {
            let fired_in_last_step = self.shots_due - self.next_shot;
            if fired_in_last_step > 1 && !self.merge_warned {
                self.merge_warned = true;
                log.warning(format_args!(
                    "PulsedWeapon: {fired_in_last_step} shots fell in one communication step ending at t = {time} s \
                     and fired together (their energies summed into one shot.energy); a step no longer than the \
                     shortest interval between shots of {} fires them one by one",
                    shots.file.display()
                ));
            }
            self.shots_fired_before += fired_in_last_step;
            self.next_shot = self.shots_due;
            if self.next_shot as usize >= shots.len() {
                self.running = false;
            }
        }
        // IMPACT summary section 9: a trigger starts the sequence, and interrupts a running one.
        let rising_edge = self.trigger && !self.trigger_previous;
        self.trigger_previous = self.trigger;
        if rising_edge {
            if self.running {
                log.event(format_args!(
                    "PulsedWeapon: trigger at t = {time} s restarts the sequence after {} of {} shots",
                    self.next_shot,
                    shots.len()
                ));
            }
            self.running = true;
            self.sequence_start_s = time;
            self.next_shot = 0;
            self.shots_due = 0;
        }
        self.last_update_s = time;
        Ok(())
    }

    /// Model Exchange: the next shot's due time is a time event, so that the
    /// shot is asked for from that instant on, not from whichever
    /// integrator step first passes it.
    fn next_event_time(&self, time: f64, shots: &ShotSequence) -> Option<f64> {
        if !self.running {
            return None;
        }
        (self.next_shot.max(0) as usize..shots.len())
            .map(|k| self.sequence_start_s + shots.offset_s[k])
            .find(|&due_s| due_s > time)
    }

    fn outputs(&mut self, time: f64, shots: &ShotSequence) {
        if !self.running {
            self.shot_energy_j = 0.0;
            self.shot_fire = false;
            self.shots_due = self.next_shot;
            self.shots_fired = self.shots_fired_before;
            self.active = false;
            return;
        }
        // The shots of the running sequence due in the step that ends at `time` (those before were fired).
        let first = self.next_shot as usize;
        let mut due = first;
        let mut energy_j = 0.0;
        // A shot due at the latest update is due from that instant on: in Model
        // Exchange its time event (`next_event_time`) is that update, so the
        // shot shows at its due time. In Co-Simulation the outputs are those
        // at the end of a step, never at its start, so this changes nothing there.
        let due_now = |due_s: f64| due_before(due_s, time) || (time == self.last_update_s && !due_before(time, due_s));
        while due < shots.len() && due_now(self.sequence_start_s + shots.offset_s[due]) {
            energy_j += shots.energy_j[due];
            due += 1;
        }
        self.shots_due = due as i32;
        self.shot_energy_j = self.energy_scale * energy_j;
        self.shot_fire = due > first;
        self.shots_fired = self.shots_fired_before + (due - first) as i32;
        self.active = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Harness, Value, WarningCount, temp_file};

    type W = Harness<PulsedWeapon>;

    fn with_shots(name: &str, json: &str) -> W {
        let p = temp_file(name, json);
        W::init_with(&[("shotFile", Value::String(p.to_str().unwrap()))])
    }

    /// Steps n times with the trigger as given on the first step and false after; the (energy, fire) of each step.
    fn run(w: &mut W, h: f64, n: usize, trigger_first: bool) -> Vec<(f64, bool)> {
        (0..n)
            .map(|k| {
                w.set_bool("trigger", trigger_first && k == 0);
                w.step(h);
                (w.get("shot.energy"), w.get_bool("shot.fire"))
            })
            .collect()
    }

    #[test]
    fn the_next_shot_s_due_time_is_the_next_time_event() {
        let mut w = with_shots("w_events.json", r#"{"offset": [0, 0.3, 0.75], "energy": [1, 2, 3]}"#);
        let next = |w: &W, t: f64| w.instance.block.next_event_time(t, w.tables());
        assert_eq!(next(&w, 0.0), None, "no sequence runs before a trigger");
        w.run(0.5, 0.1);
        run(&mut w, 0.1, 1, true); // triggered at 0.5: shots due at 0.5, 0.8, 1.25
        assert!((next(&w, 0.6).unwrap() - 0.8).abs() < 1e-12);
        assert!((next(&w, 0.8).unwrap() - 1.25).abs() < 1e-12, "strictly after the time asked");
        run(&mut w, 0.1, 10, false);
        assert_eq!(next(&w, 1.6), None, "the sequence is over");
    }

    #[test]
    fn each_shot_fires_in_the_step_that_holds_its_due_time_for_one_step() {
        let mut w = with_shots("w_three.json", r#"{"offset": [0, 0.3, 0.75], "energy": [1e6, 2e6, 3e6]}"#);
        assert_eq!(w.get("shot.energy"), 0.0);
        w.run(0.5, 0.1);
        assert!(!w.get_bool("active"));
        // Triggered at t = 0.5: shots due at 0.5, 0.8, 1.25 -> steps [0.5,0.6), [0.8,0.9), [1.2,1.3).
        let rows = run(&mut w, 0.1, 12, true);
        let fired: Vec<usize> = rows.iter().enumerate().filter(|(_, r)| r.1).map(|(k, _)| k).collect();
        assert_eq!(fired, vec![0, 3, 7]);
        assert_eq!((rows[0].0, rows[3].0, rows[7].0), (1e6, 2e6, 3e6));
        assert!(rows.iter().enumerate().all(|(k, r)| fired.contains(&k) || r.0 == 0.0));
        assert_eq!(w.get_int("shotsFired"), 3);
        assert!(!w.get_bool("active"));
    }

    #[test]
    fn a_new_trigger_restarts_the_sequence_from_its_first_shot() {
        let mut w = with_shots("w_restart.json", r#"{"offset": [0, 1, 2], "energy": [1, 2, 3]}"#);
        let rows = run(&mut w, 0.5, 3, true); // shot 0 at step 0, shot 1 at step 2
        assert_eq!(rows.iter().filter(|r| r.1).count(), 2);
        // Re-trigger at t = 1.5: shot 0 again, then 1 and 2 after 1 and 2 s.
        let rows = run(&mut w, 0.5, 6, true);
        let energies: Vec<f64> = rows.iter().map(|r| r.0).collect();
        assert_eq!(energies, vec![1.0, 0.0, 2.0, 0.0, 3.0, 0.0]);
        assert_eq!(w.get_int("shotsFired"), 5);
    }

    #[test]
    fn a_held_trigger_starts_one_sequence_and_energy_scale_scales_the_shots() {
        let mut w = with_shots("w_held.json", r#"{"offset": [0, 0.2], "energy": [10, 20]}"#);
        w.set("energyScale", 0.5);
        w.set_bool("trigger", true);
        let mut energies = vec![];
        for _ in 0..5 {
            w.step(0.1);
            energies.push(w.get("shot.energy"));
        }
        assert_eq!(energies, vec![5.0, 0.0, 10.0, 0.0, 0.0]);
        assert_eq!(w.get_int("shotsFired"), 2);
    }

    #[test]
    fn shots_closer_than_a_step_fire_together_with_one_warning() {
        let mut w = with_shots("w_close.json", r#"{"offset": [0, 0.01, 0.02, 0.5], "energy": [1, 1, 1, 4]}"#);
        let mut log = WarningCount::default();
        w.set_bool("trigger", true);
        w.step_logged(0.1, &mut log);
        assert_eq!(w.get("shot.energy"), 3.0);
        assert_eq!(w.get_int("shotsFired"), 3);
        w.set_bool("trigger", false);
        for _ in 0..6 {
            w.step_logged(0.1, &mut log);
        }
        assert_eq!(w.get_int("shotsFired"), 4);
        assert_eq!(log.warnings, 1, "{:?}", log.messages);
        assert!(log.messages[0].contains("3 shots fell in one communication step"), "{}", log.messages[0]);
    }

    #[test]
    fn the_shipped_burst_is_five_shots_eight_seconds_apart() {
        let mut w = W::init(&[]);
        let rows = run(&mut w, 0.1, 400, true);
        let fired: Vec<usize> = rows.iter().enumerate().filter(|(_, r)| r.1).map(|(k, _)| k).collect();
        assert_eq!(fired, vec![0, 80, 160, 240, 320]);
        assert!(fired.iter().all(|&k| rows[k].0 == 2e6));
    }

    #[test]
    fn a_bad_shot_file_is_refused_naming_the_file_and_the_fault() {
        let init_err = |name: &str, text: &str| {
            let p = temp_file(name, text);
            W::init_err_with(&[("shotFile", Value::String(p.to_str().unwrap()))])
        };
        let e = init_err("w_empty.json", r#"{"offset": [], "energy": []}"#);
        assert!(e.contains("w_empty.json") && e.contains("no shot"), "{e}");
        let e = init_err("w_len.json", r#"{"offset": [0, 1], "energy": [1]}"#);
        assert!(e.contains("\"energy\" has 1 values for 2 shots"), "{e}");
        let e = init_err("w_order.json", r#"{"offset": [0, 1, 1], "energy": [1, 1, 1]}"#);
        assert!(e.contains("not strictly increasing"), "{e}");
        let e = init_err("w_neg.json", r#"{"offset": [-1], "energy": [1]}"#);
        assert!(e.contains("\"offset[0]\" = -1 s"), "{e}");
        let e = init_err("w_zero.json", r#"{"offset": [0], "energy": [0]}"#);
        assert!(e.contains("\"energy[0]\" = 0 J"), "{e}");
        let e = init_err("w_bad.json", r#"{"offset": [0], "energy": "#);
        assert!(e.contains("w_bad.json") && e.contains("malformed JSON"), "{e}");
        let mut w = W::init(&[("energyScale", -1.0)]);
        let e = w.step_err(0.1);
        assert!(e.contains("\"energyScale\" = -1: is negative"), "{e}");
    }
}
