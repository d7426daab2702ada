//! The flywheel physics the four flywheel blocks share: Newton's second law
//! for a rotor with drag, its kinetic energy, and the energy reset of the
//! pulsed-alternator variants.
//!
//! Sources: Newton's second law for rotation (J dw/dt = sum of torques) and
//! the kinetic energy of a rotor E = J w^2 / 2 (any dynamics text, e.g.
//! Meriam & Kraige, "Engineering Mechanics: Dynamics", chapter 6, rotation
//! of a rigid body about a fixed axis); seed section 7 ("Flywheel with Reset
//! Speed": the energy extraction of a pulse happens within one time step,
//! a trigger and an energy magnitude give the change in speed, and the
//! speed integration restarts from there).

use fmu_runtime::{BlockError, Equation};

/// Relative tolerance under which an energy left after a reset counts as
/// zero rather than as a request for more than is stored (rounding of
/// J w^2 / 2 when the whole energy is taken out).
pub const ENERGY_TOLERANCE: f64 = 1e-12;

/// E = J w^2 / 2.
#[inline]
pub fn kinetic_energy(inertia_kg_m2: f64, speed_rad_s: f64) -> f64 {
    0.5 * inertia_kg_m2 * speed_rad_s * speed_rad_s
}

/// The speed the integration works with: the flywheel turns one way, so a
/// stage of the integrator that overshoots below zero is at rest.
#[inline]
pub fn effective_speed(speed_rad_s: f64) -> f64 {
    speed_rad_s.max(0.0)
}

/// dw/dt = (T_applied - T_drag) / J, with `drag_n_m` the total drag torque
/// at the effective speed (zero at rest). At rest a net torque that would
/// turn the flywheel backwards holds it at rest (the derivative is 0 there,
/// as in Simulink's limited integrator; the runtime clamps the state to >= 0).
#[inline]
pub fn acceleration(inertia_kg_m2: f64, speed_rad_s: f64, applied_n_m: f64, drag_n_m: f64) -> f64 {
    let net_n_m = applied_n_m - drag_n_m;
    if speed_rad_s <= 0.0 && net_n_m < 0.0 { 0.0 } else { net_n_m / inertia_kg_m2 }
}

/// The speed after taking `reset_energy_j` out of the stored energy
/// (negative puts energy in): E' = J w^2 / 2 - dE, w' = sqrt(2 E' / J).
/// More out than is stored is an error naming `variable`, never a
/// negative energy or an imaginary speed.
pub fn reset_speed(
    variable: &'static str,
    inertia_kg_m2: f64,
    speed_rad_s: f64,
    reset_energy_j: f64,
) -> Result<f64, BlockError> {
    let stored_j = kinetic_energy(inertia_kg_m2, speed_rad_s);
    let left_j = stored_j - reset_energy_j;
    if left_j < 0.0 {
        if left_j >= -ENERGY_TOLERANCE * stored_j.max(reset_energy_j) {
            return Ok(0.0);
        }
        return Err(BlockError::Physics {
            variable,
            value: reset_energy_j,
            reason: "asks for more energy than the flywheel stores (the \"energy\" output); \
                     the stored energy cannot become negative",
        });
    }
    Ok((2.0 * left_j / inertia_kg_m2).sqrt())
}

/// Inertia > 0 and the RK4 sub-step within its stability limit for the
/// linear drag `stiffness_n_m_s_rad` (dT_drag/dw).
pub fn check_rotor(inertia_kg_m2: f64, stiffness_n_m_s_rad: f64, max_step_s: f64) -> Result<(), BlockError> {
    if inertia_kg_m2 <= 0.0 {
        return Err(BlockError::InvalidParameter {
            name: "inertia",
            value: inertia_kg_m2,
            reason: "must be > 0 (the shaft speed is integrated over it)",
        });
    }
    if max_step_s * stiffness_n_m_s_rad / inertia_kg_m2 > super::RK4_STABILITY_LIMIT {
        return Err(BlockError::InvalidParameter {
            name: "integrator.maxStep",
            value: max_step_s,
            reason: "too large for the drag of this inertia (RK4 needs maxStep * (dT_drag/dw) / inertia <= 2); \
                     lower it or raise the inertia",
        });
    }
    Ok(())
}

pub const EQ_NEWTON: Equation = Equation {
    text: "inertia * d(shaft.speed)/dt = shaft.torque - T_drag; shaft.speed >= 0, held at 0 while the net \
           torque at rest is negative",
    source: "Newton's second law for rotation (J dw/dt = sum of torques)",
};

pub const EQ_VISCOUS: Equation = Equation {
    text: "T_viscous = viscousDrag * shaft.speed",
    source: "seed section 7 (flywheel with internal viscous drag torque); linear viscous friction (definition)",
};

pub const EQ_ENERGY: Equation = Equation {
    text: "energy = inertia * shaft.speed^2 / 2",
    source: "kinetic energy of a rigid rotor (Meriam & Kraige, Engineering Mechanics: Dynamics, ch. 6)",
};

pub const EQ_RESET: Equation = Equation {
    text: "at a communication point with reset = true: E' = energy - resetEnergy; E' < 0 is an error; \
           shaft.speed = sqrt(2 E' / inertia), and the integration continues from there",
    source: "seed section 7 (flywheel with reset speed: the energy of a pulse is taken out within one time step \
             and the speed integration is restarted); E = J w^2 / 2",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reset_takes_exactly_the_energy_out() {
        let (j, w) = (10.0, 1000.0);
        let w1 = reset_speed("resetEnergy", j, w, 1.0e6).unwrap();
        assert!((kinetic_energy(j, w1) - (5.0e6 - 1.0e6)).abs() < 1e-6);
        // Negative puts energy in.
        let w2 = reset_speed("resetEnergy", j, w, -1.0e6).unwrap();
        assert!((kinetic_energy(j, w2) - 6.0e6).abs() < 1e-6);
        // Exactly everything: at rest.
        assert_eq!(reset_speed("resetEnergy", j, w, 5.0e6).unwrap(), 0.0);
    }

    #[test]
    fn taking_out_more_than_is_stored_is_an_error_naming_the_variable() {
        let e = reset_speed("resetEnergy", 10.0, 1000.0, 5.0e6 * (1.0 + 1e-9)).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("\"resetEnergy\" = 5000000.005") && text.contains("more energy"), "{text}");
    }

    #[test]
    fn at_rest_a_backward_torque_holds_and_a_forward_one_accelerates() {
        assert_eq!(acceleration(2.0, 0.0, -5.0, 0.0), 0.0);
        assert_eq!(acceleration(2.0, 0.0, 5.0, 0.0), 2.5);
        assert_eq!(acceleration(2.0, 10.0, 0.0, 4.0), -2.0);
    }

    #[test]
    fn rotor_checks_name_the_parameter() {
        assert!(check_rotor(0.0, 0.0, 0.01).unwrap_err().to_string().contains("\"inertia\" = 0"));
        assert!(check_rotor(1.0, 300.0, 0.01).unwrap_err().to_string().contains("integrator.maxStep"));
        check_rotor(1.0, 200.0, 0.01).unwrap();
    }
}
