//! The FMI 2.0 C types, transcribed from the standard's headers
//! `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h` (FMI 2.0.4, Modelica
//! Association; the standard's section 2.1.2 to 2.1.4, 3.2 and 4.2).
//!
//! Why our own and not the `fmi-sys` crate's bindings: every `#[no_mangle]`
//! function of a dependency is exported from a cdylib, and `fmi-sys` brings
//! one (`callback_log`, its logger bridge), which then sat beside the fmi2*
//! functions in every FMU's dynamic symbol table. A linker version script
//! cannot take it out, since rustc already passes its own and GNU ld refuses
//! two anonymous ones. These are plain data types: no code, nothing exported.
//! The test below checks each one against `fmi-sys`'s bindgen output of the
//! same headers (a dev-dependency only), so a slip in the transcription
//! fails `cargo test`.
//!
//! The names are the C names, so that the code reads like the standard.

#![allow(non_camel_case_types, non_snake_case, non_upper_case_globals)]

use std::ffi::{c_char, c_int, c_uint, c_void};

// ---- fmi2TypesPlatform.h ("default" platform)

pub type fmi2Component = *mut c_void;
pub type fmi2ComponentEnvironment = *mut c_void;
pub type fmi2FMUstate = *mut c_void;
pub type fmi2ValueReference = c_uint;
pub type fmi2Real = f64;
pub type fmi2Integer = c_int;
pub type fmi2Boolean = c_int;
pub type fmi2Char = c_char;
pub type fmi2String = *const fmi2Char;
pub type fmi2Byte = c_char;

pub const fmi2True: fmi2Boolean = 1;
pub const fmi2False: fmi2Boolean = 0;

// ---- fmi2FunctionTypes.h: data types. The C enums are `int`-sized with
// values from 0 in declaration order; gcc and MSVC give them an unsigned
// int on the platforms FMI 2.0 defines.

pub type fmi2Status = c_uint;
pub const fmi2Status_fmi2OK: fmi2Status = 0;
pub const fmi2Status_fmi2Warning: fmi2Status = 1;
pub const fmi2Status_fmi2Discard: fmi2Status = 2;
pub const fmi2Status_fmi2Error: fmi2Status = 3;
pub const fmi2Status_fmi2Fatal: fmi2Status = 4;
pub const fmi2Status_fmi2Pending: fmi2Status = 5;

pub type fmi2Type = c_uint;
pub const fmi2Type_fmi2ModelExchange: fmi2Type = 0;
pub const fmi2Type_fmi2CoSimulation: fmi2Type = 1;

pub type fmi2StatusKind = c_uint;
pub const fmi2StatusKind_fmi2DoStepStatus: fmi2StatusKind = 0;
pub const fmi2StatusKind_fmi2PendingStatus: fmi2StatusKind = 1;
pub const fmi2StatusKind_fmi2LastSuccessfulTime: fmi2StatusKind = 2;
pub const fmi2StatusKind_fmi2Terminated: fmi2StatusKind = 3;

pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
pub type fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
pub type fmi2StepFinished =
    Option<unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status)>;

/// The master's callbacks, given to `fmi2Instantiate` (section 2.1.5).
#[repr(C)]
#[derive(Debug, Copy, Clone)]
pub struct fmi2CallbackFunctions {
    pub logger: fmi2CallbackLogger,
    pub allocateMemory: fmi2CallbackAllocateMemory,
    pub freeMemory: fmi2CallbackFreeMemory,
    pub stepFinished: fmi2StepFinished,
    pub componentEnvironment: fmi2ComponentEnvironment,
}

/// What `fmi2NewDiscreteStates` reports (Model Exchange, section 3.2.2).
#[repr(C)]
#[derive(Debug, Copy, Clone, Default)]
pub struct fmi2EventInfo {
    pub newDiscreteStatesNeeded: fmi2Boolean,
    pub terminateSimulation: fmi2Boolean,
    pub nominalsOfContinuousStatesChanged: fmi2Boolean,
    pub valuesOfContinuousStatesChanged: fmi2Boolean,
    pub nextEventTimeDefined: fmi2Boolean,
    pub nextEventTime: fmi2Real,
}

