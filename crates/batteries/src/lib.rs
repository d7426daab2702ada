//! IMPACT Batteries library (IMPACT summary section 4): Battery, BatteryThermalR,
//! PulseBattery, PulseBatteryChargeR, PulseBatteryLimits (physics only; the
//! FMI binary is `batteries-fmu`). The physics they share is written once,
//! in [`cell`] (V0 and the stored energy, string scaling, SOC, empty/full)
//! and [`circuit`] (the circuits of the IMPACT summary's figures 10 to 12, the
//! current limits); the unit data file they all read, in [`cell_file`]; the
//! documentation they share, in [`documentation`]. The variables they share
//! are declared once, as groups, in [`cell`] (every battery), [`rint`]
//! (figure 10: Battery, BatteryThermalR) and [`pulse`] (figures 11 and 12:
//! the pulse batteries), with the equations over each group's own fields;
//! what else a group's equations need (the unit resistance, the string with
//! or without the charge resistor, the inputs) the block hands them as
//! arguments, in its own file, where its `impl Block` shows every method it
//! provides.

#![forbid(unsafe_code)]

pub mod battery;
pub mod battery_thermal_r;
pub mod cell;
pub mod cell_file;
pub mod circuit;
pub mod documentation;
pub mod pulse;
pub mod pulse_battery;
pub mod pulse_battery_charge_r;
pub mod pulse_battery_limits;
pub mod rint;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[
    entry::<battery::Battery>(),
    entry::<battery_thermal_r::BatteryThermalR>(),
    entry::<pulse_battery::PulseBattery>(),
    entry::<pulse_battery_charge_r::PulseBatteryChargeR>(),
    entry::<pulse_battery_limits::PulseBatteryLimits>(),
];
