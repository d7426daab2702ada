//! Test helpers of the control blocks: the runtime's by-name harness.

pub use fmu_runtime::testing::{Harness, assert_close};
