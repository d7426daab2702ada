//! The FMI 2.0 Co-Simulation state machine (standard section 4.2.4) as one
//! table: for every function, the set of states in which it may be called.
//! One guard, [`check`], consults it at the top of every exported function.
//! The layout follows the masks of the Modelica Association's Reference-FMUs
//! (`src/fmi2Functions.c`), with the rule of this project that after
//! `fmi2Error` only the getters, reset and free remain, and after
//! `fmi2Fatal` only free.

use crate::error::{ErrorKind, FmiError};

/// The states of one instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[repr(u8)]
pub enum ModelState {
    Instantiated = 0,
    InitializationMode = 1,
    StepComplete = 2,
    StepFailed = 3,
    Terminated = 4,
    Error = 5,
    Fatal = 6,
}

impl ModelState {
    pub const fn name(self) -> &'static str {
        match self {
            ModelState::Instantiated => "Instantiated",
            ModelState::InitializationMode => "InitializationMode",
            ModelState::StepComplete => "StepComplete",
            ModelState::StepFailed => "StepFailed",
            ModelState::Terminated => "Terminated",
            ModelState::Error => "Error",
            ModelState::Fatal => "Fatal",
        }
    }

    const fn bit(self) -> u8 {
        1 << self as u8
    }
}

/// Every function of the FMI 2.0 common and Co-Simulation interfaces that
/// takes an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiFunction {
    FreeInstance,
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
}

const I: u8 = ModelState::Instantiated.bit();
const IM: u8 = ModelState::InitializationMode.bit();
const SC: u8 = ModelState::StepComplete.bit();
const SF: u8 = ModelState::StepFailed.bit();
const T: u8 = ModelState::Terminated.bit();
const E: u8 = ModelState::Error.bit();
const F: u8 = ModelState::Fatal.bit();

impl FmiFunction {
    pub const fn name(self) -> &'static str {
        match self {
            FmiFunction::FreeInstance => "fmi2FreeInstance",
            FmiFunction::SetDebugLogging => "fmi2SetDebugLogging",
            FmiFunction::SetupExperiment => "fmi2SetupExperiment",
            FmiFunction::EnterInitializationMode => "fmi2EnterInitializationMode",
            FmiFunction::ExitInitializationMode => "fmi2ExitInitializationMode",
            FmiFunction::Terminate => "fmi2Terminate",
            FmiFunction::Reset => "fmi2Reset",
            FmiFunction::GetReal => "fmi2GetReal",
            FmiFunction::GetInteger => "fmi2GetInteger",
            FmiFunction::GetBoolean => "fmi2GetBoolean",
            FmiFunction::GetString => "fmi2GetString",
            FmiFunction::SetReal => "fmi2SetReal",
            FmiFunction::SetInteger => "fmi2SetInteger",
            FmiFunction::SetBoolean => "fmi2SetBoolean",
            FmiFunction::SetString => "fmi2SetString",
            FmiFunction::GetFMUstate => "fmi2GetFMUstate",
            FmiFunction::SetFMUstate => "fmi2SetFMUstate",
            FmiFunction::FreeFMUstate => "fmi2FreeFMUstate",
            FmiFunction::SerializedFMUstateSize => "fmi2SerializedFMUstateSize",
            FmiFunction::SerializeFMUstate => "fmi2SerializeFMUstate",
            FmiFunction::DeSerializeFMUstate => "fmi2DeSerializeFMUstate",
            FmiFunction::GetDirectionalDerivative => "fmi2GetDirectionalDerivative",
            FmiFunction::SetRealInputDerivatives => "fmi2SetRealInputDerivatives",
            FmiFunction::GetRealOutputDerivatives => "fmi2GetRealOutputDerivatives",
            FmiFunction::DoStep => "fmi2DoStep",
            FmiFunction::CancelStep => "fmi2CancelStep",
            FmiFunction::GetStatus => "fmi2GetStatus",
            FmiFunction::GetRealStatus => "fmi2GetRealStatus",
            FmiFunction::GetIntegerStatus => "fmi2GetIntegerStatus",
            FmiFunction::GetBooleanStatus => "fmi2GetBooleanStatus",
            FmiFunction::GetStringStatus => "fmi2GetStringStatus",
        }
    }

    /// THE table: the states in which this function may be called.
    pub const fn allowed_in(self) -> u8 {
        use FmiFunction::*;
        match self {
            FreeInstance => I | IM | SC | SF | T | E | F,
            SetDebugLogging => I | IM | SC | SF | T,
            SetupExperiment => I,
            EnterInitializationMode => I,
            ExitInitializationMode => IM,
            Terminate => SC | SF,
            Reset => I | IM | SC | SF | T | E,
            GetReal | GetInteger | GetBoolean | GetString => IM | SC | SF | T | E,
            SetReal | SetInteger | SetBoolean | SetString => I | IM | SC,
            GetFMUstate | SerializedFMUstateSize | SerializeFMUstate => I | IM | SC | SF | T,
            SetFMUstate | DeSerializeFMUstate => I | IM | SC | SF | T,
            // Freeing a saved state releases memory; it stays possible after an error.
            FreeFMUstate => I | IM | SC | SF | T | E,
            // Unsupported capabilities (no directional derivatives, no input
            // interpolation, no asynchronous steps): legal to call, answered
            // with fmi2Error and the reason after the guard.
            GetDirectionalDerivative | SetRealInputDerivatives | GetRealOutputDerivatives
            | CancelStep => IM | SC | SF | T,
            DoStep => SC,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                SC | SF | T | E
            }
        }
    }
}

