//! Test helpers of the machines blocks: the runtime's by-name harness.

pub use fmu_runtime::testing::{Harness, Value};
