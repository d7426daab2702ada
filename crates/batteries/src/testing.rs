//! Test helpers of the battery blocks: the runtime's by-name harness, the
//! library's own resources folder, and the shipped cell file with one table
//! changed.

use std::path::PathBuf;

pub use fmu_runtime::testing::{Harness, Value, WarningCount, temp_file};

/// The library's `resources/`, for tests that read a data file directly.
pub const RESOURCES_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

/// The shipped cell file with one table's text replaced, as a temporary file.
pub fn shipped_with(name: &str, from: &str, to: &str) -> PathBuf {
    let text = crate::cell::CELL_RESOURCE.contents;
    assert!(text.contains(from), "the shipped file has no {from:?}");
    temp_file(name, &text.replacen(from, to, 1))
}
