//! The functions both interfaces share (FMI 2.0 section 2.1): platform and
//! version, instantiation and freeing, debug logging, the initialization
//! modes, terminate and reset, and the refusal of what this FMU does not provide.

use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use super::boundary::{ERROR, LogFilter, Logger, OK, WARNING, c_str, component, guarded, install_logger, ok, slice};
use crate::component::{BlockEntry, find_by_guid};
use crate::error::ErrorKind;
use crate::fmi2::*;
use crate::model_info::LOG_CATEGORIES;
use crate::state_machine::{FmiFunction, Interface};

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// The arguments are those of `fmi2Instantiate` (FMI 2.0 section 2.1.5).
#[allow(clippy::too_many_arguments)] // the standard's own signature, plus the registry
pub unsafe fn instantiate(
    blocks: &[BlockEntry],
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `functions`, if not NULL, points to the master's callbacks,
        // which stay valid for the instance's life (FMI 2.0 section 2.1.5).
        let callbacks = unsafe { functions.as_ref() };
        // SAFETY: the instance name, if not NULL, is the master's NUL-terminated string.
        let name = unsafe { c_str(instance_name, "instanceName") };
        let mut logger = Logger::new(
            callbacks,
            CString::new(name.as_ref().map_or("?", |n| *n)).unwrap_or_default(),
            if logging_on != 0 { LogFilter::ALL } else { LogFilter::DEFAULT },
        );
        if let Err(e) = name {
            logger.send(ERROR, LogFilter::ERROR, &format!("fmi2Instantiate: {e}"));
            return std::ptr::null_mut();
        }
        let mut refuse = |message: String| -> fmi2Component {
            logger.send(ERROR, LogFilter::ERROR, &format!("fmi2Instantiate: {message}"));
            std::ptr::null_mut()
        };
        #[allow(non_upper_case_globals)]
        let interface = match fmu_type {
            fmi2Type_fmi2ModelExchange => Interface::ModelExchange,
            fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            _ => {
                return refuse(format!(
                    "fmuType {fmu_type} requested; this FMU implements fmi2ModelExchange (0) and fmi2CoSimulation (1)"
                ));
            }
        };
        // SAFETY: the GUID, if not NULL, is the master's NUL-terminated string.
        let guid = match unsafe { c_str(guid, "fmuGUID") } {
            Ok(g) => g,
            Err(e) => return refuse(e.to_string()),
        };
        let Some(entry) = find_by_guid(blocks, guid) else {
            let known: Vec<String> = blocks
                .iter()
                .filter_map(|b| (b.describe)().ok().map(|i| format!("{} {}", b.identifier, i.guid)))
                .collect();
            return refuse(format!(
                "GUID {guid} matches no block of this binary (it holds: {}); \
                 the modelDescription.xml and the binary come from different builds",
                known.join(", ")
            ));
        };
        // SAFETY: the resource location, if not NULL, is the master's NUL-terminated string.
        let location = match unsafe { c_str(resource_location, "fmuResourceLocation") } {
            Ok(l) => l,
            Err(e) => return refuse(e.to_string()),
        };
        let dir = match resource_dir(location) {
            Ok(d) => d,
            Err(e) => return refuse(e),
        };
        let component = match (entry.bind)(dir, interface) {
            Ok(m) => m,
            Err(e) => return refuse(e),
        };
        // SAFETY: `component` was just made by `bind` and is returned to
        // the master only after this.
        unsafe { install_logger(component, logger) };
        component
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is NULL or was returned by [`instantiate`] and not yet freed.
pub unsafe fn free_instance(c: fmi2Component) {
    // SAFETY: `c` is NULL or the master's live instance (this function's
    // contract); a freed one is refused by its cleared magic.
    let checked = unsafe { component(c) };
    let status = guarded(checked, FmiFunction::FreeInstance, |_, _, _| Ok(OK));
    if let (OK, Some(k)) = (status, checked) {
        // SAFETY: `guarded` accepted `c` as a live component; it is not
        // used again (a second free finds the magic cleared).
        unsafe { (k.calls.free)(k.c) };
    }
}

/// # Safety
/// FMI 2.0 `fmi2SetDebugLogging` arguments.
pub unsafe fn set_debug_logging(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); only its
    // logger's filter is changed.
    guarded(unsafe { component(c) }, FmiFunction::SetDebugLogging, |_, logger, _| {
        // SAFETY: `categories` holds `n_categories` string pointers (FMI 2.0).
        let names = unsafe { slice(categories, n_categories, "categories") }?;
        if names.is_empty() {
            logger.filter.0 = if logging_on != 0 { LogFilter::ALL } else { 0 };
            return Ok(OK);
        }
        let mut status = OK;
        for &name_ptr in names {
            // SAFETY: each category name is a NUL-terminated string of the master.
            let name = unsafe { c_str(name_ptr, "categories") }?;
            match LOG_CATEGORIES.iter().position(|(n, _)| *n == name) {
                Some(i) if logging_on != 0 => logger.filter.0 |= 1 << i,
                Some(i) => logger.filter.0 &= !(1 << i),
                None => {
                    let known: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
                    logger.send(
                        WARNING,
                        LogFilter::WARNING,
                        &format!("fmi2SetDebugLogging: unknown log category \"{name}\" (known: {})", known.join(", ")),
                    );
                    status = WARNING;
                }
            }
        }
        Ok(status)
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn setup_experiment(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    // SAFETY: `c` is NULL or live (this function's contract); the times
    // and flags are plain values.
    guarded(unsafe { component(c) }, FmiFunction::SetupExperiment, |m, _, _| {
        ok(m.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time)))
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn enter_initialization_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c`, NULL or live, is the only pointer fmi2EnterInitializationMode takes.
    guarded(unsafe { component(c) }, FmiFunction::EnterInitializationMode, |m, _, _| ok(m.enter_initialization_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn exit_initialization_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c`, NULL or live, is the only pointer fmi2ExitInitializationMode takes.
    guarded(unsafe { component(c) }, FmiFunction::ExitInitializationMode, |m, _, _| ok(m.exit_initialization_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn terminate(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c`, NULL or live, is the only pointer fmi2Terminate takes.
    guarded(unsafe { component(c) }, FmiFunction::Terminate, |m, _, _| ok(m.terminate()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is NULL or live; clearing its string buffer is allowed
    // because fmi2GetString's pointers are valid only until the next call.
    guarded(unsafe { component(c) }, FmiFunction::Reset, |m, _, strings| {
        m.reset();
        strings.clear();
        Ok(OK)
    })
}

/// Refuses a function whose capability flag in the model description is
/// false, naming that flag.
///
/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn unsupported(c: fmi2Component, function: FmiFunction, why: &'static str) -> fmi2Status {
    // SAFETY: `c` is NULL or live; the caller's other arguments are never read.
    guarded(unsafe { component(c) }, function, |_, _, _| Err(ErrorKind::Unsupported { why }.into()))
}

/// Turns `fmuResourceLocation` (a `file:` URI, FMI 2.0 section 2.1.6) into a
/// directory path; a plain absolute path is accepted too.
pub(super) fn resource_dir(location: &str) -> Result<PathBuf, String> {
    let path = if let Some(rest) = location.strip_prefix("file://") {
        // file:///abs or file://localhost/abs
        let rest = rest.strip_prefix("localhost").unwrap_or(rest);
        percent_decode(rest)?
    } else if let Some(rest) = location.strip_prefix("file:") {
        percent_decode(rest)?
    } else if location.starts_with('/') {
        location.to_string()
    } else {
        return Err(format!("fmuResourceLocation \"{location}\" is not a file: URI"));
    };
    let dir = PathBuf::from(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => Ok(dir),
        Ok(_) => Err(format!("fmuResourceLocation \"{location}\" is not a directory")),
        Err(e) => Err(format!("fmuResourceLocation \"{location}\" cannot be read: {e}")),
    }
}

pub(super) fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3).ok_or_else(|| format!("bad escape in \"{s}\""))?;
            out.push(u8::from_str_radix(hex, 16).map_err(|_| format!("bad escape in \"{s}\""))?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("\"{s}\" is not UTF-8"))
}
