//! IMPACT Pulsed Power library (IMPACT summary section 8): physics only; the FMI binary is
//! `pulsedpower-fmu`. One file per block; what siblings share is declared once:
//! [`storage`] (a capacitor's energy, the bus current, a discharge, the
//! checks) for every block, [`armor`] (the variables and equations of the two
//! electromagnetic-armor blocks, as variable groups).

#![forbid(unsafe_code)]

pub mod armor;
pub mod em_armor;
pub mod em_armor_dc_charger;
pub mod high_power_microwave;
pub mod pulse_forming_network;
pub mod pulsed_alternator;
pub mod storage;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[
    entry::<pulsed_alternator::PulsedAlternator>(),
    entry::<pulse_forming_network::PulseFormingNetwork>(),
    entry::<high_power_microwave::HighPowerMicrowave>(),
    entry::<em_armor_dc_charger::EmArmorDcCharger>(),
    entry::<em_armor::EmArmor>(),
];