/// The one guard: is `function` legal in `state`?
#[inline]
pub fn check(function: FmiFunction, state: ModelState) -> Result<(), FmiError> {
    if function.allowed_in() & state.bit() != 0 {
        Ok(())
    } else {
        Err(illegal_call(state))
    }
}

#[cold]
#[inline(never)]
fn illegal_call(state: ModelState) -> FmiError {
    ErrorKind::IllegalCall { state }.into()
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL_STATES: [ModelState; 7] = [
        ModelState::Instantiated,
        ModelState::InitializationMode,
        ModelState::StepComplete,
        ModelState::StepFailed,
        ModelState::Terminated,
        ModelState::Error,
        ModelState::Fatal,
    ];

    #[test]
    fn after_fatal_only_free_is_allowed() {
        for f in all_functions() {
            let ok = check(f, ModelState::Fatal).is_ok();
            assert_eq!(ok, f == FmiFunction::FreeInstance, "{}", f.name());
        }
    }

    #[test]
    fn after_error_only_getters_reset_and_free() {
        use FmiFunction::*;
        let allowed = [
            FreeInstance, Reset, GetReal, GetInteger, GetBoolean, GetString, FreeFMUstate,
            GetStatus, GetRealStatus, GetIntegerStatus, GetBooleanStatus, GetStringStatus,
        ];
        for f in all_functions() {
            assert_eq!(check(f, ModelState::Error).is_ok(), allowed.contains(&f), "{}", f.name());
        }
    }

    #[test]
    fn do_step_only_when_step_complete() {
        for s in ALL_STATES {
            assert_eq!(check(FmiFunction::DoStep, s).is_ok(), s == ModelState::StepComplete);
        }
    }

    #[test]
    fn illegal_call_message_names_function_and_state() {
        let e = check(FmiFunction::DoStep, ModelState::Instantiated).unwrap_err();
        assert_eq!(
            format!("{}: {e}", FmiFunction::DoStep.name()),
            "fmi2DoStep: illegal call in state Instantiated"
        );
    }

    #[test]
    fn set_fixed_parameters_and_inputs_before_stepping_only_through_set() {
        for s in [ModelState::StepFailed, ModelState::Terminated, ModelState::Error, ModelState::Fatal] {
            assert!(check(FmiFunction::SetReal, s).is_err(), "{}", s.name());
        }
    }

    pub(crate) fn all_functions() -> Vec<FmiFunction> {
        use FmiFunction::*;
        vec![
            FreeInstance, SetDebugLogging, SetupExperiment, EnterInitializationMode,
            ExitInitializationMode, Terminate, Reset, GetReal, GetInteger, GetBoolean, GetString,
            SetReal, SetInteger, SetBoolean, SetString, GetFMUstate, SetFMUstate, FreeFMUstate,
            SerializedFMUstateSize, SerializeFMUstate, DeSerializeFMUstate,
            GetDirectionalDerivative, SetRealInputDerivatives, GetRealOutputDerivatives, DoStep,
            CancelStep, GetStatus, GetRealStatus, GetIntegerStatus, GetBooleanStatus,
            GetStringStatus,
        ]
    }
}
