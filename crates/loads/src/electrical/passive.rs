//! What the passive electrical loads (DcDumpResistor, AcDumpResistor,
//! FilterCapacitor) check alike: a resistance or a capacitance the physics
//! can use is finite and greater than 0.

use fmu_runtime::BlockError;

/// A resistance in (0, inf): 0 would short the bus (an unbounded current),
/// and a negative one would create power.
pub fn check_resistance(name: &'static str, resistance_ohm: f64) -> Result<(), BlockError> {
    check_positive(name, resistance_ohm, "must be > 0 Ohm (0 shorts the bus, a negative resistance creates power)")
}

/// A capacitance in (0, inf): 0 holds no charge (the voltage would jump
/// to wherever the current drives it), and a negative one stores negative energy.
pub fn check_capacitance(name: &'static str, capacitance_f: f64) -> Result<(), BlockError> {
    check_positive(name, capacitance_f, "must be > 0 F (a capacitor with no capacitance holds no voltage)")
}

fn check_positive(name: &'static str, value: f64, reason: &'static str) -> Result<(), BlockError> {
    if value > 0.0 && value.is_finite() { Ok(()) } else { Err(BlockError::InvalidParameter { name, value, reason }) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_and_negative_values_are_refused_naming_the_parameter() {
        for bad in [0.0, -1.0, -0.0] {
            let e = check_resistance("resistance", bad).unwrap_err().to_string();
            assert!(e.contains("\"resistance\"") && e.contains("must be > 0 Ohm"), "{e}");
            let e = check_capacitance("capacitance", bad).unwrap_err().to_string();
            assert!(e.contains("\"capacitance\"") && e.contains("must be > 0 F"), "{e}");
        }
        check_resistance("resistance", 1e-6).unwrap();
        check_capacitance("capacitance", 1e-12).unwrap();
    }
}
