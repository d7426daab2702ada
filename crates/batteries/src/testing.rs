//! Test helpers of the battery blocks: the runtime's by-name harness, the
//! library's own resources folder, the shipped cell data as each block
//! reads it, the default string size, and the shipped cell file with one
//! table changed.

use std::path::{Path, PathBuf};

use crate::cell::{self, CellData, Resistances};

pub use fmu_runtime::testing::{Harness, Value, WarningCount, temp_file};

/// The library's `resources/`, for tests that read a data file directly.
pub const RESOURCES_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

/// The default string size, cellsSeries x cellsParallel, as reals.
pub const NS: f64 = cell::CELLS_SERIES as f64;
pub const NP: f64 = cell::CELLS_PARALLEL as f64;

impl<R: Resistances> CellData<R> {
    /// The shipped cell file's tables, as a block with resistances `R` reads them.
    pub fn shipped() -> Self {
        Self::load_path(&Path::new(RESOURCES_DIR).join(cell::DEFAULT_CELL_FILE)).unwrap()
    }
}

/// The shipped cell file with one table's text replaced, as a temporary file.
pub fn shipped_with(name: &str, from: &str, to: &str) -> PathBuf {
    let text = cell::CELL_RESOURCE.contents;
    assert!(text.contains(from), "the shipped file has no {from:?}");
    temp_file(name, &text.replacen(from, to, 1))
}
