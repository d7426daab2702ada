//! The one check of a constant efficiency, for every coupling and converter
//! of the library (and the machine controllers that invert a converter).

use fmu_runtime::BlockError;

/// An efficiency a power balance can use: in (0, 1]. Its declared range
/// [0, 1] is checked by the runtime when it is set; 0 would make the
/// backward branch of a balance (power / efficiency) divide by zero.
pub fn check_efficiency(name: &'static str, efficiency: f64) -> Result<(), BlockError> {
    if efficiency > 0.0 && efficiency <= 1.0 {
        Ok(())
    } else {
        Err(BlockError::InvalidParameter {
            name,
            value: efficiency,
            reason: "must be in (0, 1] (no coupling or converter creates power, and 0 passes none)",
        })
    }
}
