//! The C boundary: the only module of the project with `unsafe` code.
//!
//! [`export_fmi2!`](crate::export_fmi2) expands, in a library's cdylib, into
//! every function of the FMI 2.0 common, Co-Simulation and Model Exchange
//! interfaces, each a one-line shim into a function here. Each of those:
//! 1. turns the `fmi2Component` pointer back into a [`Component`] (checking
//!    it is one of ours) and finds its block's table of calls, `Calls`,
//! 2. runs inside `catch_unwind` (a panic becomes `fmi2Fatal`, logged),
//! 3. goes through [`dispatch`] — the state table's one guard — into the
//!    safe [`Model`] methods,
//! 4. maps a typed error to an `fmi2Status` and one logger message, here
//!    and nowhere else.

use std::ffi::{CStr, CString, c_char};
use std::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

use crate::fmi2::*;

use crate::block::Block;
use crate::block::Log;
use crate::component::{BlockEntry, dispatch, find_by_guid};
use crate::error::{ErrorKind, FmiError};
use crate::instance::{Instance, Model};
use crate::model_info::LOG_CATEGORIES;
use crate::snapshot::Snapshot;
use crate::state_machine::{FmiFunction, Interface, ModelState};

const OK: fmi2Status = fmi2Status_fmi2OK;
const WARNING: fmi2Status = fmi2Status_fmi2Warning;
const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
const ERROR: fmi2Status = fmi2Status_fmi2Error;
const FATAL: fmi2Status = fmi2Status_fmi2Fatal;

/// Marks a live [`Component`]; cleared when it is freed, so a stale or
/// foreign pointer is refused rather than used.
const COMPONENT_MAGIC: u64 = 0x494d_5041_4354_434f; // "IMPACTCO"
const STATE_MAGIC: u64 = 0x494d_5041_4354_5354; // "IMPACTST"

/// Bit `i` enables `LOG_CATEGORIES[i]`.
#[derive(Clone, Copy)]
struct LogFilter(u32);

impl LogFilter {
    const EVENTS: u32 = 1 << 0;
    const WARNING: u32 = 1 << 1;
    const DISCARD: u32 = 1 << 2;
    const ERROR: u32 = 1 << 3;
    const FATAL: u32 = 1 << 4;
    const ALL: u32 = (1 << LOG_CATEGORIES.len()) - 1;
    /// Status messages are on unless switched off; event tracing only on request.
    const DEFAULT: u32 = Self::WARNING | Self::DISCARD | Self::ERROR | Self::FATAL;
}

fn category_bit(status: fmi2Status) -> u32 {
    match status {
        WARNING => LogFilter::WARNING,
        DISCARD => LogFilter::DISCARD,
        ERROR => LogFilter::ERROR,
        FATAL => LogFilter::FATAL,
        _ => LogFilter::EVENTS,
    }
}

fn category_name(bit: u32) -> &'static CStr {
    match bit {
        LogFilter::WARNING => c"logStatusWarning",
        LogFilter::DISCARD => c"logStatusDiscard",
        LogFilter::ERROR => c"logStatusError",
        LogFilter::FATAL => c"logStatusFatal",
        _ => c"logEvents",
    }
}

/// The master's logger and what is needed to call it.
pub(crate) struct Logger {
    callback: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: CString,
    filter: LogFilter,
    /// Warnings sent during the current call: the call then returns fmi2Warning.
    warnings: u32,
}

impl Logger {
    fn send(&mut self, status: fmi2Status, bit: u32, message: &str) {
        if self.filter.0 & bit == 0 {
            return;
        }
        let Some(callback) = self.callback else { return };
        // Interior NULs cannot cross into C; replace them rather than lose the message.
        let text = CString::new(message.replace('\0', "?")).expect("no NUL left");
        // SAFETY: `callback` is the master's fmi2CallbackLogger, given to
        // fmi2Instantiate with the promise that it stays valid for the
        // instance's life. Every pointer passed points to a NUL-terminated
        // string that lives until the call returns, and the message goes in
        // as an argument to a "%s" format, never as the format itself.
        unsafe {
            callback(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category_name(bit).as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        };
    }
}

impl Log for Logger {
    fn warning(&mut self, message: fmt::Arguments<'_>) {
        self.warnings += 1;
        if self.filter.0 & LogFilter::WARNING != 0 {
            self.send(WARNING, LogFilter::WARNING, &message.to_string());
        }
    }

