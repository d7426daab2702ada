//! The FMI 2.0 state machines of Co-Simulation (standard section 4.2.4) and
//! Model Exchange (section 3.2.3) as one table: for every function, the set
//! of states in which it may be called, and the interfaces it belongs to.
//! One guard, [`check`], consults it at the top of every exported function.
//! The layout follows the masks of the Modelica Association's Reference-FMUs
//! (`src/fmi2Functions.c` of their 0.0.x releases), with the rule of this
//! project that after `fmi2Error` only the getters, reset and free remain,
//! and after `fmi2Fatal` only free.
//!
//! The two interfaces share Instantiated, InitializationMode, Terminated,
//! Error and Fatal; StepComplete and StepFailed are Co-Simulation's, EventMode
//! and ContinuousTimeMode Model Exchange's. A function of one interface
//! called on an instance of the other is refused by the same guard
//! ([`FmiFunction::interfaces`]), whatever the state.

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
    // Model Exchange only; numbered after the others, so that a serialized
    // state of an earlier build still reads back.
    EventMode = 7,
    ContinuousTimeMode = 8,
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
            ModelState::EventMode => "EventMode",
            ModelState::ContinuousTimeMode => "ContinuousTimeMode",
        }
    }

    const fn bit(self) -> u16 {
        1 << self as u8
    }

    /// Whether an instance of `interface` can be in this state.
    pub const fn belongs_to(self, interface: Interface) -> bool {
        match self {
            ModelState::StepComplete | ModelState::StepFailed => matches!(interface, Interface::CoSimulation),
            ModelState::EventMode | ModelState::ContinuousTimeMode => {
                matches!(interface, Interface::ModelExchange)
            }
            _ => true,
        }
    }
}

/// The interface an instance was instantiated for (`fmuType` of
/// fmi2Instantiate): the same binary serves both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Interface {
    ModelExchange = 0,
    CoSimulation = 1,
}

impl Interface {
    /// The `fmi2Type` name, for messages.
    pub const fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "fmi2ModelExchange",
            Interface::CoSimulation => "fmi2CoSimulation",
        }
    }

    const fn bit(self) -> u8 {
        1 << self as u8
    }
}

const ME: u8 = Interface::ModelExchange.bit();
const CS: u8 = Interface::CoSimulation.bit();

/// Every function of the FMI 2.0 common, Co-Simulation and Model Exchange
/// interfaces that takes an instance.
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
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

