//! The step-cost benchmark, Rust side.
//!
//! `make bench` runs `tools/fmu-bench/run.sh`, which measures the cost of one
//! communication step of every FMU in `dist/` in several columns:
//!
//! - **C ABI** (`c/harness.c`): a native harness dlopen()s the FMU's
//!   `binaries/linux64/<Identifier>.so` and per step calls `fmi2SetReal`
//!   (every Real input), `fmi2DoStep`, `fmi2GetReal` (every Real output);
//! - **runtime, no C ABI** ([`model_run_on`]): the same three calls on the
//!   safe side of the boundary, as the runtime's `ffi/` makes them behind its one
//!   virtual call — `component::dispatch` (the state guard) into the
//!   block's `Instance<B>`, all static ([`physics::PhysicsEntry::runtime`]);
//! - **physics only** ([`physics::physics_run`]): the concrete block struct
//!   with its inputs written into its fields, `discrete_update`, the
//!   runtime's RK4 over the step, `derivatives` and `outputs`, the outputs
//!   read back — what `Instance::do_step` does, without any FMI layer
//!   (no value references, no checks, no state machine);
//! - **Model Exchange derivatives** ([`derivatives_run`], blocks with
//!   states): one `fmi2SetTime` + `fmi2GetDerivatives` of a Model Exchange
//!   instance in Continuous-Time Mode, through `component::dispatch`;
//! - **fmpy** (`fmpy_bench.py`): the same loop from Python through
//!   `FMU2Slave`, and a whole `simulate_fmu` of the DefaultExperiment;
//! - the **floor** (`bench-floor`, a pass-through block) against a minimal
//!   hand-written C FMU with the same checks (`c/passthrough_fmu.c`).
//!
//! Every column runs the same [`Plan`]: one line per FMU, with the inputs
//! set to the value the generic tests use ([`input_value`]), and repetitions
//! of runs of the FMU's DefaultExperiment (see [`run_interleaved`]).

#![forbid(unsafe_code)]

pub mod physics;
pub mod plan;

use std::time::Instant;

use fmu_runtime::component::dispatch;
use fmu_runtime::state_machine::FmiFunction;
use fmu_runtime::{BlockEntry, FmiError, Interface, Model, ModelInfo, NoLog};

pub use plan::{Plan, input_value};

/// Must equal `GUID` in `c/passthrough_fmu.c`.
pub const C_FIXTURE_GUID: &str = "{impact-fmu-bench-passthrough-c}";
/// The plan identifier of the C fixture.
pub const C_FIXTURE_IDENTIFIER: &str = "PassThroughC";

/// Every block the benchmark can run in Rust: every library of the packaging
/// tool's table, then the floor.
pub fn all_blocks() -> Vec<BlockEntry> {
    fmu_pack::libraries::LIBRARIES
        .iter()
        .flat_map(|library| library.blocks.iter().copied())
        .chain(bench_floor::BLOCKS.iter().copied())
        .collect()
}

/// The block named `identifier`.
pub fn find_block(identifier: &str) -> Option<BlockEntry> {
    all_blocks().into_iter().find(|b| b.identifier == identifier)
}

/// Internal RK4 sub-steps per communication step of `h`, as
/// `Rk4::integrate` takes them: 0 for a block without states, else
/// `Rk4::sub_steps(h, min(maxStep, h))` with the block's `integrator.maxStep`
/// start value (ARCHITECTURE.md: every block with states declares it).
pub fn sub_steps(info: &ModelInfo, h: f64) -> u64 {
    if info.states.is_empty() {
        return 0;
    }
    let max_step = info
        .variable(fmu_runtime::integrator::MAX_STEP_PARAMETER)
        .and_then(|v| match v.start {
            Some(fmu_runtime::variables::Start::Real(x)) => Some(x),
            _ => None,
        })
        .unwrap_or(h);
    let max_step = if max_step > 0.0 && max_step.is_finite() { max_step.min(h) } else { h };
    fmu_runtime::integrator::Rk4::sub_steps(h, max_step)
}

/// The figures of one column for one FMU.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// ns per communication step, one per repetition.
    pub ns_per_step: Vec<f64>,
    pub steps_per_rep: u64,
    /// Fresh instances per repetition (runs of at most the DefaultExperiment).
    pub runs_per_rep: u64,
}

/// How many steps are timed first, to calibrate (and warm up).
const PROBE_STEPS: u64 = 2000;

/// One run on a fresh instance: `run(steps)` returns the ns its step loop took.
pub type RunFn<'a> = Box<dyn FnMut(u64) -> Result<f64, String> + 'a>;

