//! The Model Exchange functions (FMI 2.0 chapter 3): the modes, events,
//! time and states, and the four vectors the master reads (derivatives,
//! event indicators, states, nominals).

use super::boundary::{OK, component, guarded, ok, slice, slice_mut};
use crate::error::{ErrorKind, FmiError};
use crate::fmi2::*;
use crate::instance::Model;
use crate::state_machine::FmiFunction;

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate).
pub unsafe fn enter_event_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c`, NULL or live, is the only pointer fmi2EnterEventMode takes.
    guarded(unsafe { component(c) }, FmiFunction::EnterEventMode, |m, _, _| ok(m.enter_event_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `event_info`, if not NULL, is writable.
pub unsafe fn new_discrete_states(c: fmi2Component, event_info: *mut fmi2EventInfo) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the block's
    // discrete update runs on it with its own logger.
    guarded(unsafe { component(c) }, FmiFunction::NewDiscreteStates, |m, logger, _| {
        // SAFETY: `event_info`, if not NULL, is the master's writable fmi2EventInfo.
        let out = unsafe { event_info.as_mut() }.ok_or(ErrorKind::NullPointer { argument: "fmi2eventInfo" })?;
        let info = m.new_discrete_states(logger)?;
        *out = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: info.values_of_continuous_states_changed as fmi2Boolean,
            nextEventTimeDefined: info.next_event_time.is_some() as fmi2Boolean,
            nextEventTime: info.next_event_time.unwrap_or(0.0),
        };
        Ok(OK)
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate).
pub unsafe fn enter_continuous_time_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c`, NULL or live, is the only pointer fmi2EnterContinuousTimeMode takes.
    guarded(unsafe { component(c) }, FmiFunction::EnterContinuousTimeMode, |m, _, _| ok(m.enter_continuous_time_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// the two flags, if not NULL, are writable.
pub unsafe fn completed_integrator_step(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); `_no_set_prior`
    // is a plain flag and unused.
    guarded(unsafe { component(c) }, FmiFunction::CompletedIntegratorStep, |m, _, _| {
        // SAFETY: the two flags are distinct and, if not NULL, writable
        // (this function's contract).
        let (enter, terminate) = unsafe { (enter_event_mode.as_mut(), terminate_simulation.as_mut()) };
        let enter = enter.ok_or(ErrorKind::NullPointer { argument: "enterEventMode" })?;
        let terminate = terminate.ok_or(ErrorKind::NullPointer { argument: "terminateSimulation" })?;
        *enter = m.completed_integrator_step()? as fmi2Boolean;
        *terminate = 0;
        Ok(OK)
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate).
pub unsafe fn set_time(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: `c` is NULL or live; `time` is a plain number.
    guarded(unsafe { component(c) }, FmiFunction::SetTime, |m, _, _| ok(m.set_time(time)))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `x` holds `nx` values.
pub unsafe fn set_continuous_states(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); `x` is read
    // only inside the guard.
    guarded(unsafe { component(c) }, FmiFunction::SetContinuousStates, |m, _, _| {
        // SAFETY: `x` holds `nx` values, only read (this function's contract).
        let x = unsafe { slice(x, nx, "x") }?;
        ok(m.set_continuous_states(x))
    })
}

/// The four getters of a Model Exchange vector (derivatives, event
/// indicators, states, nominals) in one: `read` fills the master's array.
///
/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `values` has room for `n` values.
#[inline]
unsafe fn get_vector(
    c: fmi2Component,
    function: FmiFunction,
    values: *mut fmi2Real,
    n: usize,
    argument: &'static str,
    read: impl FnOnce(&mut (dyn Model + 'static), &mut [f64]) -> Result<(), FmiError>,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); `values` is
    // written only once the state table admits `function`.
    guarded(unsafe { component(c) }, function, |m, _, _| {
        // SAFETY: `values` has room for `n` values (this function's contract).
        let out = unsafe { slice_mut(values, n, argument) }?;
        ok(read(m, out))
    })
}

/// # Safety
/// As `get_vector`: `c` NULL or live, `dx` room for `nx` values.
pub unsafe fn get_derivatives(c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: `dx` and `nx` are the vector of `get_vector`'s contract.
    unsafe { get_vector(c, FmiFunction::GetDerivatives, dx, nx, "derivatives", |m, v| m.get_derivatives(v)) }
}

/// # Safety
/// As `get_vector`: `c` NULL or live, `z` room for `ni` values.
pub unsafe fn get_event_indicators(c: fmi2Component, z: *mut fmi2Real, ni: usize) -> fmi2Status {
    // SAFETY: `z` and `ni` are the vector of `get_vector`'s contract.
    unsafe {
        get_vector(c, FmiFunction::GetEventIndicators, z, ni, "eventIndicators", |m, v| m.get_event_indicators(v))
    }
}

/// # Safety
/// As `get_vector`: `c` NULL or live, `x` room for `nx` values.
pub unsafe fn get_continuous_states(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: `x` and `nx` are the vector of `get_vector`'s contract.
    unsafe { get_vector(c, FmiFunction::GetContinuousStates, x, nx, "x", |m, v| m.get_continuous_states(v)) }
}

/// # Safety
/// As `get_vector`: `c` NULL or live, `x` room for `nx` values.
pub unsafe fn get_nominals_of_continuous_states(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: `x` (the nominals) and `nx` are the vector of `get_vector`'s contract.
    unsafe {
        get_vector(c, FmiFunction::GetNominalsOfContinuousStates, x, nx, "x_nominal", |m, v| {
            m.get_nominals_of_continuous_states(v)
        })
    }
}
