//! The mechanical half of the IMPACT Loads and Couplings library (IMPACT summary
//! section 7): couplings (speed reducer, torque converter, automatic
//! transmission) and loads (bearings, windage, active suspension,
//! flywheels). One file per block; the physics several blocks share, and
//! the variables they declare alike (as `variable_group!`s with the
//! equations over them), is written once in [`coupling`], [`rotor`] and
//! [`magnetic_losses`].

pub mod active_suspension;
pub mod automatic_transmission;
pub mod coupling;
pub mod flywheel;
pub mod flywheel_mag_bearing;
pub mod flywheel_mag_bearing_reset;
pub mod flywheel_reset;
pub mod magnetic_bearing;
pub mod magnetic_losses;
pub mod roller_bearing;
pub mod rotor;
pub mod speed_reducer;
pub mod torque_converter;
pub mod windage;

/// Largest `h * |lambda|` accepted for an internal RK4 step, lambda the
/// fastest eigenvalue of the linearized dynamics: the classical RK4's
/// stability function R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 has |R(z)| <= 1
/// on the negative real axis down to z = -2.785 (Hairer & Wanner, "Solving
/// Ordinary Differential Equations II", section IV.2); 2 leaves a margin.
pub const RK4_STABILITY_LIMIT: f64 = 2.0;

/// sign(x) with sign(0) = 0: a drag torque opposes the rotation and is zero
/// at rest (there is no static friction in these models).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
