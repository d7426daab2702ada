//! FMU states (FMI 2.0 section 2.1.8): get, set and free, and their
//! serialization. An `fmi2FMUstate` is a boxed [`Snapshot`] behind a magic
//! number of its own, so a foreign or freed state is refused like a
//! foreign component.

use super::boundary::{OK, component, guarded, ok, slice, slice_mut};
use crate::error::{ErrorKind, FmiError};
use crate::fmi2::*;
use crate::snapshot::Snapshot;
use crate::state_machine::FmiFunction;

/// Marks a live [`SavedState`]; cleared when it is freed.
const STATE_MAGIC: u64 = 0x494d_5041_4354_5354; // "IMPACTST"

/// What an `fmi2FMUstate` points to: plain data, no pointers into the instance.
struct SavedState {
    magic: u64,
    snapshot: Snapshot,
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`](super::instantiate);
/// `state` points to an `fmi2FMUstate` that is NULL or one of ours.
pub unsafe fn get_fmu_state(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); `state` is
    // dereferenced only once the guard has admitted the call.
    guarded(unsafe { component(c) }, FmiFunction::GetFMUstate, |m, _, _| {
        if state.is_null() {
            return Err(ErrorKind::NullPointer { argument: "FMUstate" }.into());
        }
        // SAFETY: `state` was just checked non-NULL, and the master's slot is writable.
        unsafe { store_state(state, m.snapshot()) }
    })
}

/// Writes `snapshot` into the master's slot: into the SavedState already
/// there (FMI 2.0: a non-NULL slot holds a state from an earlier call, which
/// is then overwritten), or a new one if the slot is NULL.
///
/// # Safety
/// `state` is a valid pointer to an fmi2FMUstate slot.
unsafe fn store_state(state: *mut fmi2FMUstate, snapshot: Snapshot) -> Result<fmi2Status, FmiError> {
    // SAFETY: `state` is valid and unaliased for this call (this function's contract).
    let slot = unsafe { &mut *state };
    // SAFETY: a non-NULL slot holds one of our SavedStates or a foreign
    // pointer; the magic refuses anything else.
    match unsafe { (*slot as *mut SavedState).as_mut() } {
        Some(saved) if saved.magic == STATE_MAGIC => saved.snapshot = snapshot,
        Some(_) => {
            return Err(ErrorKind::BadState { reason: "the FMUstate slot holds a foreign pointer".into() }.into());
        }
        None => *slot = Box::into_raw(Box::new(SavedState { magic: STATE_MAGIC, snapshot })) as fmi2FMUstate,
    }
    Ok(OK)
}

/// # Safety
/// `state` is NULL or a state made by [`get_fmu_state`] or [`deserialize_fmu_state`].
unsafe fn saved<'a>(state: fmi2FMUstate) -> Result<&'a SavedState, FmiError> {
    // SAFETY: the caller guarantees NULL or one of ours; the magic checks it.
    match unsafe { (state as *const SavedState).as_ref() } {
        Some(s) if s.magic == STATE_MAGIC => Ok(s),
        Some(_) => Err(ErrorKind::BadState { reason: "not an FMUstate of this FMU".into() }.into()),
        None => Err(ErrorKind::NullPointer { argument: "FMUstate" }.into()),
    }
}

/// # Safety
/// `c` as [`get_fmu_state`]; `state` is NULL or a state of this FMU.
pub unsafe fn set_fmu_state(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the restore
    // overwrites its instance, which the guard has checked can take one.
    guarded(unsafe { component(c) }, FmiFunction::SetFMUstate, |m, _, _| {
        // SAFETY: `state` is NULL or ours (this function's contract); it is only read.
        let saved = unsafe { saved(state) }?;
        ok(m.restore(&saved.snapshot))
    })
}

/// # Safety
/// `c` as [`get_fmu_state`]; `state` is NULL or points to a slot holding
/// NULL or a state of this FMU.
pub unsafe fn free_fmu_state(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); freeing a
    // state touches only the state, never the instance.
    guarded(unsafe { component(c) }, FmiFunction::FreeFMUstate, |_, _, _| {
        if state.is_null() {
            return Ok(OK);
        }
        // SAFETY: `state` is non-NULL here and points to the master's slot.
        let slot = unsafe { &mut *state };
        if slot.is_null() {
            return Ok(OK);
        }
        // SAFETY: the slot holds a state of this FMU or a foreign pointer,
        // which the magic refuses before anything is freed.
        unsafe { saved(*slot) }?;
        // SAFETY: the slot holds a Box<SavedState> made by Box::into_raw; the
        // slot is set to NULL so it is not freed twice (FMI 2.0 section 2.1.8).
        let mut boxed = unsafe { Box::from_raw(*slot as *mut SavedState) };
        boxed.magic = 0;
        drop(boxed);
        *slot = std::ptr::null_mut();
        Ok(OK)
    })
}

/// # Safety
/// `c` as [`get_fmu_state`]; `state` as [`set_fmu_state`]; `size` is NULL
/// or writable.
pub unsafe fn serialized_fmu_state_size(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the instance
    // itself is not read, only the state given.
    guarded(unsafe { component(c) }, FmiFunction::SerializedFMUstateSize, |_, _, _| {
        // SAFETY: `state` is NULL or ours; only its snapshot's size is read.
        let saved = unsafe { saved(state) }?;
        // SAFETY: `size`, if not NULL, is writable (this function's contract).
        let size = unsafe { size.as_mut() }.ok_or(ErrorKind::NullPointer { argument: "size" })?;
        *size = saved.snapshot.to_bytes().len();
        Ok(OK)
    })
}

/// # Safety
/// `c` as [`get_fmu_state`]; `state` as [`set_fmu_state`]; `bytes` has
/// room for `size` bytes.
pub unsafe fn serialize_fmu_state(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the bytes go
    // to the master's buffer, not into the instance.
    guarded(unsafe { component(c) }, FmiFunction::SerializeFMUstate, |_, _, _| {
        // SAFETY: `state` is NULL or ours; its snapshot is read to be copied out.
        let saved = unsafe { saved(state) }?;
        let data = saved.snapshot.to_bytes();
        if data.len() != size {
            return Err(ErrorKind::BadState {
                reason: format!("buffer of {size} bytes given, the state needs {}", data.len()),
            }
            .into());
        }
        // SAFETY: `bytes` has room for `size` bytes, which is the length
        // just checked; fmi2Byte is a C char, the size of u8.
        let out = unsafe { slice_mut(bytes as *mut u8, size, "serializedState") }?;
        out.copy_from_slice(&data);
        Ok(OK)
    })
}

/// # Safety
/// `c` as [`get_fmu_state`]; `bytes` holds `size` bytes; `state` is NULL or
/// a writable slot holding NULL or a state of this FMU.
pub unsafe fn deserialize_fmu_state(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); its GUID is
    // what the bytes are checked against.
    guarded(unsafe { component(c) }, FmiFunction::DeSerializeFMUstate, |m, _, _| {
        // SAFETY: `bytes` holds `size` bytes, only read; fmi2Byte is the size of u8.
        let data = unsafe { slice(bytes as *const u8, size, "serializedState") }?;
        let snapshot = Snapshot::from_bytes(data)?;
        if snapshot.guid != m.guid() {
            return Err(ErrorKind::BadState {
                reason: format!("the state belongs to the FMU with GUID {}, not {}", snapshot.guid, m.guid()),
            }
            .into());
        }
        if state.is_null() {
            return Err(ErrorKind::NullPointer { argument: "FMUstate" }.into());
        }
        // SAFETY: `state` was just checked non-NULL and is the master's writable slot.
        unsafe { store_state(state, snapshot) }
    })
}
