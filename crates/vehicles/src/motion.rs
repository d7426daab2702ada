//! Motion against a resistance that holds at rest: the stick-slip axis the
//! vehicles use for their speed along the path and the tracked vehicle for
//! its yaw rate, and the longitudinal state and path outputs every vehicle
//! declares alike (variable groups).
//!
//! A rolling resistance, a brake or the turning resistance of skid-steered
//! tracks is Coulomb-like: once the vehicle moves it opposes the motion with
//! its full value; at rest it holds the vehicle up to that value (Karnopp,
//! "Computer simulation of stick-slip friction in mechanical dynamic
//! systems", ASME J. Dyn. Sys. Meas. Control 107 (1985) 100-103). Integrated
//! as a signed rate, such a force makes the rate chatter through zero. Here
//! the state is the rate's magnitude (>= 0, a limited integrator as in
//! Simulink, clamped at 0 by the runtime) and its direction (+1, -1 or 0,
//! rest) is decided at each communication point:
//! - moving, the direction is kept; the magnitude obeys
//!   M d|x|/dt = direction * F_active - F_coulomb - F_drag(|x|), and a
//!   magnitude that reaches 0 is held there (the derivative is 0 while the
//!   net force at rest points backwards), so the axis stops at exactly 0
//!   and stays there for the rest of the step;
//! - at rest, the axis starts in the direction of F_active if
//!   |F_active| > F_coulomb (breakaway) and otherwise stays at rest.

use fmu_runtime::variable_group;

/// The direction of a rate: +1, -1, or 0 at rest.
#[inline]
pub fn sign_of(x: f64) -> i32 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// The direction an axis moves in over the coming step (Karnopp 1985):
/// moving (`magnitude > 0`) it keeps `direction` (forward if none was set);
/// at rest it breaks away in the direction of `active` when
/// |active| > `coulomb`, and otherwise stays at rest (0).
#[inline]
pub fn direction_over_step(direction: i32, magnitude: f64, active: f64, coulomb: f64) -> i32 {
    if magnitude > 0.0 {
        if direction == 0 { 1 } else { direction }
    } else if active > coulomb {
        1
    } else if active < -coulomb {
        -1
    } else {
        0
    }
}

/// d|x|/dt = (direction * active - coulomb - drag) / inertia, held at 0 at
/// rest (direction 0) and while the magnitude is at (or, in an integrator
/// stage, below) 0 with a net force pointing backwards: Newton's second law
/// with Coulomb resistance (Karnopp 1985) through Simulink's limited-integrator rule.
#[inline]
pub fn magnitude_rate(direction: i32, magnitude: f64, active: f64, coulomb: f64, drag: f64, inertia: f64) -> f64 {
    if direction == 0 {
        return 0.0;
    }
    let net = direction as f64 * active - coulomb - drag;
    if magnitude <= 0.0 && net < 0.0 { 0.0 } else { net / inertia }
}

/// What the longitudinal state's Newton step gives the block: the path
/// outputs' speed and acceleration, and the speed magnitude the road loads
/// take their power at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathMotion {
    /// Signed speed along the path, direction * |speed|, m/s.
    pub speed_m_s: f64,
    /// Signed acceleration along the path, direction * d|speed|/dt, m/s2.
    pub acceleration_m_s2: f64,
    /// |speed| (>= 0; an integrator stage's undershoot taken as 0), m/s.
    pub speed_magnitude_m_s: f64,
}

variable_group! {
    /// What every vehicle sends out about its path: acceleration, speed,
    /// distance and position along x. `inputs` lists what the acceleration
    /// depends on (every input and the speed state).
    pub(crate) group path_outputs(inputs) {
        /// Acceleration along the path (positive forward)
        #[output(name = "acceleration", unit = "m/s2")]
        #[depends $inputs]
        acceleration_m_s2: f64 = 0.0,
        /// Speed along the path (positive forward, negative reversing)
        #[output(name = "speed", unit = "m/s", display_unit = "km/h")]
        #[depends(speed_magnitude_m_s)]
        speed_m_s: f64 = 0.0,
        /// Path length travelled, forward or backward (a continuous state)
        #[output(name = "distance", unit = "m", display_unit = "km")]
        #[depends(distance_m)]
        distance_m: f64 = 0.0,
        /// Horizontal position along x (a continuous state)
        #[output(name = "position.x", unit = "m", display_unit = "km")]
        #[depends(position_x_m)]
        position_x_m: f64 = 0.0,
    }
    impl {
        /// The path states at the start: distance and position 0.
        fn start_path_outputs(&mut self) {
            self.distance_m = 0.0;
            self.position_x_m = 0.0;
        }

        /// The speed and the acceleration along the path from the
        /// longitudinal state's `motion` ([`crate::motion::PathMotion`]).
        #[inline]
        fn set_path_motion(&mut self, motion: crate::motion::PathMotion) {
            self.acceleration_m_s2 = motion.acceleration_m_s2;
            self.speed_m_s = motion.speed_m_s;
        }
    }
}

