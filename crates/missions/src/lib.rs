//! IMPACT Missions library (IMPACT summary section 9): physics only; the FMI binary is
//! `missions-fmu`. One file per block; what siblings share is declared once
//! (variable groups and shared modules).
//!
//! - [`terrain`]: grade and rolling resistance from a map over x and y;
//! - [`pulsed_weapon`]: the shot sequence of a pulsed weapon, started by a trigger;
//! - [`mission_mobility`]: the reference speed of each leg of a mission file
//!   (format: `docs/mission-format.md`), and the weapon trigger at the start
//!   of each leg that carries a weapon event.

#![forbid(unsafe_code)]

pub mod mission_mobility;
pub mod pulsed_weapon;
pub mod terrain;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[
    entry::<terrain::Terrain>(),
    entry::<pulsed_weapon::PulsedWeapon>(),
    entry::<mission_mobility::MissionMobility>(),
];
