//! The FMI 2.0 Co-Simulation and Model Exchange runtime of IMPACT-FMU.
//!
//! A block is written against [`block::Block`] and [`block_variables!`];
//! a library lists its blocks in a `BLOCKS` table of [`component::BlockEntry`];
//! a library's cdylib exports them with one [`export_fmi2!`] call. See
//! ARCHITECTURE.md at the top of the repository for one `fmi2DoStep` followed
//! through these modules.
//!
//! Only the `ffi` module holds `unsafe` code. Its primitives (the component
//! and its header check, the pointer checks, the logger call) are in
//! `ffi/boundary.rs`, and those of the FMU state box in `ffi/fmu_state.rs`;
//! the other files only call them. README.md maps the crate's files.

#![deny(unsafe_op_in_unsafe_fn)]

pub mod block;
pub mod component;
pub mod error;
pub mod ffi;
pub mod fmi2;
pub mod instance;
pub mod integrator;
pub mod limits;
pub mod model_info;
pub mod snapshot;
pub mod state_machine;
pub mod table;
pub mod testing;
pub mod units;
pub mod variables;

pub use block::{Block, DefaultExperiment, Documentation, Equation, Log, NoLog, Resource, Resources};
pub use component::{BlockEntry, entry};
pub use error::{BlockError, ErrorKind, FmiError};
pub use instance::{EventInfo, Instance, Model};
pub use model_info::{ModelInfo, describe};
pub use state_machine::Interface;
pub use table::{Table1D, Table2D};
pub use variables::Variables;

/// Re-exported for the [`export_fmi2!`] macro's expansion.
#[doc(hidden)]
pub use fmi2 as __fmi2;