// ---- fmi2FunctionTypes.h: the function types, as the nullable function
// pointers a master loads (`Option<fn>`, as bindgen writes a C typedef).

/// One `pub type <Name>TYPE = Option<unsafe extern "C" fn(...) -> ...>;` a line.
macro_rules! function_types {
    ($( $name:ident ( $($arg:ident : $ty:ty),* ) $(-> $ret:ty)? ; )*) => {
        $( pub type $name = Option<unsafe extern "C" fn($($arg: $ty),*) $(-> $ret)?>; )*
    };
}

function_types! {
    // Common functions (section 2.1).
    fmi2GetTypesPlatformTYPE() -> *const c_char;
    fmi2GetVersionTYPE() -> *const c_char;
    fmi2SetDebugLoggingTYPE(c: fmi2Component, loggingOn: fmi2Boolean, nCategories: usize, categories: *const fmi2String) -> fmi2Status;
    fmi2InstantiateTYPE(instanceName: fmi2String, fmuType: fmi2Type, fmuGUID: fmi2String, fmuResourceLocation: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, loggingOn: fmi2Boolean) -> fmi2Component;
    fmi2FreeInstanceTYPE(c: fmi2Component);
    fmi2SetupExperimentTYPE(c: fmi2Component, toleranceDefined: fmi2Boolean, tolerance: fmi2Real, startTime: fmi2Real, stopTimeDefined: fmi2Boolean, stopTime: fmi2Real) -> fmi2Status;
    fmi2EnterInitializationModeTYPE(c: fmi2Component) -> fmi2Status;
    fmi2ExitInitializationModeTYPE(c: fmi2Component) -> fmi2Status;
    fmi2TerminateTYPE(c: fmi2Component) -> fmi2Status;
    fmi2ResetTYPE(c: fmi2Component) -> fmi2Status;
    fmi2GetRealTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real) -> fmi2Status;
    fmi2GetIntegerTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer) -> fmi2Status;
    fmi2GetBooleanTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean) -> fmi2Status;
    fmi2GetStringTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String) -> fmi2Status;
    fmi2SetRealTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real) -> fmi2Status;
    fmi2SetIntegerTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer) -> fmi2Status;
    fmi2SetBooleanTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean) -> fmi2Status;
    fmi2SetStringTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String) -> fmi2Status;
    fmi2GetFMUstateTYPE(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status;
    fmi2SetFMUstateTYPE(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status;
    fmi2FreeFMUstateTYPE(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status;
    fmi2SerializedFMUstateSizeTYPE(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize) -> fmi2Status;
    fmi2SerializeFMUstateTYPE(c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize) -> fmi2Status;
    fmi2DeSerializeFMUstateTYPE(c: fmi2Component, serializedState: *const fmi2Byte, size: usize, FMUstate: *mut fmi2FMUstate) -> fmi2Status;
    fmi2GetDirectionalDerivativeTYPE(c: fmi2Component, vUnknown_ref: *const fmi2ValueReference, nUnknown: usize, vKnown_ref: *const fmi2ValueReference, nKnown: usize, dvKnown: *const fmi2Real, dvUnknown: *mut fmi2Real) -> fmi2Status;
    // Model Exchange (section 3.2).
    fmi2EnterEventModeTYPE(c: fmi2Component) -> fmi2Status;
    fmi2NewDiscreteStatesTYPE(c: fmi2Component, fmi2eventInfo: *mut fmi2EventInfo) -> fmi2Status;
    fmi2EnterContinuousTimeModeTYPE(c: fmi2Component) -> fmi2Status;
    fmi2CompletedIntegratorStepTYPE(c: fmi2Component, noSetFMUStatePriorToCurrentPoint: fmi2Boolean, enterEventMode: *mut fmi2Boolean, terminateSimulation: *mut fmi2Boolean) -> fmi2Status;
    fmi2SetTimeTYPE(c: fmi2Component, time: fmi2Real) -> fmi2Status;
    fmi2SetContinuousStatesTYPE(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status;
    fmi2GetDerivativesTYPE(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status;
    fmi2GetEventIndicatorsTYPE(c: fmi2Component, eventIndicators: *mut fmi2Real, ni: usize) -> fmi2Status;
    fmi2GetContinuousStatesTYPE(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status;
    fmi2GetNominalsOfContinuousStatesTYPE(c: fmi2Component, x_nominal: *mut fmi2Real, nx: usize) -> fmi2Status;
    // Co-Simulation (section 4.2).
    fmi2SetRealInputDerivativesTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *const fmi2Real) -> fmi2Status;
    fmi2GetRealOutputDerivativesTYPE(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, order: *const fmi2Integer, value: *mut fmi2Real) -> fmi2Status;
    fmi2DoStepTYPE(c: fmi2Component, currentCommunicationPoint: fmi2Real, communicationStepSize: fmi2Real, noSetFMUStatePriorToCurrentPoint: fmi2Boolean) -> fmi2Status;
    fmi2CancelStepTYPE(c: fmi2Component) -> fmi2Status;
    fmi2GetStatusTYPE(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status;
    fmi2GetRealStatusTYPE(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status;
    fmi2GetIntegerStatusTYPE(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status;
    fmi2GetBooleanStatusTYPE(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status;
    fmi2GetStringStatusTYPE(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status;
}

#[cfg(test)]
mod tests {
    //! Each type above against `fmi-sys`'s bindgen output of the standard's
    //! headers: an identity function from ours to theirs compiles only if
    //! the two are the same type. The two structs are nominal types in
    //! either crate, so they are compared by layout instead. The two
    //! function types that take them (fmi2InstantiateTYPE and
    //! fmi2NewDiscreteStatesTYPE) cannot be compared as types; their other
    //! parameters are aliases checked here, and fmpy, libcosim and ecos call
    //! both in every test run.

    use std::mem::{align_of, offset_of, size_of};

    use fmi_sys::fmi2 as header;

    macro_rules! same_types {
        ($($name:ident),* $(,)?) => {
            $( const _: fn(super::$name) -> header::$name = |x| x; )*
        };
    }

    same_types!(
        fmi2Component,
        fmi2ComponentEnvironment,
        fmi2FMUstate,
        fmi2ValueReference,
        fmi2Real,
        fmi2Integer,
        fmi2Boolean,
        fmi2Char,
        fmi2String,
        fmi2Byte,
        fmi2Status,
        fmi2Type,
        fmi2StatusKind,
        fmi2CallbackLogger,
        fmi2CallbackAllocateMemory,
        fmi2CallbackFreeMemory,
        fmi2StepFinished,
        fmi2GetTypesPlatformTYPE,
        fmi2GetVersionTYPE,
        fmi2SetDebugLoggingTYPE,
        fmi2FreeInstanceTYPE,
        fmi2SetupExperimentTYPE,
        fmi2EnterInitializationModeTYPE,
        fmi2ExitInitializationModeTYPE,
        fmi2TerminateTYPE,
        fmi2ResetTYPE,
        fmi2GetRealTYPE,
        fmi2GetIntegerTYPE,
        fmi2GetBooleanTYPE,
        fmi2GetStringTYPE,
        fmi2SetRealTYPE,
        fmi2SetIntegerTYPE,
        fmi2SetBooleanTYPE,
        fmi2SetStringTYPE,
        fmi2GetFMUstateTYPE,
        fmi2SetFMUstateTYPE,
        fmi2FreeFMUstateTYPE,
        fmi2SerializedFMUstateSizeTYPE,
        fmi2SerializeFMUstateTYPE,
        fmi2DeSerializeFMUstateTYPE,
        fmi2GetDirectionalDerivativeTYPE,
        fmi2EnterEventModeTYPE,
        fmi2EnterContinuousTimeModeTYPE,
        fmi2CompletedIntegratorStepTYPE,
        fmi2SetTimeTYPE,
        fmi2SetContinuousStatesTYPE,
        fmi2GetDerivativesTYPE,
        fmi2GetEventIndicatorsTYPE,
        fmi2GetContinuousStatesTYPE,
        fmi2GetNominalsOfContinuousStatesTYPE,
        fmi2SetRealInputDerivativesTYPE,
        fmi2GetRealOutputDerivativesTYPE,
        fmi2DoStepTYPE,
        fmi2CancelStepTYPE,
        fmi2GetStatusTYPE,
        fmi2GetRealStatusTYPE,
        fmi2GetIntegerStatusTYPE,
        fmi2GetBooleanStatusTYPE,
        fmi2GetStringStatusTYPE,
    );

    /// The same size, alignment and field offsets in both crates.
    macro_rules! same_layout {
        ($struct:ident { $($field:ident),* }) => {{
            assert_eq!(size_of::<super::$struct>(), size_of::<header::$struct>(), stringify!($struct));
            assert_eq!(align_of::<super::$struct>(), align_of::<header::$struct>(), stringify!($struct));
            $( assert_eq!(
                offset_of!(super::$struct, $field),
                offset_of!(header::$struct, $field),
                concat!(stringify!($struct), ".", stringify!($field))
            ); )*
        }};
    }

    #[test]
    fn the_structs_have_the_headers_layout() {
        same_layout!(fmi2CallbackFunctions { logger, allocateMemory, freeMemory, stepFinished, componentEnvironment });
        same_layout!(fmi2EventInfo {
            newDiscreteStatesNeeded,
            terminateSimulation,
            nominalsOfContinuousStatesChanged,
            valuesOfContinuousStatesChanged,
            nextEventTimeDefined,
            nextEventTime
        });
        // The field types, one by one, are the aliases checked above.
        let _: fn(super::fmi2CallbackFunctions) -> header::fmi2CallbackFunctions = |f| header::fmi2CallbackFunctions {
            logger: f.logger,
            allocateMemory: f.allocateMemory,
            freeMemory: f.freeMemory,
            stepFinished: f.stepFinished,
            componentEnvironment: f.componentEnvironment,
        };
    }

    #[test]
    fn the_constants_are_the_headers() {
        assert_eq!(
            [super::fmi2True, super::fmi2False],
            [header::fmi2True as super::fmi2Boolean, header::fmi2False as super::fmi2Boolean]
        );
        assert_eq!(
            [
                super::fmi2Status_fmi2OK,
                super::fmi2Status_fmi2Warning,
                super::fmi2Status_fmi2Discard,
                super::fmi2Status_fmi2Error,
                super::fmi2Status_fmi2Fatal,
                super::fmi2Status_fmi2Pending,
                super::fmi2Type_fmi2ModelExchange,
                super::fmi2Type_fmi2CoSimulation,
                super::fmi2StatusKind_fmi2DoStepStatus,
                super::fmi2StatusKind_fmi2PendingStatus,
                super::fmi2StatusKind_fmi2LastSuccessfulTime,
                super::fmi2StatusKind_fmi2Terminated,
            ],
            [
                header::fmi2Status_fmi2OK,
                header::fmi2Status_fmi2Warning,
                header::fmi2Status_fmi2Discard,
                header::fmi2Status_fmi2Error,
                header::fmi2Status_fmi2Fatal,
                header::fmi2Status_fmi2Pending,
                header::fmi2Type_fmi2ModelExchange,
                header::fmi2Type_fmi2CoSimulation,
                header::fmi2StatusKind_fmi2DoStepStatus,
                header::fmi2StatusKind_fmi2PendingStatus,
                header::fmi2StatusKind_fmi2LastSuccessfulTime,
                header::fmi2StatusKind_fmi2Terminated,
            ]
        );
    }
}