/// One column of one FMU, being measured.
///
/// A repetition is `steps` steps, in runs of at most the plan's
/// DefaultExperiment, each on a fresh instance; only the step loops are
/// timed (instantiation and initialization are not). `steps` comes from a
/// first probe of up to 2000 steps so that a repetition takes about the
/// target time. The C harness measures the same way (`c/harness.c`).
pub struct Job<'a> {
    pub identifier: String,
    pub column: &'static str,
    pub sub_steps: Option<u64>,
    steps_per_run: u64,
    run: RunFn<'a>,
    steps: u64,
    runs_per_rep: u64,
    samples: Vec<f64>,
    error: Option<String>,
}

impl<'a> Job<'a> {
    pub fn new(plan: &Plan, column: &'static str, sub_steps: Option<u64>, run: RunFn<'a>) -> Self {
        Job {
            identifier: plan.identifier.clone(),
            column,
            sub_steps,
            steps_per_run: plan.steps_per_run(),
            run,
            steps: 0,
            runs_per_rep: 0,
            samples: Vec::new(),
            error: None,
        }
    }

    /// A job that could not even start: it reports `error`.
    pub fn failed(plan: &Plan, column: &'static str, sub_steps: Option<u64>, error: String) -> Self {
        let mut job = Job::new(plan, column, sub_steps, Box::new(|_| Ok(0.0)));
        job.error = Some(error);
        job
    }

    /// ns per step over `steps` steps.
    fn repetition(&mut self, steps: u64) -> Result<f64, String> {
        let (mut done, mut runs, mut ns) = (0, 0, 0.0);
        while done < steps {
            let n = (steps - done).min(self.steps_per_run);
            ns += (self.run)(n)?;
            done += n;
            runs += 1;
        }
        self.runs_per_rep = runs;
        Ok(ns / steps as f64)
    }

    /// The probe: warms up and sets the steps per repetition.
    pub fn prepare(&mut self, target_ms: f64) {
        if self.error.is_some() {
            return;
        }
        match self.repetition(PROBE_STEPS.min(self.steps_per_run)) {
            Ok(ns) => self.steps = ((target_ms * 1e6 / ns.max(1.0)).ceil() as u64).max(1),
            Err(e) => self.error = Some(e),
        }
    }

    /// One timed repetition.
    pub fn repeat(&mut self) {
        if self.error.is_some() {
            return;
        }
        match self.repetition(self.steps) {
            Ok(ns) => self.samples.push(ns),
            Err(e) => self.error = Some(e),
        }
    }

    pub fn result(&self) -> Result<Measurement, String> {
        match &self.error {
            Some(e) => Err(e.clone()),
            None => Ok(Measurement {
                ns_per_step: self.samples.clone(),
                steps_per_rep: self.steps,
                runs_per_rep: self.runs_per_rep,
            }),
        }
    }
}

