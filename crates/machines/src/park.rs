//! Park's transformation between the stator's fixed abc frame and a
//! rotating qd0 frame, written once for the two transformation blocks
//! (AbcToQd0, Qd0ToAbc), the three-phase voltage source's balanced set and
//! the dynamic induction machine, which takes abc voltages at its ports and
//! computes in the rotor's qd0 frame.
//!
//! Source: P. C. Krause, O. Wasynczuk, S. D. Sudhoff, "Analysis of Electric
//! Machinery and Drive Systems", 2nd ed. (IEEE Press/Wiley, 2002), chapter 3
//! ("Reference-Frame Theory"), section 3.3 (the change of variables K_s,
//! its inverse and the power in qd0 variables): f_qd0 = K f_abc with
//!
//! ```text
//!          [ cos θ   cos(θ - 2π/3)   cos(θ + 2π/3) ]
//! K = 2/3  [ sin θ   sin(θ - 2π/3)   sin(θ + 2π/3) ]
//!          [ 1/2     1/2             1/2           ]
//! ```
//!
//! and its inverse f_abc = K^-1 f_qd0,
//! `a = q cos θ + d sin θ + 0`, `b = q cos(θ - 2π/3) + d sin(θ - 2π/3) + 0`,
//! `c = q cos(θ + 2π/3) + d sin(θ + 2π/3) + 0`. The 2/3 factor makes the qd
//! magnitude of a balanced set its peak phase value; power is
//! `va ia + vb ib + vc ic = 3/2 (vq iq + vd id) + 3 v0 i0`.
//!
//! The shifted angles are expanded with the angle-sum identities,
//! cos(θ ∓ 2π/3) = -cos θ / 2 ± (√3/2) sin θ and
//! sin(θ ∓ 2π/3) = -sin θ / 2 ∓ (√3/2) cos θ, so one `sin_cos` serves the
//! three phases and the forward and inverse matrices are exact inverses of
//! each other up to the rounding of the products, whatever the rounding of θ.

use fmu_runtime::Equation;

/// √3 / 2 = sin(2π/3).
pub const HALF_SQRT_3: f64 = 0.866_025_403_784_438_6;

/// Three phase quantities (a voltage, a current or a flux linkage).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Abc {
    pub a: f64,
    pub b: f64,
    pub c: f64,
}

/// The same quantity in a qd0 frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Qd0 {
    pub q: f64,
    pub d: f64,
    pub zero: f64,
}

/// cos θ, cos(θ - 2π/3), cos(θ + 2π/3) and the three sines, from one `sin_cos`.
#[inline]
fn phase_functions(angle_rad: f64) -> ([f64; 3], [f64; 3]) {
    let (sin, cos) = angle_rad.sin_cos();
    let cos_lag = -0.5 * cos + HALF_SQRT_3 * sin; // cos(θ - 2π/3)
    let cos_lead = -0.5 * cos - HALF_SQRT_3 * sin; // cos(θ + 2π/3)
    let sin_lag = -0.5 * sin - HALF_SQRT_3 * cos; // sin(θ - 2π/3)
    let sin_lead = -0.5 * sin + HALF_SQRT_3 * cos; // sin(θ + 2π/3)
    ([cos, cos_lag, cos_lead], [sin, sin_lag, sin_lead])
}

/// Park's transformation, Krause section 3.3 (K_s): abc at frame angle θ to qd0.
#[inline]
pub fn abc_to_qd0(abc: Abc, angle_rad: f64) -> Qd0 {
    let ([ca, cb, cc], [sa, sb, sc]) = phase_functions(angle_rad);
    const TWO_THIRDS: f64 = 2.0 / 3.0;
    Qd0 {
        q: TWO_THIRDS * (abc.a * ca + abc.b * cb + abc.c * cc),
        d: TWO_THIRDS * (abc.a * sa + abc.b * sb + abc.c * sc),
        zero: (abc.a + abc.b + abc.c) / 3.0,
    }
}

/// The inverse transformation, Krause section 3.3 (K_s^-1): qd0 at frame angle θ to abc.
#[inline]
pub fn qd0_to_abc(qd0: Qd0, angle_rad: f64) -> Abc {
    let ([ca, cb, cc], [sa, sb, sc]) = phase_functions(angle_rad);
    Abc {
        a: qd0.q * ca + qd0.d * sa + qd0.zero,
        b: qd0.q * cb + qd0.d * sb + qd0.zero,
        c: qd0.q * cc + qd0.d * sc + qd0.zero,
    }
}

/// A balanced set of peak `amplitude` at angle θ: a = A cos θ, b lagging by
/// 2π/3, c leading by 2π/3 (K_s^-1 of q = A: the set whose qd0
/// components at θ are q = A, d = 0, zero = 0).
#[inline]
pub fn balanced(amplitude: f64, angle_rad: f64) -> Abc {
    qd0_to_abc(Qd0 { q: amplitude, d: 0.0, zero: 0.0 }, angle_rad)
}

/// θ wrapped to [0, 2π). `rem_euclid` can round up to exactly 2π for a
/// tiny negative θ; that is returned as 0.
#[inline]
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let wrapped = angle_rad.rem_euclid(std::f64::consts::TAU);
    if wrapped >= std::f64::consts::TAU { 0.0 } else { wrapped }
}

