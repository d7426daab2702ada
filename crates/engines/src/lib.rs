//! IMPACT Engines library (IMPACT summary section 2): scalable engines with speed
//! output and with speed input. Physics only; the FMI binary is `engines-fmu`.

#![forbid(unsafe_code)]

pub mod engine;
pub mod engine_speed_in;
pub mod engine_speed_out;
pub mod map;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] =
    &[entry::<engine_speed_out::EngineSpeedOut>(), entry::<engine_speed_in::EngineSpeedIn>()];