/// Prepares every job, then runs `reps` repetitions interleaved (one of
/// every job, then the next), so that a burst of load on the machine hits
/// every row alike.
pub fn run_interleaved(jobs: &mut [Job<'_>], target_ms: f64, reps: usize) {
    for job in jobs.iter_mut() {
        job.prepare(target_ms);
    }
    for _ in 0..reps {
        for job in jobs.iter_mut() {
            job.repeat();
        }
    }
}

fn named(function: FmiFunction) -> impl Fn(FmiError) -> String {
    move |e| format!("{}: {e}", function.name())
}

/// One call as the runtime's `ffi/` makes it: the state guard, then the method.
#[inline]
fn call<M: Model + ?Sized, R>(
    model: &mut M,
    function: FmiFunction,
    body: impl FnOnce(&mut M) -> Result<R, FmiError>,
) -> Result<R, String> {
    dispatch(model, function, body).map_err(named(function))
}

/// Takes `m` to StepComplete with the plan's inputs set.
pub fn initialize<M: Model + ?Sized>(m: &mut M, plan: &Plan) -> Result<(), String> {
    call(m, FmiFunction::SetupExperiment, |m| m.setup_experiment(plan.start, None))?;
    call(m, FmiFunction::EnterInitializationMode, |m| m.enter_initialization_mode())?;
    call(m, FmiFunction::SetReal, |m| m.set_real(&plan.input_vrs, &plan.input_values))?;
    call(m, FmiFunction::ExitInitializationMode, |m| m.exit_initialization_mode())
}

/// An instance of `entry`, initialized with the plan's inputs, in StepComplete.
pub fn initialized(entry: &BlockEntry, plan: &Plan) -> Result<Box<dyn Model>, String> {
    let mut model = (entry.instantiate_for)(plan.resources_dir(), Interface::CoSimulation)?;
    initialize(model.as_mut(), plan)?;
    Ok(model)
}

/// The three calls of one communication step from `t`, as the C harness
/// makes them, on the safe side of the boundary. With `M = Instance<B>`
/// this is the code the runtime's `ffi/` runs in the block's call table (`Calls`); with
/// `M = dyn Model` every call is dynamically dispatched.
#[inline]
pub fn model_step<M: Model + ?Sized>(m: &mut M, plan: &Plan, t: f64, out: &mut [f64]) -> Result<(), String> {
    call(m, FmiFunction::SetReal, |m| m.set_real(&plan.input_vrs, &plan.input_values))?;
    call(m, FmiFunction::DoStep, |m| m.do_step(t, plan.step, &mut NoLog))?;
    call(m, FmiFunction::GetReal, |m| m.get_real(&plan.output_vrs, out))
}

/// The "runtime, no C ABI" column: one run of `steps` steps on `model`,
/// fresh from instantiation; returns the ns of the step loop.
pub fn model_run_on<M: Model + ?Sized>(model: &mut M, plan: &Plan, steps: u64) -> Result<f64, String> {
    initialize(model, plan)?;
    let mut out = vec![0.0; plan.output_vrs.len()];
    let started = Instant::now();
    for k in 0..steps {
        model_step(model, plan, plan.start + k as f64 * plan.step, &mut out)?;
    }
    let ns = started.elapsed().as_nanos() as f64;
    check_finite(plan, &out)?;
    call(model, FmiFunction::Terminate, |m| m.terminate())?;
    Ok(ns)
}

/// Takes a Model Exchange instance `m` through initialization and the
/// initial event iteration into Continuous-Time Mode with the plan's inputs
/// set: where a master's integrator starts.
pub fn initialize_model_exchange<M: Model + ?Sized>(m: &mut M, plan: &Plan) -> Result<(), String> {
    call(m, FmiFunction::SetupExperiment, |m| m.setup_experiment(plan.start, None))?;
    call(m, FmiFunction::EnterInitializationMode, |m| m.enter_initialization_mode())?;
    call(m, FmiFunction::SetReal, |m| m.set_real(&plan.input_vrs, &plan.input_values))?;
    call(m, FmiFunction::ExitInitializationMode, |m| m.exit_initialization_mode())?;
    call(m, FmiFunction::NewDiscreteStates, |m| m.new_discrete_states(&mut NoLog))?;
    call(m, FmiFunction::EnterContinuousTimeMode, |m| m.enter_continuous_time_mode())
}

/// The "Model Exchange derivatives" column: one right-hand side
/// evaluation as a master's integrator asks for it, `fmi2SetTime` (which
/// makes the outputs stale, so the block is evaluated afresh) and
/// `fmi2GetDerivatives`, `evaluations` times on a fresh Model Exchange
/// instance of a block with `states` continuous states; returns the ns of
/// the loop. The time advances by a thousandth of the step per evaluation,
/// inside the DefaultExperiment.
pub fn derivatives_run(entry: &BlockEntry, plan: &Plan, states: usize, evaluations: u64) -> Result<f64, String> {
    let mut model = (entry.instantiate_for)(plan.resources_dir(), Interface::ModelExchange)?;
    let m = model.as_mut();
    initialize_model_exchange(m, plan)?;
    let mut dx = vec![0.0; states];
    let dt = plan.step * 1e-3;
    let started = Instant::now();
    for k in 1..=evaluations {
        call(m, FmiFunction::SetTime, |m| m.set_time(plan.start + k as f64 * dt))?;
        call(m, FmiFunction::GetDerivatives, |m| m.get_derivatives(&mut dx))?;
    }
    let ns = started.elapsed().as_nanos() as f64;
    match dx.iter().position(|d| !d.is_finite()) {
        Some(i) => Err(format!("derivative {i} is {} after the run", dx[i])),
        None => Ok(ns),
    }
}

/// [`model_run_on`] for a block known only by its registry entry.
pub fn model_run(entry: &BlockEntry, plan: &Plan, steps: u64) -> Result<f64, String> {
    let mut model = (entry.instantiate_for)(plan.resources_dir(), Interface::CoSimulation)?;
    model_run_on(model.as_mut(), plan, steps)
}

/// Every output of the last step is finite (the figure is of a sane run).
pub fn check_finite(plan: &Plan, out: &[f64]) -> Result<(), String> {
    match plan.output_vrs.iter().zip(out).find(|(_, y)| !y.is_finite()) {
        Some((vr, y)) => Err(format!("output vr {vr} is {y} after the run")),
        None => Ok(()),
    }
}

/// One JSON line of figures (or of an error), as the report reads them.
pub fn json_line(
    identifier: &str,
    column: &str,
    result: &Result<Measurement, String>,
    sub_steps: Option<u64>,
) -> String {
    let escape = |s: &str| s.replace('\\', "\\\\").replace('"', "\\\"").replace('\n', " ");
    let sub = sub_steps.map_or("null".to_string(), |n| n.to_string());
    match result {
        Ok(m) => {
            let ns: Vec<String> = m.ns_per_step.iter().map(|x| format!("{x:.3}")).collect();
            format!(
                "{{\"identifier\": \"{}\", \"column\": \"{column}\", \"ns_per_step\": [{}], \"steps_per_rep\": {}, \
                 \"runs_per_rep\": {}, \"sub_steps\": {sub}, \"error\": null}}",
                escape(identifier),
                ns.join(", "),
                m.steps_per_rep,
                m.runs_per_rep
            )
        }
        Err(e) => format!(
            "{{\"identifier\": \"{}\", \"column\": \"{column}\", \"sub_steps\": {sub}, \"error\": \"{}\"}}",
            escape(identifier),
            escape(e)
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_steps_follow_the_declared_max_step() {
        let engine = fmu_runtime::describe::<engines::engine_speed_out::EngineSpeedOut>().unwrap();
        // integrator.maxStep = 5 ms: two sub-steps in 10 ms, three in 12 ms
        // (two whole and a partial one), one in 1 ms (maxStep is cut to h).
        assert_eq!(sub_steps(&engine, 0.01), 2);
        assert_eq!(sub_steps(&engine, 0.012), 3);
        assert_eq!(sub_steps(&engine, 0.001), 1);
        let floor = fmu_runtime::describe::<bench_floor::BenchPassThrough>().unwrap();
        assert_eq!(sub_steps(&floor, 0.01), 0, "no states, no integration");
    }

    #[test]
    fn every_library_block_and_the_floor_are_found() {
        for id in ["EngineSpeedOut", "EngineSpeedIn", "BenchPassThrough"] {
            assert!(find_block(id).is_some(), "{id}");
            assert!(physics::find(id).is_some(), "{id}");
        }
        assert!(find_block(C_FIXTURE_IDENTIFIER).is_none());
    }

    #[test]
    fn physics_lines_are_the_library_blocks_and_the_floor() {
        // build.rs reads the libraries' sources; this checks what it wrote
        // against the compiled table, in the same order, each block once.
        let blocks: Vec<&str> = all_blocks().iter().map(|b| b.identifier).collect();
        let lines: Vec<&str> = physics::PHYSICS.iter().map(|p| p.identifier).collect();
        assert_eq!(lines, blocks);
    }

    #[test]
    fn a_job_runs_the_steps_in_runs_of_the_default_experiment() {
        let plan = Plan::parse_line("A\t/a.so\t/a\t{g}\t0.0\t1.0\t0.1\t-\t-\t3").unwrap();
        let mut runs = Vec::new();
        let mut job = Job::new(
            &plan,
            "test",
            None,
            Box::new(|n| {
                runs.push(n);
                Ok(n as f64 * 1e6) // 1 ms per step
            }),
        );
        job.prepare(25.0);
        job.repeat();
        let m = job.result().unwrap();
        drop(job);
        // Probe: one run of the whole experiment (10 steps); then 25 steps
        // per repetition, in runs of 10, 10 and 5.
        assert_eq!(runs, [10, 10, 10, 5]);
        assert_eq!((m.steps_per_rep, m.runs_per_rep), (25, 3));
        assert_eq!(m.ns_per_step, [1e6]);
    }

    #[test]
    fn json_lines_carry_figures_or_the_error() {
        let m = Measurement { ns_per_step: vec![1.5, 2.25], steps_per_rep: 10, runs_per_rep: 1 };
        let line = json_line("X", "physics", &Ok(m), Some(2));
        assert!(line.contains("\"ns_per_step\": [1.500, 2.250]") && line.contains("\"sub_steps\": 2"), "{line}");
        let line = json_line("X", "physics", &Err("a \"quoted\" reason".into()), None);
        assert!(line.contains("\"error\": \"a \\\"quoted\\\" reason\""), "{line}");
    }
}
