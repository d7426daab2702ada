//! Test helpers of the thermal blocks: the runtime's by-name harness.

pub use fmu_runtime::testing::{Harness, Value, WarningCount, assert_close, temp_file};