variable_group! {
    /// The longitudinal state: the speed's magnitude and direction, and the
    /// derivatives of the speed magnitude, the distance and position.x.
    pub(crate) group longitudinal_state {
        /// |speed| (a continuous state, limited at 0)
        #[local(name = "speed.magnitude", unit = "m/s", display_unit = "km/h", min = 0.0)]
        speed_magnitude_m_s: f64 = 0.0,
        /// Rate of change of |speed|
        #[local(name = "der(speed.magnitude)", unit = "m/s2", derivative_of = "speed.magnitude")]
        der_speed_magnitude_m_s2: f64 = 0.0,
        /// Direction of motion over the present step: 1 forward, -1 reversing, 0 at rest
        #[local(name = "speed.direction")]
        speed_direction: i32 = 0,
        /// Rate of change of the distance, |speed|
        #[local(name = "der(distance)", unit = "m/s", derivative_of = "distance")]
        der_distance_m_s: f64 = 0.0,
        /// Rate of change of position.x
        #[local(name = "der(position.x)", unit = "m/s", derivative_of = "position.x")]
        der_position_x_m_s: f64 = 0.0,
    }
    impl {
        /// The speed at its start: the block's speedInitial
        /// `speed_initial_m_s` (its sign the direction).
        fn start_speed(&mut self, speed_initial_m_s: f64) {
            self.speed_magnitude_m_s = speed_initial_m_s.abs();
            self.speed_direction = crate::motion::sign_of(speed_initial_m_s);
        }

        /// At a communication point: the direction of motion over the step
        /// under these forces ([`crate::motion::direction_over_step`]).
        #[inline]
        fn settle_speed_direction(&mut self, forces: crate::road_load::PathForces) {
            self.speed_direction = crate::motion::direction_over_step(
                self.speed_direction,
                self.speed_magnitude_m_s,
                forces.active_n,
                forces.coulomb_n(),
            );
        }

        /// Newton's second law along the path (Gillespie ch. 2) on the
        /// stick-slip axis: writes der(speed.magnitude) and der(distance);
        /// returns the signed speed, the acceleration and the magnitude the
        /// forces act at, for the block to write to the path outputs and
        /// the road-load powers.
        #[inline]
        fn advance_speed(&mut self, forces: crate::road_load::PathForces, mass_kg: f64) -> crate::motion::PathMotion {
            let magnitude = self.speed_magnitude_m_s.max(0.0);
            let rate = crate::motion::magnitude_rate(
                self.speed_direction,
                self.speed_magnitude_m_s,
                forces.active_n,
                forces.coulomb_n(),
                forces.drag_n,
                mass_kg,
            );
            let direction = self.speed_direction as f64;
            self.der_speed_magnitude_m_s2 = rate;
            self.der_distance_m_s = magnitude;
            crate::motion::PathMotion {
                speed_m_s: direction * magnitude,
                acceleration_m_s2: direction * rate,
                speed_magnitude_m_s: magnitude,
            }
        }

        /// The speed magnitude the forces are evaluated at (an integrator
        /// stage may undershoot 0).
        #[inline]
        fn speed_magnitude_effective_m_s(&self) -> f64 {
            self.speed_magnitude_m_s.max(0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_the_axis_breaks_away_only_beyond_its_resistance() {
        assert_eq!(direction_over_step(0, 0.0, 5.0, 5.0), 0);
        assert_eq!(direction_over_step(0, 0.0, 5.1, 5.0), 1);
        assert_eq!(direction_over_step(1, 0.0, -5.1, 5.0), -1);
        assert_eq!(direction_over_step(-1, 0.0, 0.0, 0.0), 0);
        // Moving, the direction holds whatever the forces.
        assert_eq!(direction_over_step(-1, 2.0, 100.0, 0.0), -1);
        assert_eq!(direction_over_step(0, 2.0, 0.0, 0.0), 1);
    }

    #[test]
    fn the_magnitude_is_held_at_zero_against_a_backward_net_force() {
        assert_eq!(magnitude_rate(1, 0.0, 1.0, 3.0, 0.0, 2.0), 0.0);
        assert_eq!(magnitude_rate(1, -1e-3, 1.0, 3.0, 0.0, 2.0), 0.0);
        assert_eq!(magnitude_rate(0, 0.0, 100.0, 3.0, 0.0, 2.0), 0.0);
        assert_eq!(magnitude_rate(1, 0.5, 1.0, 3.0, 0.0, 2.0), -1.0);
        assert_eq!(magnitude_rate(-1, 0.5, -10.0, 3.0, 1.0, 2.0), 3.0);
        assert_eq!(magnitude_rate(1, 0.0, 10.0, 3.0, 1.0, 2.0), 3.0);
    }
}
