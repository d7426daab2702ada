//! The PI controller of the HybridController's loops, in the standard
//! (ISA) form u = K (e + (1/Ti) int e dt) (K. J. Astrom and T. Hagglund,
//! Advanced PID Control, ISA 2006, section 3.2), its output limited to
//! [u_min, u_max], with anti-windup by conditional integration: the
//! integral stops while the output is at a limit and the error drives it
//! further into that limit (Astrom and Hagglund, section 3.5, "conditional
//! integration"; also Astrom and Murray, Feedback Systems, 2nd ed., section
//! 11.3).
//!
//! In co-simulation the controller's inputs are held over each
//! communication step (zero-order hold), so the error e is constant over a
//! step and the integral term I, with dI/dt = (K / Ti) e, moves linearly
//! until the output K e + I meets the limit the error drives it towards,
//! and then stops. [`PiLaw::advance`] is that solution, exact for any
//! elapsed time: no sub-steps, no integrator state for RK4, the same result
//! whatever the communication step is cut into.

/// One PI law: gain, integral time and output limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiLaw {
    /// Proportional gain K (output units per error unit).
    pub gain: f64,
    /// Integral time Ti (s): the integral term adds K e every Ti seconds.
    pub integral_time_s: f64,
    /// Lowest output.
    pub output_min: f64,
    /// Highest output.
    pub output_max: f64,
}

impl PiLaw {
    /// The integral term `elapsed_s` after it was `integral` with the error
    /// `error` held all the while, under conditional integration.
    ///
    /// dI/dt = (K / Ti) e while the output u = K e + I is inside its limits
    /// or e drives it back inside; dI/dt = 0 while u is at or beyond the
    /// limit that e drives it towards. With e held, u moves monotonically
    /// towards that limit, so the exact solution is the linear growth cut
    /// off where u meets it (I = u_max - K e for e > 0, I = u_min - K e for
    /// e < 0), and an integral already beyond that point stays where it is.
    #[inline]
    pub fn advance(&self, integral: f64, error: f64, elapsed_s: f64) -> f64 {
        let rate = self.gain * error / self.integral_time_s;
        let proportional = self.gain * error;
        integrate_within(integral, rate, elapsed_s, self.output_min - proportional, self.output_max - proportional)
    }

    /// The output K e + I within [u_min, u_max].
    #[inline]
    pub fn output(&self, integral: f64, error: f64) -> f64 {
        (self.gain * error + integral).clamp(self.output_min, self.output_max)
    }
}

/// A pure integral `elapsed_s` after it was `value`, growing at `rate`
/// (held) under conditional integration within [low, high]: the ramp cut
/// off where it meets the bound it moves towards; a value already beyond
/// that bound stays where it is (it is not pulled back).
#[inline]
pub fn integrate_within(value: f64, rate: f64, elapsed_s: f64, low: f64, high: f64) -> f64 {
    let grown = value + rate * elapsed_s;
    if rate > 0.0 {
        if value >= high { value } else { grown.min(high) }
    } else if rate < 0.0 {
        if value <= low { value } else { grown.max(low) }
    } else {
        value
    }
}

/// A value moving towards `target` at no more than `rise_per_s` upwards
/// and `fall_per_s` downwards, `elapsed_s` after it was `start`: a rate
/// limiter, exact for a target held over the step.
#[inline]
pub fn rate_limited(start: f64, target: f64, rise_per_s: f64, fall_per_s: f64, elapsed_s: f64) -> f64 {
    start + (target - start).clamp(-fall_per_s * elapsed_s, rise_per_s * elapsed_s)
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: PiLaw = PiLaw { gain: 2.0, integral_time_s: 0.5, output_min: -10.0, output_max: 10.0 };

    #[test]
    fn unsaturated_the_integral_grows_by_k_e_t_over_ti_whatever_the_steps() {
        // u(t) = K e (1 + t / Ti): the PI's step response (Astrom and Hagglund, section 3.2).
        let e = 0.5;
        let one = LAW.advance(0.0, e, 2.0);
        assert_eq!(one, 2.0 * 0.5 * 2.0 / 0.5);
        let mut many = 0.0;
        for _ in 0..1000 {
            many = LAW.advance(many, e, 0.002);
        }
        assert!((many - one).abs() < 1e-12, "{many} vs {one}");
        assert_eq!(LAW.output(one, e), 1.0 + 4.0);
    }

    #[test]
    fn the_integral_stops_where_the_output_meets_the_limit_and_stays_there() {
        let e = 1.0;
        // K e = 2: the output meets 10 when I = 8, reached after 8 / (K e / Ti) = 2 s.
        assert_eq!(LAW.advance(0.0, e, 1.0), 4.0);
        assert_eq!(LAW.advance(0.0, e, 2.0), 8.0);
        assert_eq!(LAW.advance(0.0, e, 100.0), 8.0);
        // Already beyond it: held, not pulled back.
        assert_eq!(LAW.advance(9.0, e, 1.0), 9.0);
        // The error reversed: integrates down at once, stopping where u meets u_min.
        assert_eq!(LAW.advance(8.0, -1.0, 1.0), 4.0);
        assert_eq!(LAW.advance(8.0, -1.0, 100.0), -8.0);
        // Saturated low with a positive error: integrates up freely.
        assert_eq!(LAW.advance(-30.0, 1.0, 1.0), -26.0);
        assert_eq!(LAW.advance(3.0, 0.0, 5.0), 3.0);
    }

    #[test]
    fn the_rate_limiter_moves_at_most_rate_times_time() {
        assert_eq!(rate_limited(0.0, 100.0, 10.0, 30.0, 2.0), 20.0);
        assert_eq!(rate_limited(0.0, 100.0, 10.0, 30.0, 20.0), 100.0);
        assert_eq!(rate_limited(50.0, 0.0, 10.0, 30.0, 1.0), 20.0);
        assert_eq!(rate_limited(50.0, 0.0, 10.0, 30.0, 10.0), 0.0);
        assert_eq!(rate_limited(50.0, 0.0, 10.0, 30.0, 0.0), 50.0);
    }
}
