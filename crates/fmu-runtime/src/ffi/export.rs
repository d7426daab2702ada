//! `export_fmi2!`: the library cdylib's exported C symbols, one shim a
//! function of the FMI 2.0 common, Co-Simulation and Model Exchange
//! interfaces, each checked against the standard's typedef.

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