const I: u16 = ModelState::Instantiated.bit();
const IM: u16 = ModelState::InitializationMode.bit();
const SC: u16 = ModelState::StepComplete.bit();
const SF: u16 = ModelState::StepFailed.bit();
const T: u16 = ModelState::Terminated.bit();
const E: u16 = ModelState::Error.bit();
const F: u16 = ModelState::Fatal.bit();
const EM: u16 = ModelState::EventMode.bit();
const CT: u16 = ModelState::ContinuousTimeMode.bit();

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
            FmiFunction::EnterEventMode => "fmi2EnterEventMode",
            FmiFunction::NewDiscreteStates => "fmi2NewDiscreteStates",
            FmiFunction::EnterContinuousTimeMode => "fmi2EnterContinuousTimeMode",
            FmiFunction::CompletedIntegratorStep => "fmi2CompletedIntegratorStep",
            FmiFunction::SetTime => "fmi2SetTime",
            FmiFunction::SetContinuousStates => "fmi2SetContinuousStates",
            FmiFunction::GetDerivatives => "fmi2GetDerivatives",
            FmiFunction::GetEventIndicators => "fmi2GetEventIndicators",
            FmiFunction::GetContinuousStates => "fmi2GetContinuousStates",
            FmiFunction::GetNominalsOfContinuousStates => "fmi2GetNominalsOfContinuousStates",
        }
    }

    /// The interfaces this function belongs to (FMI 2.0 sections 2.1, 3.2
    /// and 4.2): the common ones to both.
    pub const fn interfaces(self) -> u8 {
        use FmiFunction::*;
        match self {
            SetRealInputDerivatives
            | GetRealOutputDerivatives
            | DoStep
            | CancelStep
            | GetStatus
            | GetRealStatus
            | GetIntegerStatus
            | GetBooleanStatus
            | GetStringStatus => CS,
            EnterEventMode
            | NewDiscreteStates
            | EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates => ME,
            _ => CS | ME,
        }
    }

    /// THE table: the states in which this function may be called.
    /// (EM and CT only ever hold for a Model Exchange instance, SC and SF
    /// for a Co-Simulation one.)
    pub const fn allowed_in(self) -> u16 {
        use FmiFunction::*;
        match self {
            FreeInstance => I | IM | SC | SF | EM | CT | T | E | F,
            SetDebugLogging => I | IM | SC | SF | EM | CT | T,
            SetupExperiment => I,
            EnterInitializationMode => I,
            ExitInitializationMode => IM,
            Terminate => SC | SF | EM | CT,
            Reset => I | IM | SC | SF | EM | CT | T | E,
            GetReal | GetInteger | GetBoolean | GetString => IM | SC | SF | EM | CT | T | E,
            // Section 3.2.3 lets only continuous-time Real inputs change in
            // Continuous-Time Mode; the discrete setters are accepted there
            // too, because fmpy's CVode root function sets every input,
            // discrete ones included, at each evaluation, and past an input
            // event before it enters Event Mode: refusing them would make
            // fmpy's Model Exchange runs with Boolean inputs fail.
            SetReal | SetInteger | SetBoolean | SetString => I | IM | SC | EM | CT,
            GetFMUstate | SerializedFMUstateSize | SerializeFMUstate => I | IM | SC | SF | EM | CT | T,
            SetFMUstate | DeSerializeFMUstate => I | IM | SC | SF | EM | CT | T,
            // Freeing a saved state releases memory; it stays possible after an error.
            FreeFMUstate => I | IM | SC | SF | EM | CT | T | E,
            // Unsupported capabilities (no directional derivatives, no input
            // interpolation, no asynchronous steps): legal to call, answered
            // with fmi2Error and the reason after the guard.
            GetDirectionalDerivative => IM | SC | SF | EM | CT | T,
            SetRealInputDerivatives | GetRealOutputDerivatives | CancelStep => IM | SC | SF | T,
            DoStep => SC,
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => SC | SF | T | E,
            // Model Exchange (section 3.2.3).
            EnterEventMode => EM | CT,
            NewDiscreteStates | EnterContinuousTimeMode => EM,
            CompletedIntegratorStep | SetContinuousStates => CT,
            SetTime => EM | CT,
            GetDerivatives => EM | CT | T | E,
            GetEventIndicators | GetContinuousStates => IM | EM | CT | T | E,
            GetNominalsOfContinuousStates => I | EM | CT | T | E,
        }
    }
}

/// The one guard: is `function` legal for an instance of `interface` in `state`?
#[inline]
pub fn check(function: FmiFunction, state: ModelState, interface: Interface) -> Result<(), FmiError> {
    if function.allowed_in() & state.bit() != 0 && function.interfaces() & interface.bit() != 0 {
        Ok(())
    } else {
        Err(illegal_call(function, state, interface))
    }
}

