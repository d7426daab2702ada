//! IMPACT-FMU controls library: the blocks the demonstration vehicle's
//! sample control system needs between the IMPACT blocks, each an FMU like
//! any other. Control laws and bookkeeping only; the FMI binary is
//! `controls-fmu`.
//!
//! - [`dc_bus_junction`]: Kirchhoff's current law at a DC bus node, so that
//!   the one `bus.current` input of the voltage-holding block (Battery,
//!   FilterCapacitor) takes the currents of up to eight loads;
//! - [`pi`]: the PI controller with conditional-integration anti-windup,
//!   advanced exactly over a communication step with its error held;
//! - [`hybrid_controller`]: the sample control system of the series-hybrid
//!   tracked vehicle (speed-following driver, charge-sustaining energy
//!   manager, PFN charging ahead of the weapon events; one module each).

#![forbid(unsafe_code)]

pub mod dc_bus_junction;
pub mod hybrid_controller;
pub mod pi;

#[cfg(test)]
mod testing;

use fmu_runtime::{BlockEntry, entry};

/// Every block of the library, one line each.
pub const BLOCKS: &[BlockEntry] =
    &[entry::<hybrid_controller::HybridController>(), entry::<dc_bus_junction::DcBusJunction>()];