pub const EQ_PARK: Equation = Equation {
    text: "q = 2/3 [a cos θ + b cos(θ - 2π/3) + c cos(θ + 2π/3)]; d = 2/3 [a sin θ + b sin(θ - 2π/3) + \
           c sin(θ + 2π/3)]; zero = (a + b + c)/3 (the 2/3 factor: a balanced set's qd magnitude is its peak \
           phase value; power = 3/2 (vq iq + vd id) + 3 v0 i0)",
    source: "Krause, Wasynczuk, Sudhoff, Analysis of Electric Machinery and Drive Systems, 2nd ed. (2002), \
             section 3.3 (the change of variables K_s of the stator variables to an arbitrary reference frame, \
             and the power in qd0 variables)",
};
pub const EQ_PARK_INVERSE: Equation = Equation {
    text: "a = q cos θ + d sin θ + zero; b = q cos(θ - 2π/3) + d sin(θ - 2π/3) + zero; \
           c = q cos(θ + 2π/3) + d sin(θ + 2π/3) + zero",
    source: "Krause, Wasynczuk, Sudhoff 2002, section 3.3 (the inverse transformation K_s^-1)",
};
pub const EQ_SHIFTED_ANGLES: Equation = Equation {
    text: "cos(θ ∓ 2π/3) = -cos θ / 2 ± (√3/2) sin θ; sin(θ ∓ 2π/3) = -sin θ / 2 ∓ (√3/2) cos θ (one sin_cos for \
           the three phases)",
    source: "angle-sum identities (definition)",
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::induction::chain::Random;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn the_shifted_angles_are_those_of_the_textbook_matrix() {
        for k in 0..100 {
            let theta = -20.0 + 0.437 * k as f64;
            let (c, s) = phase_functions(theta);
            for (i, shift) in [0.0, -2.0 * PI / 3.0, 2.0 * PI / 3.0].into_iter().enumerate() {
                assert!((c[i] - (theta + shift).cos()).abs() < 1e-14, "{theta}");
                assert!((s[i] - (theta + shift).sin()).abs() < 1e-14, "{theta}");
            }
        }
    }

    #[test]
    fn forward_then_inverse_is_the_identity_both_ways() {
        let mut rng = Random(0x51ed_2701_a3c4_99f1);
        for _ in 0..10_000 {
            let theta = 200.0 * (rng.next() - 0.5);
            let abc =
                Abc { a: 400.0 * (rng.next() - 0.5), b: 400.0 * (rng.next() - 0.5), c: 400.0 * (rng.next() - 0.5) };
            let back = qd0_to_abc(abc_to_qd0(abc, theta), theta);
            for (x, y) in [(back.a, abc.a), (back.b, abc.b), (back.c, abc.c)] {
                assert!((x - y).abs() <= 1e-12 * 200.0, "{back:?} {abc:?}");
            }
            let qd0 = Qd0 { q: abc.a, d: abc.b, zero: abc.c };
            let back = abc_to_qd0(qd0_to_abc(qd0, theta), theta);
            for (x, y) in [(back.q, qd0.q), (back.d, qd0.d), (back.zero, qd0.zero)] {
                assert!((x - y).abs() <= 1e-12 * 200.0, "{back:?} {qd0:?}");
            }
        }
    }

    #[test]
    fn a_balanced_set_at_its_own_angle_is_q_equal_to_the_amplitude() {
        for k in 0..50 {
            let theta = 0.731 * k as f64 - 5.0;
            let abc = balanced(230.0, theta);
            assert!((abc.a - 230.0 * theta.cos()).abs() < 1e-12);
            assert!((abc.b - 230.0 * (theta - 2.0 * PI / 3.0).cos()).abs() < 1e-12);
            assert!((abc.c - 230.0 * (theta + 2.0 * PI / 3.0).cos()).abs() < 1e-12);
            let qd0 = abc_to_qd0(abc, theta);
            assert!((qd0.q - 230.0).abs() < 1e-12 && qd0.d.abs() < 1e-12 && qd0.zero.abs() < 1e-12, "{qd0:?}");
            // A quarter period behind the set, it lies on the d axis.
            let qd0 = abc_to_qd0(abc, theta + PI / 2.0);
            assert!(qd0.q.abs() < 1e-12 && (qd0.d - 230.0).abs() < 1e-12, "{qd0:?}");
        }
    }

    #[test]
    fn power_is_three_halves_of_the_qd_products_plus_three_zero_products() {
        let mut rng = Random(7);
        for _ in 0..1000 {
            let theta = 10.0 * rng.next();
            let v = Abc { a: rng.next() - 0.5, b: rng.next() - 0.5, c: rng.next() - 0.5 };
            let i = Abc { a: rng.next() - 0.5, b: rng.next() - 0.5, c: rng.next() - 0.5 };
            let (vq, iq) = (abc_to_qd0(v, theta), abc_to_qd0(i, theta));
            let abc_power = v.a * i.a + v.b * i.b + v.c * i.c;
            let qd0_power = 1.5 * (vq.q * iq.q + vq.d * iq.d) + 3.0 * vq.zero * iq.zero;
            assert!((abc_power - qd0_power).abs() < 1e-15, "{abc_power} {qd0_power}");
        }
    }

    #[test]
    fn angles_wrap_into_zero_to_two_pi() {
        assert_eq!(wrap_angle(0.0), 0.0);
        assert_eq!(wrap_angle(TAU), 0.0);
        assert_eq!(wrap_angle(-1e-300), 0.0);
        assert!((wrap_angle(-0.5) - (TAU - 0.5)).abs() < 1e-15);
        assert!((wrap_angle(7.0) - (7.0 - TAU)).abs() < 1e-15);
        for k in 0..1000 {
            let x = wrap_angle(-500.0 + 1.0001 * k as f64);
            assert!((0.0..TAU).contains(&x));
        }
    }
}