    fn event(&mut self, message: fmt::Arguments<'_>) {
        if self.filter.0 & LogFilter::EVENTS != 0 {
            self.send(OK, LogFilter::EVENTS, &message.to_string());
        }
    }
}

/// What an `fmi2Component` points to: one allocation per instance, a
/// header every exported function can read without knowing the block
/// (`repr(C)`, so it sits at the same offsets for every block), then the
/// instance itself.
#[repr(C)]
struct Component<M> {
    header: Header,
    parts: Parts<M>,
}

#[repr(C)]
struct Header {
    /// [`COMPONENT_MAGIC`] while the instance lives.
    magic: u64,
    /// The block's half of every exported function.
    calls: &'static Calls,
}

/// One instance and what the boundary keeps beside it.
struct Parts<M> {
    model: M,
    logger: Logger,
    /// Backing store for the pointers fmi2GetString hands out; valid until
    /// the next call, as FMI 2.0 section 2.1.7 requires.
    strings: Vec<CString>,
}

/// The model, the logger and the string buffer of one instance.
type PartsFn<'a> = &'a mut dyn FnMut(&mut (dyn Model + 'static), &mut Logger, &mut Vec<CString>);

/// The block-specific half of the exported functions: one table per block
/// ([`Component::CALLS`]), like a vtable. The calls of a communication
/// step (get and set of Real, Integer and Boolean values, `fmi2DoStep`)
/// are compiled for the block, so the guard, the value table and the
/// physics are all static in them; being C functions (which cannot
/// unwind) they end the exported function in a plain jump. Every other
/// call reaches `dyn Model` through `with_parts`.
///
/// Each entry's contract: `c` is a live `Component<M>` of this table's `M`
/// (its header carries this table), and the pointer arguments are those
/// of the FMI 2.0 function of the same name.
struct Calls {
    with_parts: unsafe fn(c: fmi2Component, body: PartsFn<'_>),
    free: unsafe fn(c: fmi2Component),
    get_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Real) -> fmi2Status,
    get_integer: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Integer) -> fmi2Status,
    get_boolean: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *mut fmi2Boolean) -> fmi2Status,
    set_real: unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Real) -> fmi2Status,
    set_integer:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Integer) -> fmi2Status,
    set_boolean:
        unsafe extern "C" fn(fmi2Component, *const fmi2ValueReference, usize, *const fmi2Boolean) -> fmi2Status,
    do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real) -> fmi2Status,
}

/// A fresh instance of block `B` for `interface` behind the boundary, with
/// a silent logger ([`instantiate`] gives it the master's); `BlockEntry::bind`.
pub(crate) fn bind<B: Block>(resources: PathBuf, interface: Interface) -> Result<fmi2Component, String> {
    let logger = Logger {
        callback: None,
        environment: std::ptr::null_mut(),
        instance_name: CString::default(),
        filter: LogFilter(0),
        warnings: 0,
    };
    let component = Box::new(Component {
        header: Header { magic: COMPONENT_MAGIC, calls: &Component::<Instance<B>>::CALLS },
        parts: Parts { model: Instance::<B>::with_interface(resources, interface)?, logger, strings: Vec::new() },
    });
    Ok(Box::into_raw(component) as fmi2Component)
}

/// Makes the typed get/set entries of [`Calls`] in `impl Component<M>`:
/// `name: body, FmiFunction variant, value pointer type;`, each calling the
/// `Model` method of the same name.
macro_rules! value_calls {
    ($($name:ident: $body:ident, $function:ident, $value:ty;)*) => {
        $(
            unsafe extern "C" fn $name(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: $value) -> fmi2Status {
                // SAFETY: forwarded contract.
                unsafe { $body(Self::parts(c), FmiFunction::$function, vr, nvr, value, |m, v, x| m.$name(v, x)) }
            }
        )*
    };
}

/// Makes the exported typed get/set functions: the header check, then a
/// jump into the block's entry of the same name.
macro_rules! value_exports {
    ($($name:ident: $value:ty;)*) => {
        $(
            /// # Safety
            /// `c` as [`component`]; the arrays as [`get_array`] and [`set_array`].
            #[inline]
            pub unsafe fn $name(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: $value) -> fmi2Status {
                // SAFETY: `c` is passed on under this function's own contract.
                match unsafe { component(c) } {
                    // SAFETY: forwarded contract.
                    Some(k) => unsafe { (k.calls.$name)(k.c, vr, nvr, value) },
                    None => ERROR,
                }
            }
        )*
    };
}

impl<M: Model + 'static> Component<M> {
    const CALLS: Calls = Calls {
        with_parts: Self::with_parts,
        free: Self::free,
        get_real: Self::get_real,
        get_integer: Self::get_integer,
        get_boolean: Self::get_boolean,
        set_real: Self::set_real,
        set_integer: Self::set_integer,
        set_boolean: Self::set_boolean,
        do_step: Self::do_step,
    };

    /// # Safety
    /// The contract of [`Calls`].
    #[inline(always)]
    unsafe fn parts<'a>(c: fmi2Component) -> &'a mut Parts<M> {
        // SAFETY: by the contract, `c` came from Box::into_raw of a
        // Component<M> in `bind` and is not freed; the master calls an
        // instance from one thread at a time (FMI 2.0 section 2.1.4), so
        // no other reference to it is live during the call.
        unsafe { &mut (*(c as *mut Self)).parts }
    }

    /// # Safety
    /// The contract of [`Calls`].
    unsafe fn with_parts(c: fmi2Component, body: PartsFn<'_>) {
        // SAFETY: forwarded contract.
        let parts = unsafe { Self::parts(c) };
        body(&mut parts.model, &mut parts.logger, &mut parts.strings);
    }

    /// # Safety
    /// The contract of [`Calls`]; `c` is not used again.
    unsafe fn free(c: fmi2Component) {
        // SAFETY: `c` was made by Box::into_raw in `bind` and is taken back
        // exactly once: the magic is cleared first, so a second free is
        // refused by the header check.
        let mut component = unsafe { Box::from_raw(c as *mut Self) };
        component.header.magic = 0;
        let _ = catch_unwind(AssertUnwindSafe(move || drop(component)));
    }

    // The six typed get and set entries, alike but for the value type.
    value_calls! {
        get_real: get_array, GetReal, *mut fmi2Real;
        get_integer: get_array, GetInteger, *mut fmi2Integer;
        get_boolean: get_array, GetBoolean, *mut fmi2Boolean;
        set_real: set_array, SetReal, *const fmi2Real;
        set_integer: set_array, SetInteger, *const fmi2Integer;
        set_boolean: set_array, SetBoolean, *const fmi2Boolean;
    }

    unsafe extern "C" fn do_step(c: fmi2Component, t: fmi2Real, h: fmi2Real) -> fmi2Status {
        // SAFETY: forwarded contract.
        let Parts { model, logger, strings } = unsafe { Self::parts(c) };
        boundary(model, logger, strings, FmiFunction::DoStep, true, |m, logger, _| ok(m.do_step(t, h, logger)))
    }
}

