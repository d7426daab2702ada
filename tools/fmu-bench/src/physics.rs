//! The "physics only" column: a block's own work per communication step,
//! called on the concrete block struct with no FMI layer at all.
//!
//! Per step, [`physics_run`] does what `Instance::do_step` does after its
//! checks — `discrete_update`, the runtime's RK4 (`integrator::Rk4`, the
//! same sub-steps and clamps), `derivatives` and `outputs` at the end time —
//! and nothing else: the inputs (the same at every step) are written into
//! the struct's fields once, before the timed loop, and the outputs read
//! after it. There are no value-reference lookups, no type, range or
//! finiteness checks, no state guard, no time-continuity check, no copies
//! in or out and no dynamic dispatch.
//!
//! This needs the concrete type, which a `BlockEntry` does not carry:
//! [`PHYSICS`] is written at build time from the libraries' `BLOCKS`
//! declarations, which name it (`build.rs`).

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use fmu_runtime::integrator::{Rk4, max_step_vr};
use fmu_runtime::variables::Field;
use fmu_runtime::{Block, Instance, NoLog, Resources, describe};

use crate::plan::Plan;

/// One block of the physics column.
#[derive(Clone, Copy)]
pub struct PhysicsEntry {
    pub identifier: &'static str,
    /// One run of `steps` steps on a fresh block; the ns of its step loop.
    pub run: fn(&Plan, u64) -> Result<f64, String>,
    /// The "runtime, no C ABI" column: one run through `Instance<B>`.
    pub runtime: fn(&Plan, u64) -> Result<f64, String>,
}

pub const fn physics<B: Block>() -> PhysicsEntry {
    PhysicsEntry { identifier: B::IDENTIFIER, run: physics_run::<B>, runtime: runtime_run::<B> }
}

fn runtime_run<B: Block>(plan: &Plan, steps: u64) -> Result<f64, String> {
    let mut instance = Instance::<B>::new(plan.resources_dir())?;
    crate::model_run_on(&mut instance, plan, steps)
}

/// Every block of every library of `fmu_pack::libraries::LIBRARIES`, then
/// the floor, one line each: written by `build.rs` from the `entry::<T>()`
/// lines of each library's `BLOCKS`, so a block added there is benchmarked
/// here without a change.
pub const PHYSICS: &[PhysicsEntry] = include!(concat!(env!("OUT_DIR"), "/physics_table.rs"));

pub fn find(identifier: &str) -> Option<PhysicsEntry> {
    PHYSICS.iter().copied().find(|p| p.identifier == identifier)
}

type Getter<B> = fn(&B) -> &f64;
type Setter<B> = fn(&mut B) -> &mut f64;

fn real_field<B: Block>(vr: u32) -> Result<(Getter<B>, Setter<B>), String> {
    match B::VARIABLES.get(vr as usize).map(|v| &v.field) {
        Some(Field::Real(get, set)) => Ok((*get, *set)),
        _ => Err(format!("{}: value reference {vr} is not a Real", B::IDENTIFIER)),
    }
}

/// A block initialized as `Instance::exit_initialization_mode` does it, with
/// the plan's inputs written in; and its tables.
pub fn initialized<B: Block>(plan: &Plan, dir: &Path) -> Result<(B, B::Tables), String> {
    let mut block = B::from_start_values();
    for (&vr, &x) in plan.input_vrs.iter().zip(&plan.input_values) {
        *real_field::<B>(vr)?.1(&mut block) = x;
    }
    let tables = block.load_tables(&Resources { dir }).map_err(|e| e.to_string())?;
    block.validate(&tables).map_err(|e| e.to_string())?;
    block.initialize(&tables);
    block.derivatives(plan.start, &tables);
    block.outputs(plan.start, &tables);
    Ok((block, tables))
}

/// The physics-only column for block `B`: one run of `steps` steps.
///
/// The plan's inputs are the same at every step, so they are written into
/// the fields once, before the timed loop; the loop is the block's own work
/// and nothing else, with `black_box` on the block after each step so the
/// compiler can neither skip a step nor keep a field in a register across
/// steps. The outputs are read after the loop. Moving values in and out is
/// the FMI layer's job, and so is counted in the other columns only.
pub fn physics_run<B: Block>(plan: &Plan, steps: u64) -> Result<f64, String> {
    let resources = plan.resources_dir();
    let (mut block, tables) = initialized::<B>(plan, &resources)?;
    let getters: Vec<Getter<B>> =
        plan.output_vrs.iter().map(|&vr| real_field::<B>(vr).map(|f| f.0)).collect::<Result<_, _>>()?;
    let info = describe::<B>()?;
    let mut rk4 = Rk4::new(info.states.iter().map(|&(s, d)| (s as usize, d as usize)).collect());
    let h = plan.step;
    // A parameter: the same at every step, as in Instance::do_step.
    let max_step = max_step_vr::<B>().map_or(h, |vr| block.real_field(vr));
    let mut log = NoLog;
    let started = Instant::now();
    for k in 0..steps {
        let t = plan.start + k as f64 * h;
        block.discrete_update(t, &tables, &mut log).map_err(|e| e.to_string())?;
        if !rk4.is_empty() {
            rk4.integrate(&mut block, &tables, t, h, max_step);
        }
        block.derivatives(t + h, &tables);
        block.outputs(t + h, &tables);
        black_box(&mut block);
    }
    let ns = started.elapsed().as_nanos() as f64;
    let out: Vec<f64> = getters.iter().map(|get| *get(&block)).collect();
    crate::check_finite(plan, &out)?;
    Ok(ns)
}
