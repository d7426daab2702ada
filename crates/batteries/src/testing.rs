//! Test helpers of the battery blocks: the runtime's by-name harness, the
//! library's own resources folder, the shipped cell data as each block
//! reads it, the default string size, the shipped cell file with one
//! table changed, and a NaN input's refusal.

use std::path::{Path, PathBuf};

use fmu_runtime::{Block, Model};

use crate::cell;
use crate::cell_file::{self, CellData, Resistances};

pub use fmu_runtime::testing::{Harness, Value, WarningCount, temp_file};

/// The library's `resources/`, for tests that read a data file directly.
pub const RESOURCES_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

/// The default string size, cellsSeries x cellsParallel, as reals.
pub const NS: f64 = cell::CELLS_SERIES as f64;
pub const NP: f64 = cell::CELLS_PARALLEL as f64;

impl<R: Resistances> CellData<R> {
    /// The shipped cell file's tables, as a block with resistances `R` reads them.
    pub fn shipped() -> Self {
        Self::load_path(&Path::new(RESOURCES_DIR).join(cell_file::DEFAULT_CELL_FILE)).unwrap()
    }
}

/// The shipped cell file with one table's text replaced, as a temporary file.
pub fn shipped_with(name: &str, from: &str, to: &str) -> PathBuf {
    let text = cell_file::CELL_RESOURCE.contents;
    assert!(text.contains(from), "the shipped file has no {from:?}");
    temp_file(name, &text.replacen(from, to, 1))
}

/// What fmi2SetReal says to a NaN for the Real input `name` of a fresh
/// block `B` at its defaults.
pub fn nan_input_error<B: Block>(name: &str) -> String {
    let mut b = Harness::<B>::init_with(&[]);
    b.instance.set_real(&[Harness::<B>::vr(name)], &[f64::NAN]).unwrap_err().to_string()
}

/// Drives two pulse batteries through the same current profile, `(current,
/// steps of 0.1 s)` legs, and asserts that their terminal quantities are
/// equal at every step: for the blocks that reduce to a sibling.
pub fn assert_same_under_profile<A: Block, B: Block>(a: &mut Harness<A>, b: &mut Harness<B>, profile: &[(f64, usize)]) {
    for &(i, n) in profile {
        a.set("bus.current", i);
        b.set("bus.current", i);
        for _ in 0..n {
            a.run(0.1, 0.1);
            b.run(0.1, 0.1);
            for name in ["bus.voltage", "soc", "rc.voltage", "power.loss", "energy.stored"] {
                assert_eq!(a.get(name), b.get(name), "{name}");
            }
        }
    }
}
