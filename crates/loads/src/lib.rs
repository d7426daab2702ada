//! IMPACT Loads and Couplings library: mechanical loads and couplings, later the electrical ones (physics only).

use fmu_runtime::BlockEntry;

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[];
