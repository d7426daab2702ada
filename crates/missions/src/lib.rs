//! IMPACT Missions library (seed section 9): physics only; the FMI binary is
//! `missions-fmu`. One file per block; what siblings share is declared once
//! (variable groups and shared modules).

use fmu_runtime::BlockEntry;

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[];
