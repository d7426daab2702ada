//! IMPACT Pulsed Power library (seed section 8): physics only; the FMI binary is
//! `pulsedpower-fmu`. One file per block; what siblings share is declared once
//! (variable groups and shared modules).

use fmu_runtime::BlockEntry;

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[];
