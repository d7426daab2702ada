//! Test helpers of the pulsed-power blocks: the runtime's by-name harness.

pub use fmu_runtime::testing::{Harness, assert_close};
