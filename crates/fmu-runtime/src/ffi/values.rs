//! Getting and setting variable values (FMI 2.0 section 2.1.7). Real,
//! Integer and Boolean are on the step path: a header check, then a jump
//! into the block's own entry of its `Calls` table. String goes through
//! `dyn Model`, and keeps the strings it hands out in the component.

use std::ffi::CString;

use super::boundary::{ERROR, OK, c_str, component, guarded, ok, slice, slice_mut};
use crate::fmi2::*;
use crate::state_machine::FmiFunction;

/// Makes the exported typed get/set functions: the header check, then a
/// jump into the block's entry of the same name.
macro_rules! value_exports {
    ($($name:ident: $value:ty;)*) => {
        $(
            /// # Safety
            /// `c` is NULL or a live component from [`instantiate`](super::instantiate);
            /// `vr` holds `nvr` value references and `value` `nvr` values
            /// (or room for them, for a getter).
            #[inline]
            pub unsafe fn $name(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: $value) -> fmi2Status {
                // SAFETY: `c` is NULL or live by this function's contract;
                // the arrays are not touched until the block's entry runs.
                match unsafe { component(c) } {
                    // SAFETY: `k.c` passed the header check, so it is a live
                    // component of the block whose table `k.calls` is, which
                    // with the arrays of this function's contract is the
                    // contract of the entry.
                    Some(k) => unsafe { (k.calls.$name)(k.c, vr, nvr, value) },
                    None => ERROR,
                }
            }
        )*
    };
}

value_exports! {
    get_real: *mut fmi2Real;
    get_integer: *mut fmi2Integer;
    get_boolean: *mut fmi2Boolean;
    set_real: *const fmi2Real;
    set_integer: *const fmi2Integer;
    set_boolean: *const fmi2Boolean;
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `vr` holds `nvr` value references and `value` has room for `nvr` pointers.
pub unsafe fn get_string(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the strings
    // handed out are the component's own, kept in its `strings`.
    guarded(unsafe { component(c) }, FmiFunction::GetString, |m, _, strings| {
        // SAFETY: `vr` is read and `value` written, `nvr` elements each;
        // what is written are pointers into `strings`, which the component
        // keeps until the next call.
        let (vrs, out) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        strings.resize(nvr.max(strings.len()), CString::default());
        m.get_string(vrs, &mut |i, s| {
            if strings[i].as_bytes() != s.as_bytes() {
                strings[i] = CString::new(s.replace('\0', "?")).expect("no NUL left");
            }
        })?;
        for (slot, s) in out.iter_mut().zip(strings.iter()) {
            *slot = s.as_ptr();
        }
        Ok(OK)
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `vr` and `value` hold `nvr` elements each, and each value is a
/// NUL-terminated string.
pub unsafe fn set_string(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the master's
    // strings are copied into the block before this call returns.
    guarded(unsafe { component(c) }, FmiFunction::SetString, |m, _, _| {
        // SAFETY: both arrays are only read, `nvr` elements each.
        let (vrs, ptrs) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        let mut values = Vec::with_capacity(nvr);
        for &p in ptrs {
            // SAFETY: each string the master passes is NUL-terminated; the
            // block copies it before this call returns.
            values.push(unsafe { c_str(p, "value") }?);
        }
        ok(m.set_string(vrs, &values))
    })
}