/// What an `fmi2FMUstate` points to: plain data, no pointers into the instance.
struct SavedState {
    magic: u64,
    snapshot: Snapshot,
}

/// Turns a typed error into its status: an unusable state is Error, a
/// panic Fatal (handled in [`guarded`]); nothing here is Fatal.
fn status_of(_error: &FmiError) -> fmi2Status {
    ERROR
}

/// A checked `fmi2Component`: live, one of ours, and its block's calls.
#[derive(Clone, Copy)]
struct Checked {
    c: fmi2Component,
    calls: &'static Calls,
}

/// Step 1 of the module comment: the component behind an `fmi2Component`.
///
/// # Safety
/// `c` is NULL or a component returned by [`instantiate`] and not yet freed
/// (the FMI 2.0 contract of every function that takes an instance).
#[inline(always)]
unsafe fn component(c: fmi2Component) -> Option<Checked> {
    // SAFETY: by the contract above, a non-NULL `c` points to a live
    // Component, whose repr(C) header comes first; the magic number then
    // refuses a stale or foreign pointer that still points to readable
    // memory. The reference ends before the block's call uses `c`.
    let header = unsafe { (c as *const Header).as_ref() }?;
    (header.magic == COMPONENT_MAGIC).then_some(Checked { c, calls: header.calls })
}

/// Steps 2-4 of the module comment, for the calls outside the step path.
#[inline]
fn guarded(
    component: Option<Checked>,
    function: FmiFunction,
    body: impl FnOnce(&mut (dyn Model + 'static), &mut Logger, &mut Vec<CString>) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    let Some(Checked { c, calls }) = component else {
        return ERROR;
    };
    let mut body = Some(body);
    let mut status = ERROR;
    // SAFETY: `c` was checked to be a live Component with these calls.
    unsafe {
        (calls.with_parts)(c, &mut |model, logger, strings| {
            let body = body.take().expect("with_parts calls its body once");
            status = boundary(model, logger, strings, function, true, body);
        })
    };
    status
}

/// Steps 2-4 of the module comment for a model of type `M`: `dyn Model`
/// from [`guarded`], the block's own `Instance<B>` on the step path.
/// `may_warn` is false for the calls that never hand the block the logger
/// (getting and setting values), which then skip the warning count.
#[inline(always)]
fn boundary<M: Model + ?Sized>(
    model: &mut M,
    logger: &mut Logger,
    strings: &mut Vec<CString>,
    function: FmiFunction,
    may_warn: bool,
    body: impl FnOnce(&mut M, &mut Logger, &mut Vec<CString>) -> Result<fmi2Status, FmiError>,
) -> fmi2Status {
    if may_warn {
        logger.warnings = 0;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| dispatch(&mut *model, function, |m| body(m, logger, strings))));
    match outcome {
        Ok(Ok(status)) if may_warn && status == OK && logger.warnings > 0 => WARNING,
        Ok(Ok(status)) => status,
        Ok(Err(error)) => report_error(logger, function, &error),
        Err(panic) => report_panic(model, logger, function, panic),
    }
}

/// Step 4 for an error: one logger message, and its status. Kept out of
/// line so the successful path of every call stays short.
#[cold]
#[inline(never)]
fn report_error(logger: &mut Logger, function: FmiFunction, error: &FmiError) -> fmi2Status {
    let status = status_of(error);
    logger.send(status, category_bit(status), &format!("{}: {error}", function.name()));
    status
}

/// A panic inside a call: the instance becomes Fatal, the panic message is logged.
#[cold]
#[inline(never)]
fn report_panic<M: Model + ?Sized>(
    model: &mut M,
    logger: &mut Logger,
    function: FmiFunction,
    panic: Box<dyn std::any::Any + Send>,
) -> fmi2Status {
    model.set_state(ModelState::Fatal);
    let what = panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    logger.send(FATAL, LogFilter::FATAL, &format!("{}: internal error (panic): {what}", function.name()));
    FATAL
}

/// A slice from a C array; NULL is allowed only for an empty array.
///
/// # Safety
/// `ptr` must point to `n` valid elements when it is not NULL.
#[inline]
unsafe fn slice<'a, T>(ptr: *const T, n: usize, argument: &'static str) -> Result<&'a [T], FmiError> {
    if n == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(ErrorKind::NullPointer { argument }.into());
    }
    // SAFETY: the caller guarantees `n` valid elements at `ptr`.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// # Safety
/// As [`slice`], for writing.
#[inline]
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, argument: &'static str) -> Result<&'a mut [T], FmiError> {
    if n == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(ErrorKind::NullPointer { argument }.into());
    }
    // SAFETY: the caller guarantees `n` writable elements at `ptr`.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// # Safety
