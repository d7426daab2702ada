//! IMPACT Batteries library: Battery, BatteryThermalR, PulseBattery, PulseBatteryChargeR, PulseBatteryLimits (physics only).

use fmu_runtime::BlockEntry;

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] = &[];
