//! The power balance of a converter with a constant efficiency, shared by
//! the Controlled Converter and by every DC-current machine controller
//! (which must invert exactly the balance the converter applies).
//!
//! Sources: seed section 7 ("Controlled Converter": full-bridge
//! inverter/rectifier hardware with a constant efficiency); conservation of
//! energy across a lossy two-port: the power leaving is the efficiency times
//! the power entering, in the direction the power flows. Space-vector PWM's
//! linear range, a peak phase voltage of up to V_dc / sqrt(3) (N. Mohan,
//! T. Undeland, W. Robbins, "Power Electronics", 3rd ed., Wiley 2003,
//! section 8-6-3; Krause, Wasynczuk, Sudhoff, "Analysis of Electric
//! Machinery and Drive Systems", 2nd ed., section 12.9).

use fmu_runtime::{BlockError, Equation};

/// Default converter efficiency: 0.97, a notional IGBT full bridge of a
/// ~150 kW traction drive at its rated point.
pub const EFFICIENCY: f64 = 0.97;
/// Default largest modulation, as a fraction of space-vector PWM's linear
/// range V_dc / sqrt(3): 0.95 leaves a margin for dead time and control.
pub const MODULATION_MAX: f64 = 0.95;

/// The largest peak phase voltage the converter applies from the bus:
/// modulationMax * V_dc / sqrt(3) (space-vector PWM, linear range).
#[inline]
pub fn voltage_limit_v(modulation_max: f64, bus_voltage_v: f64) -> f64 {
    modulation_max * bus_voltage_v.max(0.0) / 3f64.sqrt()
}

/// Power drawn from the DC bus when the machine side takes `machine_power_w`
/// (negative: the machine feeds the converter): P / eta while the bus
/// feeds the machine, eta P while the machine feeds the bus.
#[inline]
pub fn dc_power_w(machine_power_w: f64, efficiency: f64) -> f64 {
    if machine_power_w > 0.0 { machine_power_w / efficiency } else { machine_power_w * efficiency }
}

/// The inverse of [`dc_power_w`]: the machine-side power that draws
/// `dc_power_w` from the bus.
#[inline]
pub fn machine_power_w(dc_power_w: f64, efficiency: f64) -> f64 {
    if dc_power_w > 0.0 { dc_power_w * efficiency } else { dc_power_w / efficiency }
}

/// An efficiency the balance can use: in (0, 1].
pub fn check_efficiency(name: &'static str, efficiency: f64) -> Result<(), BlockError> {
    if efficiency > 0.0 && efficiency <= 1.0 {
        Ok(())
    } else {
        Err(BlockError::InvalidParameter {
            name,
            value: efficiency,
            reason: "must be in (0, 1] (a converter cannot create power, and 0 passes none)",
        })
    }
}

/// A modulation limit in (0, 1] of the linear range.
pub fn check_modulation(name: &'static str, modulation_max: f64) -> Result<(), BlockError> {
    if modulation_max > 0.0 && modulation_max <= 1.0 {
        Ok(())
    } else {
        Err(BlockError::InvalidParameter {
            name,
            value: modulation_max,
            reason: "must be in (0, 1] of space-vector PWM's linear range V_dc / sqrt(3)",
        })
    }
}

pub const EQ_VOLTAGE_LIMIT: Equation = Equation {
    text: "vLimit = modulationMax * bus.voltage / sqrt(3) (peak phase voltage, space-vector PWM's linear range)",
    source: "Mohan, Undeland, Robbins, Power Electronics, 3rd ed. (2003), section 8-6-3; Krause, Wasynczuk, \
             Sudhoff, Analysis of Electric Machinery and Drive Systems, 2nd ed. (2002), section 12.9",
};
pub const EQ_BALANCE: Equation = Equation {
    text: "P_dc = P / efficiency while the bus feeds the machine (P > 0), P_dc = efficiency * P while the machine \
           feeds the bus; bus.current = P_dc / bus.voltage",
    source: "seed section 7 (Controlled Converter: constant efficiency); conservation of energy across a lossy \
             two-port, the efficiency applied in the direction of power flow",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inverse_balance_is_exact_in_both_directions() {
        for p in [-2.0e5, -1.0, 0.0, 3.5, 1.5e5] {
            for eta in [0.5, 0.97, 1.0] {
                let back = dc_power_w(machine_power_w(p, eta), eta);
                assert!((back - p).abs() <= 1e-15 * p.abs(), "{p} {eta}");
                // The converter never creates power: the bus gives at least
                // what the machine takes, and takes at most what it gives.
                assert!(dc_power_w(p, eta) >= p);
            }
        }
    }

    #[test]
    fn the_voltage_limit_is_the_svpwm_linear_range() {
        assert!((voltage_limit_v(1.0, 600.0) - 346.410_161_513_775_46).abs() < 1e-12);
        assert_eq!(voltage_limit_v(0.95, -10.0), 0.0);
    }
}