/// `ptr`, if not NULL, must point to a NUL-terminated string.
unsafe fn c_str<'a>(ptr: fmi2String, argument: &'static str) -> Result<&'a str, FmiError> {
    if ptr.is_null() {
        return Err(ErrorKind::NullPointer { argument }.into());
    }
    // SAFETY: the caller guarantees a NUL-terminated string.
    let s = unsafe { CStr::from_ptr(ptr) };
    s.to_str().map_err(|_| ErrorKind::BadState { reason: format!("argument \"{argument}\" is not UTF-8") }.into())
}

/// Turns `fmuResourceLocation` (a `file:` URI, FMI 2.0 section 2.1.6) into a
/// directory path; a plain absolute path is accepted too.
fn resource_dir(location: &str) -> Result<PathBuf, String> {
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

fn percent_decode(s: &str) -> Result<String, String> {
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
        // SAFETY: `functions`, if not NULL, points to the master's callbacks.
        let callbacks = unsafe { functions.as_ref() };
        // SAFETY: strings from the master are NUL-terminated (FMI 2.0).
        let name = unsafe { c_str(instance_name, "instanceName") };
        let mut logger = Logger {
            callback: callbacks.and_then(|f| f.logger),
            environment: callbacks.map_or(std::ptr::null_mut(), |f| f.componentEnvironment),
            instance_name: CString::new(name.as_ref().map_or("?", |n| *n)).unwrap_or_default(),
            filter: LogFilter(if logging_on != 0 { LogFilter::ALL } else { LogFilter::DEFAULT }),
            warnings: 0,
        };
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
        // SAFETY: as above.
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
        // SAFETY: as above.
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
        // SAFETY: `component` was just made by `bind`, with its block's calls.
        let calls = unsafe { (component as *const Header).as_ref() }.expect("bind returns a component").calls;
        let mut logger = Some(logger);
        // SAFETY: as above.
        unsafe {
            (calls.with_parts)(component, &mut |_, slot, _| {
                if let Some(master_logger) = logger.take() {
                    *slot = master_logger;
                }
            })
        };
        component
    }));
    outcome.unwrap_or(std::ptr::null_mut())
}

