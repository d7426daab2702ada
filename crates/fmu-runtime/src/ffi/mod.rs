//! The C boundary: the only module of the project with `unsafe` code.
//!
//! [`export_fmi2!`](crate::export_fmi2) expands, in a library's cdylib, into
//! every function of the FMI 2.0 common, Co-Simulation and Model Exchange
//! interfaces, each a one-line shim into a function here. Each of those:
//! 1. turns the `fmi2Component` pointer back into a component (checking
//!    it is one of ours) and finds its block's table of calls, `Calls`,
//! 2. runs inside `catch_unwind` (a panic becomes `fmi2Fatal`, logged),
//! 3. goes through [`dispatch`](crate::component::dispatch) — the state
//!    table's one guard — into the safe [`Model`](crate::instance::Model) methods,
//! 4. maps a typed error to an `fmi2Status` and one logger message, in
//!    `boundary.rs` and nowhere else.
//!
//! `boundary.rs` holds those four steps, the logger and the pointer checks:
//! every `unsafe` primitive, to be audited on its own. The other files are
//! the functions by interface (`common`, `values`, `fmu_state`,
//! `co_simulation`, `model_exchange`) and the `export_fmi2!` macro (`export`).

mod boundary;
mod co_simulation;
mod common;
mod export;
mod fmu_state;
mod model_exchange;
mod values;

#[cfg(test)]
mod tests;

pub(crate) use boundary::bind;
pub use co_simulation::{
    do_step, get_boolean_status, get_integer_status, get_real_status, get_status, get_string_status,
};
pub use common::{
    enter_initialization_mode, exit_initialization_mode, free_instance, get_types_platform, get_version, instantiate,
    reset, set_debug_logging, setup_experiment, terminate, unsupported,
};
pub use fmu_state::{
    deserialize_fmu_state, free_fmu_state, get_fmu_state, serialize_fmu_state, serialized_fmu_state_size, set_fmu_state,
};
pub use model_exchange::{
    completed_integrator_step, enter_continuous_time_mode, enter_event_mode, get_continuous_states, get_derivatives,
    get_event_indicators, get_nominals_of_continuous_states, new_discrete_states, set_continuous_states, set_time,
};
pub use values::{get_boolean, get_integer, get_real, get_string, set_boolean, set_integer, set_real, set_string};
