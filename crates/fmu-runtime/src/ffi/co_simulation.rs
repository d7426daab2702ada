//! The Co-Simulation functions (FMI 2.0 chapter 4): `fmi2DoStep` on the
//! step path, and the status getters. The unsupported ones (input and
//! output derivatives, cancelling a step) are refused by
//! [`unsupported`](super::unsupported) in `export_fmi2!`.

use super::boundary::{DISCARD, ERROR, LogFilter, OK, component, guarded};
use crate::error::ErrorKind;
use crate::fmi2::*;
use crate::instance::Model;
use crate::state_machine::FmiFunction;

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate).
#[inline]
pub unsafe fn do_step(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_set_prior: fmi2Boolean) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the step's
    // numbers are checked by the block's entry, not here.
    match unsafe { component(c) } {
        // SAFETY: `k.c` passed the header check, so it is a live component
        // of the block whose table `k.calls` is; `t` and `h` are plain numbers.
        Some(k) => unsafe { (k.calls.do_step)(k.c, t, h) },
        None => ERROR,
    }
}

/// The five status getters in one: `answer` gives the value of the kinds
/// this FMU knows (for its value type), and every other kind is answered
/// with fmi2Discard (FMI 2.0 section 4.2.3: status information that is not
/// available; there are no asynchronous steps here).
///
/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `value`, if not NULL, is writable.
unsafe fn status_of_kind<T>(
    c: fmi2Component,
    function: FmiFunction,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&dyn Model, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); `value` is
    // checked for NULL inside the guard, after the state table.
    guarded(unsafe { component(c) }, function, |m, logger, _| {
        // SAFETY: `value`, if not NULL, is writable (this function's contract).
        let value = unsafe { value.as_mut() }.ok_or(ErrorKind::NullPointer { argument: "value" })?;
        if let Some(known) = answer(m, kind) {
            *value = known;
            return Ok(OK);
        }
        logger.send(
            DISCARD,
            LogFilter::DISCARD,
            &format!("{}: status kind {kind} is not available (no asynchronous steps)", function.name()),
        );
        Ok(DISCARD)
    })
}

/// # Safety
/// As `status_of_kind`: `c` NULL or live, `value` NULL or writable.
pub unsafe fn get_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    // SAFETY: the same pointers under the same contract; no kind is answered.
    unsafe { status_of_kind(c, FmiFunction::GetStatus, kind, value, |_, _| None) }
}

/// # Safety
/// As `status_of_kind`: `c` NULL or live, `value` NULL or writable.
pub unsafe fn get_real_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    // SAFETY: the same pointers under the same contract; `value` receives an fmi2Real.
    unsafe {
        status_of_kind(c, FmiFunction::GetRealStatus, kind, value, |m, kind| {
            (kind == fmi2StatusKind_fmi2LastSuccessfulTime).then(|| m.last_successful_time())
        })
    }
}

/// # Safety
/// As `status_of_kind`: `c` NULL or live, `value` NULL or writable.
pub unsafe fn get_integer_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    // SAFETY: the same pointers under the same contract; no Integer kind is answered.
    unsafe { status_of_kind(c, FmiFunction::GetIntegerStatus, kind, value, |_, _| None) }
}

/// # Safety
/// As `status_of_kind`: `c` NULL or live, `value` NULL or writable.
pub unsafe fn get_boolean_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    // SAFETY: the same pointers under the same contract; `value` receives an fmi2Boolean.
    unsafe {
        status_of_kind(c, FmiFunction::GetBooleanStatus, kind, value, |m, kind| {
            (kind == fmi2StatusKind_fmi2Terminated).then(|| m.terminated_by_model() as fmi2Boolean)
        })
    }
}

/// # Safety
/// As `status_of_kind`: `c` NULL or live, `value` NULL or writable.
pub unsafe fn get_string_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    // SAFETY: the same pointers under the same contract; no String kind is answered.
    unsafe { status_of_kind(c, FmiFunction::GetStringStatus, kind, value, |_, _| None) }
}
