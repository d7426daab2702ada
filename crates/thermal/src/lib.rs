//! IMPACT Thermal library (IMPACT summary section 6): physics only; the FMI binary is
//! `thermal-fmu`. One file per block; what siblings share is declared once
//! (variable groups and shared modules).
//!
//! - [`radiator`]: cross-flow liquid-to-air heat exchanger (epsilon-NTU);
//! - [`solid_liquid_hx`]: a lumped solid cooled by a forced liquid, scaled
//!   from a calibration point;
//! - [`insulated_sump`]: a perfectly mixed control volume fed by two loops.

#![forbid(unsafe_code)]

pub mod insulated_sump;
pub mod radiator;
pub mod solid_liquid_hx;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[
    entry::<radiator::Radiator>(),
    entry::<solid_liquid_hx::SolidLiquidHx>(),
    entry::<insulated_sump::InsulatedSump>(),
];