/// # Safety
/// `c` is NULL or was returned by [`instantiate`] and not yet freed.
pub unsafe fn free_instance(c: fmi2Component) {
    // SAFETY: `c` is passed on under this function's own contract.
    // SAFETY: `c` is passed on under this function's own contract.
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
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SetDebugLogging, |_, logger, _| {
        // SAFETY: `categories` holds `n_categories` strings (FMI 2.0).
        let names = unsafe { slice(categories, n_categories, "categories") }?;
        if names.is_empty() {
            logger.filter.0 = if logging_on != 0 { LogFilter::ALL } else { 0 };
            return Ok(OK);
        }
        let mut status = OK;
        for &name_ptr in names {
            // SAFETY: each category is a NUL-terminated string.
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

fn ok<T>(result: Result<T, FmiError>) -> Result<fmi2Status, FmiError> {
    result.map(|_| OK)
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
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SetupExperiment, |m, _, _| {
        ok(m.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time)))
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn enter_initialization_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::EnterInitializationMode, |m, _, _| ok(m.enter_initialization_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn exit_initialization_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::ExitInitializationMode, |m, _, _| ok(m.exit_initialization_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn terminate(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::Terminate, |m, _, _| ok(m.terminate()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn reset(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::Reset, |m, _, strings| {
        m.reset();
        strings.clear();
        Ok(OK)
    })
}

/// The body of fmi2GetReal, fmi2GetInteger and fmi2GetBoolean.
///
/// # Safety
/// `vr` holds `nvr` value references and `value` has room for `nvr` values.
#[inline(always)]
unsafe fn get_array<M: Model, T>(
    parts: &mut Parts<M>,
    function: FmiFunction,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut T,
    read: impl FnOnce(&mut M, &[u32], &mut [T]) -> Result<(), FmiError>,
) -> fmi2Status {
    let Parts { model, logger, strings } = parts;
    boundary(model, logger, strings, function, false, |m, _, _| {
        // SAFETY: FMI 2.0 array arguments, `nvr` elements each.
        let (vrs, out) = unsafe { (slice(vr, nvr, "vr")?, slice_mut(value, nvr, "value")?) };
        ok(read(m, vrs, out))
    })
}

/// The body of fmi2SetReal, fmi2SetInteger and fmi2SetBoolean.
///
/// # Safety
/// `vr` and `value` hold `nvr` elements each.
#[inline(always)]
unsafe fn set_array<M: Model, T>(
    parts: &mut Parts<M>,
    function: FmiFunction,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const T,
    write: impl FnOnce(&mut M, &[u32], &[T]) -> Result<(), FmiError>,
) -> fmi2Status {
    let Parts { model, logger, strings } = parts;
    boundary(model, logger, strings, function, false, |m, _, _| {
        // SAFETY: FMI 2.0 array arguments, `nvr` elements each.
        let (vrs, values) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        ok(write(m, vrs, values))
    })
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
/// As [`get_array`].
pub unsafe fn get_string(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::GetString, |m, _, strings| {
        // SAFETY: FMI 2.0 array arguments, `nvr` elements each.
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
/// As [`set_array`]; each string is NUL-terminated.
pub unsafe fn set_string(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SetString, |m, _, _| {
        // SAFETY: FMI 2.0 array arguments, `nvr` elements each.
        let (vrs, ptrs) = unsafe { (slice(vr, nvr, "vr")?, slice(value, nvr, "value")?) };
        let mut values = Vec::with_capacity(nvr);
        for &p in ptrs {
            // SAFETY: each value is a NUL-terminated string.
            values.push(unsafe { c_str(p, "value") }?);
        }
        ok(m.set_string(vrs, &values))
    })
}

/// # Safety
/// `state` points to an `fmi2FMUstate` that is NULL or one of ours.
pub unsafe fn get_fmu_state(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::GetFMUstate, |m, _, _| {
        if state.is_null() {
            return Err(ErrorKind::NullPointer { argument: "FMUstate" }.into());
        }
        // SAFETY: `state` is a valid, non-NULL slot.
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
    // SAFETY: `state` is valid (this function's contract).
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
/// As [`saved`].
pub unsafe fn set_fmu_state(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SetFMUstate, |m, _, _| {
        // SAFETY: forwarded contract.
        let saved = unsafe { saved(state) }?;
        ok(m.restore(&saved.snapshot))
    })
}

/// # Safety
/// `state` points to NULL or to one of our states.
pub unsafe fn free_fmu_state(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::FreeFMUstate, |_, _, _| {
        if state.is_null() {
            return Ok(OK);
        }
        // SAFETY: `state` is a valid pointer to an fmi2FMUstate slot.
        let slot = unsafe { &mut *state };
        if slot.is_null() {
            return Ok(OK);
        }
        // SAFETY: forwarded contract; checked by the magic.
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
/// `state` as [`saved`]; `size` is a valid pointer.
pub unsafe fn serialized_fmu_state_size(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SerializedFMUstateSize, |_, _, _| {
        // SAFETY: forwarded contract.
        let saved = unsafe { saved(state) }?;
        // SAFETY: `size`, if not NULL, is writable.
        let size = unsafe { size.as_mut() }.ok_or(ErrorKind::NullPointer { argument: "size" })?;
        *size = saved.snapshot.to_bytes().len();
        Ok(OK)
    })
}

/// # Safety
/// `bytes` has room for `size` bytes.
pub unsafe fn serialize_fmu_state(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SerializeFMUstate, |_, _, _| {
        // SAFETY: forwarded contract.
        let saved = unsafe { saved(state) }?;
        let data = saved.snapshot.to_bytes();
        if data.len() != size {
            return Err(ErrorKind::BadState {
                reason: format!("buffer of {size} bytes given, the state needs {}", data.len()),
            }
            .into());
        }
        // SAFETY: `bytes` has room for `size` bytes.
        let out = unsafe { slice_mut(bytes as *mut u8, size, "serializedState") }?;
        out.copy_from_slice(&data);
        Ok(OK)
    })
}

/// # Safety
/// `bytes` holds `size` bytes; `state` is a valid slot.
pub unsafe fn deserialize_fmu_state(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::DeSerializeFMUstate, |m, _, _| {
        // SAFETY: `bytes` holds `size` bytes.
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
        // SAFETY: `state` is a valid, non-NULL slot.
        unsafe { store_state(state, snapshot) }
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn unsupported(c: fmi2Component, function: FmiFunction, why: &'static str) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, function, |_, _, _| Err(ErrorKind::Unsupported { why }.into()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
#[inline]
pub unsafe fn do_step(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_set_prior: fmi2Boolean) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    match unsafe { component(c) } {
        // SAFETY: checked above; `t` and `h` are plain numbers.
        Some(k) => unsafe { (k.calls.do_step)(k.c, t, h) },
        None => ERROR,
    }
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn enter_event_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::EnterEventMode, |m, _, _| ok(m.enter_event_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`]; `event_info`, if
/// not NULL, is writable.
pub unsafe fn new_discrete_states(c: fmi2Component, event_info: *mut fmi2EventInfo) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::NewDiscreteStates, |m, logger, _| {
        // SAFETY: `event_info`, if not NULL, is writable (this function's contract).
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
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn enter_continuous_time_mode(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::EnterContinuousTimeMode, |m, _, _| ok(m.enter_continuous_time_mode()))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`]; the two flags, if
/// not NULL, are writable.
pub unsafe fn completed_integrator_step(
    c: fmi2Component,
    _no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::CompletedIntegratorStep, |m, _, _| {
        // SAFETY: the flags, if not NULL, are writable (this function's contract).
        let (enter, terminate) = unsafe { (enter_event_mode.as_mut(), terminate_simulation.as_mut()) };
        let enter = enter.ok_or(ErrorKind::NullPointer { argument: "enterEventMode" })?;
        let terminate = terminate.ok_or(ErrorKind::NullPointer { argument: "terminateSimulation" })?;
        *enter = m.completed_integrator_step()? as fmi2Boolean;
        *terminate = 0;
        Ok(OK)
    })
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`].
pub unsafe fn set_time(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SetTime, |m, _, _| ok(m.set_time(time)))
}

/// # Safety
/// `c` is NULL or a live component from [`instantiate`]; `x` holds `nx` values.
pub unsafe fn set_continuous_states(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, FmiFunction::SetContinuousStates, |m, _, _| {
        // SAFETY: `x` holds `nx` values (this function's contract).
        let x = unsafe { slice(x, nx, "x") }?;
        ok(m.set_continuous_states(x))
    })
}

/// The four getters of a Model Exchange vector (derivatives, event
/// indicators, states, nominals) in one: `read` fills the master's array.
///
/// # Safety
/// `c` is NULL or a live component from [`instantiate`]; `values` has room
/// for `n` values.
#[inline]
unsafe fn get_vector(
    c: fmi2Component,
    function: FmiFunction,
    values: *mut fmi2Real,
    n: usize,
    argument: &'static str,
    read: impl FnOnce(&mut (dyn Model + 'static), &mut [f64]) -> Result<(), FmiError>,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
    guarded(unsafe { component(c) }, function, |m, _, _| {
        // SAFETY: `values` has room for `n` values (this function's contract).
        let out = unsafe { slice_mut(values, n, argument) }?;
        ok(read(m, out))
    })
}

/// # Safety
/// As [`get_vector`].
pub unsafe fn get_derivatives(c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe { get_vector(c, FmiFunction::GetDerivatives, dx, nx, "derivatives", |m, v| m.get_derivatives(v)) }
}

/// # Safety
/// As [`get_vector`].
pub unsafe fn get_event_indicators(c: fmi2Component, z: *mut fmi2Real, ni: usize) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe {
        get_vector(c, FmiFunction::GetEventIndicators, z, ni, "eventIndicators", |m, v| m.get_event_indicators(v))
    }
}

/// # Safety
/// As [`get_vector`].
pub unsafe fn get_continuous_states(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe { get_vector(c, FmiFunction::GetContinuousStates, x, nx, "x", |m, v| m.get_continuous_states(v)) }
}

/// # Safety
/// As [`get_vector`].
pub unsafe fn get_nominals_of_continuous_states(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe {
        get_vector(c, FmiFunction::GetNominalsOfContinuousStates, x, nx, "x_nominal", |m, v| {
            m.get_nominals_of_continuous_states(v)
        })
    }
}

/// The five status getters in one: `answer` gives the value of the kinds
/// this FMU knows (for its value type), and every other kind is answered
/// with fmi2Discard (FMI 2.0 section 4.2.3: status information that is not
/// available; there are no asynchronous steps here).
///
/// # Safety
/// `c` is NULL or a live component from [`instantiate`]; `value`, if not
/// NULL, is writable.
unsafe fn status_of_kind<T>(
    c: fmi2Component,
    function: FmiFunction,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&dyn Model, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    // SAFETY: `c` is passed on under this function's own contract.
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
/// `value` is a valid pointer.
pub unsafe fn get_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe { status_of_kind(c, FmiFunction::GetStatus, kind, value, |_, _| None) }
}

/// # Safety
/// `value` is a valid pointer.
pub unsafe fn get_real_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe {
        status_of_kind(c, FmiFunction::GetRealStatus, kind, value, |m, kind| {
            (kind == fmi2StatusKind_fmi2LastSuccessfulTime).then(|| m.last_successful_time())
        })
    }
}

/// # Safety
/// `value` is a valid pointer.
pub unsafe fn get_integer_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe { status_of_kind(c, FmiFunction::GetIntegerStatus, kind, value, |_, _| None) }
}

/// # Safety
/// `value` is a valid pointer.
pub unsafe fn get_boolean_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe {
        status_of_kind(c, FmiFunction::GetBooleanStatus, kind, value, |m, kind| {
            (kind == fmi2StatusKind_fmi2Terminated).then(|| m.terminated_by_model() as fmi2Boolean)
        })
    }
}

/// # Safety
/// `value` is a valid pointer.
pub unsafe fn get_string_status(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    // SAFETY: passed on under this function's own contract.
    unsafe { status_of_kind(c, FmiFunction::GetStringStatus, kind, value, |_, _| None) }
}

/// Exports a library's blocks as the FMI 2.0 C API, in the library's cdylib:
/// `fmu_runtime::export_fmi2!(engines::BLOCKS);`
///
/// Each function is a one-line shim into [`crate::ffi`]; its signature is
/// checked against the typedef of the standard's header
/// (`fmi2FunctionTypes.h`, as transcribed in [`crate::fmi2`]).
#[macro_export]
macro_rules! export_fmi2 {
    ($blocks:expr) => {
        const _: () = {
            use $crate::__fmi2::*;
            use $crate::ffi;
            use $crate::state_machine::FmiFunction as F;

            // One line a function: its name, the standard's typedef it must
            // match, its arguments, and the call into `ffi` it forwards to.
            $crate::__fmi2_exports! {
                fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE () -> *const ::std::ffi::c_char = ffi::get_types_platform();
                fmi2GetVersion: fmi2GetVersionTYPE () -> *const ::std::ffi::c_char = ffi::get_version();
                fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE (c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status = ffi::set_debug_logging(c, on, n, cats);
                fmi2Instantiate: fmi2InstantiateTYPE (name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean) -> fmi2Component = ffi::instantiate($blocks, name, ty, guid, res, functions, visible, logging);
                fmi2FreeInstance: fmi2FreeInstanceTYPE (c: fmi2Component) -> () = ffi::free_instance(c);
                fmi2SetupExperiment: fmi2SetupExperimentTYPE (c: fmi2Component, td: fmi2Boolean, tol: fmi2Real, t0: fmi2Real, sd: fmi2Boolean, t1: fmi2Real) -> fmi2Status = ffi::setup_experiment(c, td, tol, t0, sd, t1);
                fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE (c: fmi2Component) -> fmi2Status = ffi::enter_initialization_mode(c);
                fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE (c: fmi2Component) -> fmi2Status = ffi::exit_initialization_mode(c);
                fmi2Terminate: fmi2TerminateTYPE (c: fmi2Component) -> fmi2Status = ffi::terminate(c);
                fmi2Reset: fmi2ResetTYPE (c: fmi2Component) -> fmi2Status = ffi::reset(c);
                fmi2GetReal: fmi2GetRealTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status = ffi::get_real(c, vr, n, v);
                fmi2GetInteger: fmi2GetIntegerTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status = ffi::get_integer(c, vr, n, v);
                fmi2GetBoolean: fmi2GetBooleanTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status = ffi::get_boolean(c, vr, n, v);
                fmi2GetString: fmi2GetStringTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status = ffi::get_string(c, vr, n, v);
                fmi2SetReal: fmi2SetRealTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status = ffi::set_real(c, vr, n, v);
                fmi2SetInteger: fmi2SetIntegerTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status = ffi::set_integer(c, vr, n, v);
                fmi2SetBoolean: fmi2SetBooleanTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status = ffi::set_boolean(c, vr, n, v);
                fmi2SetString: fmi2SetStringTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status = ffi::set_string(c, vr, n, v);
                fmi2GetFMUstate: fmi2GetFMUstateTYPE (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = ffi::get_fmu_state(c, s);
                fmi2SetFMUstate: fmi2SetFMUstateTYPE (c: fmi2Component, s: fmi2FMUstate) -> fmi2Status = ffi::set_fmu_state(c, s);
                fmi2FreeFMUstate: fmi2FreeFMUstateTYPE (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = ffi::free_fmu_state(c, s);
                fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE (c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status = ffi::serialized_fmu_state_size(c, s, size);
                fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE (c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte, size: usize) -> fmi2Status = ffi::serialize_fmu_state(c, s, b, size);
                fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE (c: fmi2Component, b: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status = ffi::deserialize_fmu_state(c, b, size, s);
                fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE (c: fmi2Component, _u: *const fmi2ValueReference, _nu: usize, _k: *const fmi2ValueReference, _nk: usize, _dk: *const fmi2Real, _du: *mut fmi2Real) -> fmi2Status = ffi::unsupported(c, F::GetDirectionalDerivative, "providesDirectionalDerivative is false");
                fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE (c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _o: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status = ffi::unsupported(c, F::SetRealInputDerivatives, "canInterpolateInputs is false: inputs are held over a step");
                fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE (c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _o: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status = ffi::unsupported(c, F::GetRealOutputDerivatives, "maxOutputDerivativeOrder is 0");
                fmi2DoStep: fmi2DoStepTYPE (c: fmi2Component, t: fmi2Real, h: fmi2Real, nsp: fmi2Boolean) -> fmi2Status = ffi::do_step(c, t, h, nsp);
                fmi2CancelStep: fmi2CancelStepTYPE (c: fmi2Component) -> fmi2Status = ffi::unsupported(c, F::CancelStep, "canRunAsynchronuously is false: no step is ever pending");
                fmi2GetStatus: fmi2GetStatusTYPE (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status = ffi::get_status(c, k, v);
                fmi2GetRealStatus: fmi2GetRealStatusTYPE (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status = ffi::get_real_status(c, k, v);
                fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status = ffi::get_integer_status(c, k, v);
                fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status = ffi::get_boolean_status(c, k, v);
                fmi2GetStringStatus: fmi2GetStringStatusTYPE (c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status = ffi::get_string_status(c, k, v);
                fmi2EnterEventMode: fmi2EnterEventModeTYPE (c: fmi2Component) -> fmi2Status = ffi::enter_event_mode(c);
                fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE (c: fmi2Component, e: *mut fmi2EventInfo) -> fmi2Status = ffi::new_discrete_states(c, e);
                fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE (c: fmi2Component) -> fmi2Status = ffi::enter_continuous_time_mode(c);
                fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE (c: fmi2Component, nsp: fmi2Boolean, em: *mut fmi2Boolean, ts: *mut fmi2Boolean) -> fmi2Status = ffi::completed_integrator_step(c, nsp, em, ts);
                fmi2SetTime: fmi2SetTimeTYPE (c: fmi2Component, t: fmi2Real) -> fmi2Status = ffi::set_time(c, t);
                fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE (c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status = ffi::set_continuous_states(c, x, nx);
                fmi2GetDerivatives: fmi2GetDerivativesTYPE (c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status = ffi::get_derivatives(c, dx, nx);
                fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE (c: fmi2Component, z: *mut fmi2Real, ni: usize) -> fmi2Status = ffi::get_event_indicators(c, z, ni);
                fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE (c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status = ffi::get_continuous_states(c, x, nx);
                fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE (c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status = ffi::get_nominals_of_continuous_states(c, x, nx);
            }
        };
    };
}

/// The shims of [`export_fmi2!`]: each an `extern "C"` function that only
/// forwards its arguments, checked at compile time against the standard's
/// typedef (`fmi2FunctionTypes.h`, as transcribed in [`crate::fmi2`]).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_exports {
    ($( $name:ident : $typedef:ident ( $($arg:ident : $ty:ty),* ) -> $ret:ty = $call:expr ; )*) => {
        $(
            #[unsafe(no_mangle)]
            #[allow(unused_unsafe)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) -> $ret {
                // SAFETY: the master passes the arguments the standard's
                // typedef of this function (checked below) describes, which
                // is the contract of the `ffi` function called.
                unsafe { $call }
            }
            const _: $typedef = Some($name);
        )*
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::block::{Block, DefaultExperiment, Documentation, Resources};
    use crate::component::entry;
    use crate::error::BlockError;

    crate::block_variables! {
        /// Panics when its input exceeds 1: stands in for a block with a bug.
        pub struct Faulty {
            /// Input
            #[input(name = "u", unit = "1")]
            u: f64 = 0.0,
            /// Output
            #[output(name = "y", unit = "1")]
            #[depends(u)]
            y: f64 = 0.0,
        }
    }

    impl Block for Faulty {
        const IDENTIFIER: &'static str = "Faulty";
        const DESCRIPTION: &'static str = "test block";
        const DOCUMENTATION: Documentation =
            Documentation { impact_name: "-", purpose: "-", equations: &[], default_data: "-", limitations: "-" };
        const DEFAULT_EXPERIMENT: DefaultExperiment =
            DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 };
        type Tables = ();
        fn load_tables(&self, _: &Resources<'_>) -> Result<(), BlockError> {
            Ok(())
        }
        fn outputs(&mut self, _: f64, _: &()) {
            assert!(self.u <= 1.0, "u = {} is more than this test block can take", self.u);
            self.y = self.u;
        }
    }

    const BLOCKS: &[BlockEntry] = &[entry::<Faulty>()];

    fn instantiate_faulty() -> fmi2Component {
        let guid = CString::new(crate::model_info::guid::<Faulty>().unwrap()).unwrap();
        let dir = CString::new(format!("file://{}", std::env::temp_dir().display())).unwrap();
        // SAFETY: every pointer is a valid NUL-terminated string or NULL,
        // as fmi2Instantiate expects.
        unsafe {
            instantiate(
                BLOCKS,
                c"t".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                dir.as_ptr(),
                std::ptr::null(),
                0,
                0,
            )
        }
    }

    #[test]
    fn a_panic_in_a_block_becomes_fatal_and_only_free_remains() {
        let c = instantiate_faulty();
        assert!(!c.is_null());
        // SAFETY: `c` is a live component from instantiate_faulty; the
        // arrays hold one element each.
        unsafe {
            assert_eq!(setup_experiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(enter_initialization_mode(c), OK);
            assert_eq!(exit_initialization_mode(c), OK);
            assert_eq!(set_real(c, &0, 1, &2.0), OK);
            let mut y = 0.0;
            assert_eq!(get_real(c, &1, 1, &mut y), FATAL);
            assert_eq!(do_step(c, 0.0, 0.1, 0), ERROR);
            assert_eq!(reset(c), ERROR);
            free_instance(c);
        }
    }

    #[test]
    fn null_and_stale_components_are_refused() {
        // SAFETY: NULL is allowed by `component`'s contract.
        unsafe {
            assert_eq!(do_step(std::ptr::null_mut(), 0.0, 0.1, 0), ERROR);
            free_instance(std::ptr::null_mut());
        }
        let c = instantiate_faulty();
        // SAFETY: `c` is live; null arrays with n > 0 must be refused.
        unsafe {
            assert_eq!(get_real(c, std::ptr::null(), 1, std::ptr::null_mut()), ERROR);
            free_instance(c);
        }
    }

    #[test]
    fn a_wrong_guid_or_type_instantiates_nothing() {
        let dir = CString::new(format!("file://{}", std::env::temp_dir().display())).unwrap();
        // SAFETY: valid strings and a NULL callbacks pointer, which
        // fmi2Instantiate accepts (no logger).
        unsafe {
            let c = instantiate(
                BLOCKS,
                c"t".as_ptr(),
                fmi2Type_fmi2CoSimulation,
                c"{nope}".as_ptr(),
                dir.as_ptr(),
                std::ptr::null(),
                0,
                0,
            );
            assert!(c.is_null());
            let guid = CString::new(crate::model_info::guid::<Faulty>().unwrap()).unwrap();
            let c = instantiate(BLOCKS, c"t".as_ptr(), 7, guid.as_ptr(), dir.as_ptr(), std::ptr::null(), 0, 0);
            assert!(c.is_null());
            // Both interfaces of the same binary.
            let c = instantiate(
                BLOCKS,
                c"t".as_ptr(),
                fmi2Type_fmi2ModelExchange,
                guid.as_ptr(),
                dir.as_ptr(),
                std::ptr::null(),
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!(do_step(c, 0.0, 0.1, 0), ERROR);
            free_instance(c);
        }
    }

    #[test]
    fn resource_locations_in_the_forms_masters_send() {
        let dir = std::env::temp_dir();
        let d = dir.to_str().unwrap();
        assert_eq!(resource_dir(&format!("file://{d}")).unwrap(), dir);
        assert_eq!(resource_dir(&format!("file:{d}")).unwrap(), dir);
        assert_eq!(resource_dir(&format!("file://localhost{d}")).unwrap(), dir);
        assert!(resource_dir("file:///no/such/dir").unwrap_err().contains("cannot be read"));
        assert!(resource_dir("http://example.org/x").unwrap_err().contains("not a file: URI"));
        assert_eq!(percent_decode("/a%20b").unwrap(), "/a b");
        assert!(percent_decode("/a%2").is_err());
    }
}
