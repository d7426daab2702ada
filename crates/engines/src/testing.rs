//! Test helpers of the engine blocks: the runtime's by-name harness, and
//! the one call the engine tests add to it.

use fmu_runtime::Block;
pub use fmu_runtime::testing::{Harness, Value, WarningCount, temp_file};

/// The error that leaving initialization mode gives with this map file.
pub fn init_map_err<B: Block>(file: &str) -> String {
    Harness::<B>::init_err_with(&[("mapFile", Value::String(file))])
}
