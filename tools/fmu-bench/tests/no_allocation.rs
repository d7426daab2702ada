//! No heap allocation on the path of fmi2SetReal, fmi2DoStep and
//! fmi2GetReal when logging is off.
//!
//! A counting global allocator (per thread, so the parallel tests do not
//! see each other's allocations) is armed around steps of every block of
//! every library and of the benchmark's floor, driven through the safe API
//! exactly as the runtime's `ffi/` drives it: `component::dispatch` (the state guard),
//! then `Model::set_real`, `Model::do_step` and `Model::get_real` on the
//! `Box<dyn Model>` that `BlockEntry::instantiate` makes, with a logger
//! that drops everything. The C side of the same path (the runtime's `ffi/` itself) is
//! counted by the C harness of `make bench` (`c/harness.c`, the
//! "allocations" figure of every row).
//!
//! This file holds the project's only `unsafe` outside the runtime's `ffi/`: a global
//! allocator is an `unsafe trait`; it forwards every call to `System`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use fmu_bench::{Plan, all_blocks, initialized, model_step};
use fmu_runtime::testing::ScratchFmu;

struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: during thread teardown the counters may be gone.
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: every method forwards its arguments unchanged to `System`, which
// upholds the GlobalAlloc contract; counting touches only const-initialized
// thread-locals without destructors, so it never allocates or recurses.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract is passed on.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// Allocations made on this thread while `f` runs.
fn allocations_in<R>(f: impl FnOnce() -> R) -> (u64, R) {
    ALLOCATIONS.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (ALLOCATIONS.with(Cell::get), r)
}

#[test]
fn the_counter_counts() {
    let (n, v) = allocations_in(|| std::hint::black_box(vec![1.0f64; 16]));
    assert_eq!(n, 1);
    drop(v);
    let (n, _) = allocations_in(|| std::hint::black_box(format!("{}", 2.5)));
    assert!(n >= 1);
}

/// A scratch folder laid out as an unpacked FMU's, with the block's shipped
/// resources: one per call, since the tests run on parallel threads.
fn scratch_of(info: &fmu_runtime::ModelInfo) -> ScratchFmu {
    ScratchFmu::new(info.identifier, info.resources).unwrap()
}

/// Steps `steps` times with communication step `h` and returns the
/// allocations counted inside the loop.
fn allocations_per_run(plan: &Plan, h: f64, steps: u64) -> u64 {
    let entry = fmu_bench::find_block(&plan.identifier).unwrap();
    let mut model = initialized(&entry, plan).unwrap_or_else(|e| panic!("{}: {e}", plan.identifier));
    let mut plan = plan.clone();
    plan.step = h;
    let mut out = vec![0.0; plan.output_vrs.len()];
    let (n, result) = allocations_in(|| {
        for k in 0..steps {
            model_step(model.as_mut(), &plan, plan.start + k as f64 * h, &mut out)?;
        }
        Ok::<(), String>(())
    });
    result.unwrap_or_else(|e| panic!("{}: {e}", plan.identifier));
    assert!(out.iter().all(|y| y.is_finite()), "{}: {out:?}", plan.identifier);
    n
}

#[test]
fn set_real_do_step_get_real_never_allocate_for_any_block() {
    let blocks = all_blocks();
    assert!(blocks.iter().any(|b| b.identifier == "BenchPassThrough"));
    assert!(blocks.iter().any(|b| b.identifier == "EngineSpeedOut"));
    assert!(blocks.iter().any(|b| b.identifier == "EngineSpeedIn"));
    let mut failures = Vec::new();
    for entry in blocks {
        let info = (entry.describe)().unwrap();
        let scratch = scratch_of(&info);
        let dir = scratch.root();
        let plan = Plan::from_info(&info, &dir.join("none.so"), dir);
        let h = plan.step;
        // The DefaultExperiment's step, a step that is not a whole number of
        // internal sub-steps, and a shorter one.
        for step in [h, 2.5 * h, 0.1 * h] {
            let n = allocations_per_run(&plan, step, 200);
            if n != 0 {
                failures.push(format!("{}: {n} allocations in 200 steps of {step} s", info.identifier));
            }
        }
    }
    assert!(failures.is_empty(), "allocations on the step path:\n{}", failures.join("\n"));
}

#[test]
fn an_allocation_inside_the_runtime_is_seen() {
    // The negative control: a refused step formats its error message, and
    // the counter must see that allocation made deep in fmu-runtime.
    let entry = fmu_bench::find_block("BenchPassThrough").unwrap();
    let info = (entry.describe)().unwrap();
    let scratch = scratch_of(&info);
    let dir = scratch.root();
    let plan = Plan::from_info(&info, &dir.join("none.so"), dir);
    let mut model = initialized(&entry, &plan).unwrap();
    let mut out = [0.0; 2];
    let (n, result) = allocations_in(|| model_step(model.as_mut(), &plan, 5.0, &mut out));
    assert!(result.unwrap_err().contains("is not the end of the previous step"));
    assert!(n >= 1, "{n}");
}

#[test]
fn model_exchange_states_derivatives_and_indicators_never_allocate_for_any_block() {
    // The calls of a Model Exchange integrator's right-hand side
    // and event detection, on every block, after the initial event.
    use fmu_runtime::component::dispatch;
    use fmu_runtime::state_machine::FmiFunction as F;
    use fmu_runtime::{FmiError, Interface};
    let mut failures = Vec::new();
    for entry in all_blocks() {
        let info = (entry.describe)().unwrap();
        let scratch = scratch_of(&info);
        let dir = scratch.root();
        let plan = Plan::from_info(&info, &dir.join("none.so"), dir);
        let mut model = (entry.instantiate_for)(plan.resources_dir(), Interface::ModelExchange).unwrap();
        let m = model.as_mut();
        fmu_bench::initialize_model_exchange(m, &plan).unwrap_or_else(|e| panic!("{}: {e}", info.identifier));
        let (mut x, mut dx, mut z) =
            (vec![0.0; info.states.len()], vec![0.0; info.states.len()], vec![0.0; info.event_indicators]);
        // Explicit Euler steps far below any block's time constant: the
        // values do not matter here, only that each call is made.
        let h = plan.step * 1e-3;
        let (n, result) = allocations_in(|| {
            for k in 1..=200 {
                dispatch(m, F::SetTime, |m| m.set_time(plan.start + k as f64 * h))?;
                dispatch(m, F::GetContinuousStates, |m| m.get_continuous_states(&mut x))?;
                dispatch(m, F::GetDerivatives, |m| m.get_derivatives(&mut dx))?;
                for (xi, di) in x.iter_mut().zip(&dx) {
                    *xi += h * di;
                }
                dispatch(m, F::SetContinuousStates, |m| m.set_continuous_states(&x))?;
                dispatch(m, F::GetEventIndicators, |m| m.get_event_indicators(&mut z))?;
                dispatch(m, F::CompletedIntegratorStep, |m| m.completed_integrator_step())?;
            }
            Ok::<(), FmiError>(())
        });
        result.unwrap_or_else(|e| panic!("{}: {e}", info.identifier));
        if n != 0 {
            failures.push(format!("{}: {n} allocations in 200 Model Exchange steps", info.identifier));
        }
    }
    assert!(failures.is_empty(), "allocations on the Model Exchange path:\n{}", failures.join("\n"));
}
