//! What every pulsed-power block shares: the energy of a linear capacitor,
//! the power a block draws from a DC bus and the current that is, the
//! energy left after a discharge, and the parameter checks.
//!
//! Sources: the energy stored in a linear capacitor W = C v^2 / 2 and its
//! charge law C dv/dt = i (W. Hayt, J. Kemmerly, S. Durbin, "Engineering
//! Circuit Analysis", 8th ed., McGraw-Hill 2012, section 7.1); the power a
//! two-terminal load takes from a DC source P = V I (ibid., section 1.3);
//! conservation of energy across a lossy converter, the efficiency applied in
//! the direction the power flows (IMPACT summary section 7, `loads::electrical::converter`);
//! the kinetic energy of a rotor E = J w^2 / 2 (`loads::mechanical::rotor`).

use fmu_runtime::{BlockError, Equation};

/// Relative tolerance under which a stored energy counts as reached (full,
/// at its limit) or as exactly used up: the rounding of E = C v^2 / 2 and of
/// sums of step energies, the same tolerance as the flywheel's reset
/// (`loads::mechanical::rotor::ENERGY_TOLERANCE`).
pub const ENERGY_TOLERANCE: f64 = loads::mechanical::rotor::ENERGY_TOLERANCE;

/// The largest `h * |lambda|` of an internal RK4 step (`loads::mechanical`,
/// from Hairer & Wanner's stability region of the classical RK4).
pub const RK4_STABILITY_LIMIT: f64 = loads::mechanical::RK4_STABILITY_LIMIT;

/// W = C v^2 / 2 (Hayt, Kemmerly, Durbin, section 7.1).
#[inline]
pub fn capacitor_energy_j(capacitance_f: f64, voltage_v: f64) -> f64 {
    0.5 * capacitance_f * voltage_v * voltage_v
}

/// |v| = sqrt(2 W / C), the inverse of [`capacitor_energy_j`]; a negative
/// energy (an integrator stage overshooting 0) is an empty capacitor.
#[inline]
pub fn capacitor_voltage_v(capacitance_f: f64, energy_j: f64) -> f64 {
    (2.0 * energy_j.max(0.0) / capacitance_f).sqrt()
}

/// The current drawn from the bus for the power `power_w`: I = P / V. A bus
/// without voltage carries no current (the step refuses to draw power from
/// it, [`check_bus_voltage`]).
#[inline]
pub fn bus_current_a(power_w: f64, bus_voltage_v: f64) -> f64 {
    if bus_voltage_v > 0.0 { power_w / bus_voltage_v } else { 0.0 }
}

/// A block that is about to draw power from its bus needs a bus voltage
/// above 0 to say which current that is (I = P / V); inputs are finite
/// (the runtime refuses NaN), so a plain comparison decides.
#[inline]
pub fn check_bus_voltage(drawing: bool, bus_voltage_v: f64) -> Result<(), BlockError> {
    if drawing && bus_voltage_v <= 0.0 {
        return Err(bus_voltage_error(bus_voltage_v));
    }
    Ok(())
}

#[cold]
fn bus_voltage_error(bus_voltage_v: f64) -> BlockError {
    BlockError::Physics {
        variable: "bus.voltage",
        value: bus_voltage_v,
        reason: "must be > 0 while the block charges from the bus (bus.current = power / bus.voltage)",
    }
}

/// The energy left after a discharge of `requested_j` out of `stored_j`:
/// E' = E - dE. A request for more than is stored (beyond the rounding
/// tolerance) or for a negative energy is an error naming `variable`,
/// never a negative energy.
#[inline]
pub fn energy_after_discharge_j(variable: &'static str, stored_j: f64, requested_j: f64) -> Result<f64, BlockError> {
    if requested_j < 0.0 {
        return Err(BlockError::Physics {
            variable,
            value: requested_j,
            reason: "must be >= 0 (a discharge takes energy out; the charger puts it in)",
        });
    }
    let left_j = stored_j - requested_j;
    if left_j < 0.0 {
        if left_j >= -ENERGY_TOLERANCE * stored_j.max(requested_j) {
            return Ok(0.0);
        }
        return Err(BlockError::Physics {
            variable,
            value: requested_j,
            reason: "asks for more energy than is stored (the \"energy\" output); the stored energy cannot \
                     become negative",
        });
    }
    Ok(left_j)
}

/// A parameter that must be > 0.
pub fn check_positive(name: &'static str, value: f64, reason: &'static str) -> Result<(), BlockError> {
    if value > 0.0 { Ok(()) } else { Err(BlockError::InvalidParameter { name, value, reason }) }
}

/// An efficiency in (0, 1], the converters' convention
/// (`loads::electrical::converter::check_efficiency`).
pub fn check_efficiency(name: &'static str, efficiency: f64) -> Result<(), BlockError> {
    loads::electrical::converter::check_efficiency(name, efficiency)
}

/// The RK4 sub-step within its stability limit for a state decaying at
/// `rate_per_s` (the fastest eigenvalue of the linear dynamics).
pub fn check_rk4_step(max_step_s: f64, rate_per_s: f64, reason: &'static str) -> Result<(), BlockError> {
    if max_step_s * rate_per_s > RK4_STABILITY_LIMIT {
        return Err(BlockError::InvalidParameter { name: "integrator.maxStep", value: max_step_s, reason });
    }
    Ok(())
}

pub const EQ_CAPACITOR: Equation = Equation {
    text: "energy = capacitance * v^2 / 2; C dv/dt = i (a linear capacitor)",
    source: "Hayt, Kemmerly, Durbin, Engineering Circuit Analysis, 8th ed. (2012), section 7.1",
};

pub const EQ_BUS: Equation = Equation {
    text: "bus.current = P_bus / bus.voltage (positive drawing); P_bus > 0 with bus.voltage <= 0 is an error",
    source: "P = V I (Hayt, Kemmerly, Durbin 2012, section 1.3); the bus convention of the project (blocks.md)",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capacitor_energy_and_voltage_are_inverse() {
        let (c, v) = (0.04, 10.0e3);
        assert_eq!(capacitor_energy_j(c, v), 2.0e6);
        assert!((capacitor_voltage_v(c, 2.0e6) - v).abs() < 1e-9);
        assert_eq!(capacitor_voltage_v(c, -1.0), 0.0);
    }

    #[test]
    fn a_discharge_takes_exactly_its_energy_or_is_refused() {
        assert_eq!(energy_after_discharge_j("discharge.energy", 5.0e6, 2.0e6).unwrap(), 3.0e6);
        assert_eq!(energy_after_discharge_j("discharge.energy", 5.0e6, 5.0e6 * (1.0 + 1e-13)).unwrap(), 0.0);
        let e = energy_after_discharge_j("discharge.energy", 5.0e6, 6.0e6).unwrap_err().to_string();
        assert!(e.contains("\"discharge.energy\" = 6000000") && e.contains("more energy than is stored"), "{e}");
        let e = energy_after_discharge_j("discharge.energy", 5.0e6, -1.0).unwrap_err().to_string();
        assert!(e.contains("\"discharge.energy\" = -1") && e.contains(">= 0"), "{e}");
    }

    #[test]
    fn a_dead_bus_carries_no_current_and_refuses_a_charge() {
        assert_eq!(bus_current_a(6.0e5, 600.0), 1000.0);
        assert_eq!(bus_current_a(6.0e5, 0.0), 0.0);
        check_bus_voltage(false, 0.0).unwrap();
        let e = check_bus_voltage(true, 0.0).unwrap_err().to_string();
        assert!(e.contains("\"bus.voltage\" = 0") && e.contains("> 0"), "{e}");
    }
}