#[cold]
#[inline(never)]
fn illegal_call(function: FmiFunction, state: ModelState, interface: Interface) -> FmiError {
    if function.interfaces() & interface.bit() == 0 {
        ErrorKind::WrongInterface { interface }.into()
    } else {
        ErrorKind::IllegalCall { state }.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL_STATES: [ModelState; 9] = [
        ModelState::Instantiated,
        ModelState::InitializationMode,
        ModelState::StepComplete,
        ModelState::StepFailed,
        ModelState::EventMode,
        ModelState::ContinuousTimeMode,
        ModelState::Terminated,
        ModelState::Error,
        ModelState::Fatal,
    ];
    const BOTH: [Interface; 2] = [Interface::CoSimulation, Interface::ModelExchange];

    #[test]
    fn after_fatal_only_free_is_allowed() {
        for interface in BOTH {
            for f in all_functions() {
                let ok = check(f, ModelState::Fatal, interface).is_ok();
                assert_eq!(ok, f == FmiFunction::FreeInstance, "{}", f.name());
            }
        }
    }

    #[test]
    fn after_error_only_getters_reset_and_free() {
        use FmiFunction::*;
        let common = [FreeInstance, Reset, GetReal, GetInteger, GetBoolean, GetString, FreeFMUstate];
        let co_simulation = [GetStatus, GetRealStatus, GetIntegerStatus, GetBooleanStatus, GetStringStatus];
        let model_exchange = [GetDerivatives, GetEventIndicators, GetContinuousStates, GetNominalsOfContinuousStates];
        for f in all_functions() {
            let cs = common.contains(&f) || co_simulation.contains(&f);
            let me = common.contains(&f) || model_exchange.contains(&f);
            assert_eq!(check(f, ModelState::Error, Interface::CoSimulation).is_ok(), cs, "{}", f.name());
            assert_eq!(check(f, ModelState::Error, Interface::ModelExchange).is_ok(), me, "{}", f.name());
        }
    }

    #[test]
    fn do_step_only_when_step_complete() {
        for s in ALL_STATES {
            assert_eq!(check(FmiFunction::DoStep, s, Interface::CoSimulation).is_ok(), s == ModelState::StepComplete);
        }
    }

    #[test]
    fn each_interface_s_functions_are_refused_on_the_other_in_every_state() {
        for f in all_functions() {
            for interface in BOTH {
                if f.interfaces() & interface.bit() == 0 {
                    for s in ALL_STATES {
                        let e = check(f, s, interface).unwrap_err();
                        assert!(matches!(e.kind(), ErrorKind::WrongInterface { .. }), "{}", f.name());
                    }
                }
            }
        }
    }

    #[test]
    fn the_model_exchange_cycle_is_allowed_and_nothing_else_out_of_order() {
        use FmiFunction::*;
        let me = Interface::ModelExchange;
        for f in [NewDiscreteStates, EnterContinuousTimeMode, SetTime, GetDerivatives, EnterEventMode] {
            assert!(check(f, ModelState::EventMode, me).is_ok(), "{}", f.name());
        }
        for f in [SetTime, SetContinuousStates, GetDerivatives, GetEventIndicators, CompletedIntegratorStep] {
            assert!(check(f, ModelState::ContinuousTimeMode, me).is_ok(), "{}", f.name());
        }
        assert!(check(NewDiscreteStates, ModelState::ContinuousTimeMode, me).is_err());
        assert!(check(SetContinuousStates, ModelState::EventMode, me).is_err());
        assert!(check(CompletedIntegratorStep, ModelState::EventMode, me).is_err());
        assert!(check(GetDerivatives, ModelState::Instantiated, me).is_err());
    }

    #[test]
    fn illegal_call_message_names_function_and_state() {
        let e = check(FmiFunction::DoStep, ModelState::Instantiated, Interface::CoSimulation).unwrap_err();
        assert_eq!(format!("{}: {e}", FmiFunction::DoStep.name()), "fmi2DoStep: illegal call in state Instantiated");
        let e = check(FmiFunction::DoStep, ModelState::Instantiated, Interface::ModelExchange).unwrap_err();
        assert_eq!(
            format!("{}: {e}", FmiFunction::DoStep.name()),
            "fmi2DoStep: not a function of this instance's interface (it was instantiated as fmi2ModelExchange)"
        );
    }

    #[test]
    fn set_fixed_parameters_and_inputs_before_stepping_only_through_set() {
        for s in [ModelState::StepFailed, ModelState::Terminated, ModelState::Error, ModelState::Fatal] {
            assert!(check(FmiFunction::SetReal, s, Interface::CoSimulation).is_err(), "{}", s.name());
        }
    }

    pub(crate) fn all_functions() -> Vec<FmiFunction> {
        use FmiFunction::*;
        vec![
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
            EnterEventMode,
            NewDiscreteStates,
            EnterContinuousTimeMode,
            CompletedIntegratorStep,
            SetTime,
            SetContinuousStates,
            GetDerivatives,
            GetEventIndicators,
            GetContinuousStates,
            GetNominalsOfContinuousStates,
        ]
    }
}
