//! The circuit algebra of the IMPACT summary's figures 10 to 12, for the string's
//! scaled elements, and the current limits of the pulse battery with
//! current limits. Written once; the blocks only look up their tables.
//!
//! Figure 10 (Battery, BatteryThermalR): V0 behind a resistance R,
//!   v = V0 - R i.
//! Figures 11 and 12 (pulse batteries): V0, then Re in series, then Rt in
//! parallel with the capacitor C, which in figure 12 has the charge
//! resistor Rc in series (figure 11 is figure 12 with Rc = 0). With the
//! capacitor voltage vC and the current i (positive discharging), the
//! voltage vp across the parallel pair follows from Kirchhoff's current law
//! at its node, vp / Rt + (vp - vC) / Rc = i:
//!   vp = Rt (Rc i + vC) / (Rt + Rc),
//!   capacitor current iC = (Rt i - vC) / (Rt + Rc) = C dvC/dt,
//!   v = V0 - Re i - vp (Kirchhoff's voltage law),
//!   losses = Re i^2 + vp^2 / Rt + Rc iC^2 (Joule's law).
//! The written forms stay finite at Rc = 0, where vp = vC and iC = i - vC / Rt
//! (the first-order RC model of Plett 2015, vol. I, ch. 2, "diffusion
//! voltages", with R0 = Re, R1 = Rt, C1 = C).
//! Time constant of the branch: tau = C (Rt + Rc).

/// Figure 10 at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RintPoint {
    /// Terminal voltage (V).
    pub voltage_v: f64,
    /// Dissipated power (W).
    pub loss_w: f64,
}

/// v = V0 - R i (Kirchhoff's voltage law, IMPACT summary figure 10), losses R i^2
/// (Joule's law).
#[inline]
pub fn rint(ocv_v: f64, resistance_ohm: f64, current_a: f64) -> RintPoint {
    RintPoint { voltage_v: ocv_v - resistance_ohm * current_a, loss_w: resistance_ohm * current_a * current_a }
}

/// The pulse models' elements (string values): figure 12, or figure 11 with
/// `rc_ohm` = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcBranch {
    /// Series resistance Re (Ohm).
    pub re_ohm: f64,
    /// Resistance Rt parallel to the capacitor branch (Ohm), > 0.
    pub rt_ohm: f64,
    /// Charge resistor Rc in series with the capacitor (Ohm), >= 0.
    pub rc_ohm: f64,
    /// Capacitance C (F), > 0.
    pub c_f: f64,
}

/// The pulse circuit at one operating point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RcPoint {
    /// Terminal voltage v (V).
    pub voltage_v: f64,
    /// Voltage vp across the parallel pair (V).
    pub parallel_v: f64,
    /// Capacitor current iC = C dvC/dt (A).
    pub capacitor_current_a: f64,
    /// Dissipated power Re i^2 + vp^2 / Rt + Rc iC^2 (W).
    pub loss_w: f64,
}

impl RcBranch {
    /// tau = C (Rt + Rc): with i held, iC = (Rt i - vC) / (Rt + Rc) = C dvC/dt
    /// (Kirchhoff's current law, see the module header).
    #[inline]
    pub fn time_constant_s(&self) -> f64 {
        self.c_f * (self.rt_ohm + self.rc_ohm)
    }

    /// The resistance a current step sees before the capacitor moves:
    /// Re + Rt Rc / (Rt + Rc) (Re in series with Rt parallel to Rc).
    #[inline]
    pub fn instantaneous_resistance_ohm(&self) -> f64 {
        self.re_ohm + self.rt_ohm * self.rc_ohm / (self.rt_ohm + self.rc_ohm)
    }

    /// The circuit at current `current_a` and capacitor voltage `vc_v`
    /// (equations in the module header).
    #[inline]
    pub fn evaluate(&self, ocv_v: f64, current_a: f64, vc_v: f64) -> RcPoint {
        let (re, rt, rc) = (self.re_ohm, self.rt_ohm, self.rc_ohm);
        let sum = rt + rc;
        // KCL at the parallel node: vp = Rt (Rc i + vC) / (Rt + Rc).
        let parallel_v = rt * (rc * current_a + vc_v) / sum;
        // iC = (vp - vC) / Rc = (Rt i - vC) / (Rt + Rc).
        let capacitor_current_a = (rt * current_a - vc_v) / sum;
        // KVL around the loop: v = V0 - Re i - vp.
        let voltage_v = ocv_v - re * current_a - parallel_v;
        // Joule's law in Re, Rt and Rc.
        let loss_w =
            re * current_a * current_a + parallel_v * parallel_v / rt + rc * capacitor_current_a * capacitor_current_a;
        RcPoint { voltage_v, parallel_v, capacitor_current_a, loss_w }
    }

    /// The capacitor voltage after `duration_s` at the constant current
    /// `current_a` with the elements held: the solution of
    /// C (Rt + Rc) dvC/dt = Rt i - vC, vC(t) = Rt i + (vC0 - Rt i) exp(-t / tau).
    #[inline]
    pub fn capacitor_voltage_after(&self, vc_v: f64, current_a: f64, duration_s: f64) -> f64 {
        capacitor_voltage_over(self, self, vc_v, current_a, duration_s)
    }
}

/// The capacitor voltage after `duration_s` at the held current `current_a`
/// while Rt moves linearly in time from its value in `start` to that in `end`
/// (as it does while V0 moves linearly with the SOC inside a table segment;
/// C and Rc are constants). With S(t) = Rt(t) + Rc = S0 + sigma t, the branch
/// is C S dvC/dt = (S - Rc) i - vC, a linear ODE whose exact solution
/// (variation of constants, the integrating factor exp(A(t)) with
/// A(t) = integral of dt / (C S) = ln(S(t) / S0) / (C sigma), and the
/// substitution u = S(s) in the forcing integral) is
///   vC(h) = E vC0 + i [ (S(h) - S0 E) / (1 + C sigma) - Rc (1 - E) ],
///   E = exp(-A(h)) = (S0 / S(h))^(1 / (C sigma)).
/// With sigma = 0 it is the constant-element solution
/// vC(h) = E vC0 + Rt i (1 - E), E = exp(-h / (C (Rt + Rc))).
#[inline]
pub fn capacitor_voltage_over(start: &RcBranch, end: &RcBranch, vc_v: f64, current_a: f64, duration_s: f64) -> f64 {
    let (h, c) = (duration_s, start.c_f);
    let s0 = start.rt_ohm + start.rc_ohm;
    let s1 = end.rt_ohm + end.rc_ohm;
    // A(h) = h ln(S1 / S0) / (C (S1 - S0)) = h / (C S0) * ln(1 + d) / d, d = S1 / S0 - 1,
    // written so that it stays exact as d -> 0 (where ln(1 + d) / d -> 1 - d / 2).
    let d = (s1 - s0) / s0;
    let log_ratio = if d.abs() < 1e-12 { 1.0 - 0.5 * d } else { d.ln_1p() / d };
    let e = (-h / (c * s0) * log_ratio).exp();
    // C sigma = C (S1 - S0) / h.
    let c_sigma = c * (s1 - s0) / h;
    e * vc_v + current_a * ((s1 - s0 * e) / (1.0 + c_sigma) - start.rc_ohm * (1.0 - e))
}

/// The window the pulse battery with current limits keeps to (string values).
#[derive(Clone, Copy, Debug)]
pub struct Window {
    /// Lowest terminal voltage (V).
    pub v_min: f64,
    /// Highest terminal voltage (V).
    pub v_max: f64,
    pub soc_min: f64,
    pub soc_max: f64,
    /// The time over which the limits hold (s), > 0: the coming
    /// communication step.
    pub horizon_s: f64,
}

/// The present largest discharge and charge currents (A, both >= 0).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Limits {
    pub max_discharge_a: f64,
    pub max_charge_a: f64,
}

/// The relative width of the current bracket at which the root search stops.
const LIMIT_TOLERANCE: f64 = 1e-13;
/// Iterations of the root search; the Illinois method converges
/// superlinearly, so this is never reached on a smooth stretch.
const LIMIT_ITERATIONS: usize = 100;

/// The largest `x` in [0, cap] with `margin(x) >= 0`, for a margin that
/// falls with `x`: 0 if the margin is already negative at 0, `cap` if it is
/// still positive there, else the root, by the Illinois variant of regula
/// falsi (M. Dowell and P. Jarratt, "A modified regula falsi method for
/// computing the root of an equation", BIT 11, 1971, pp. 168-174): false
/// position, halving the value kept at an end that stays twice. Allocation-free.
fn largest_within(margin: impl Fn(f64) -> f64, cap: f64) -> f64 {
    if cap <= 0.0 {
        return 0.0;
    }
    let (mut lo, mut m_lo) = (0.0, margin(0.0));
    if m_lo <= 0.0 {
        return 0.0;
    }
    let (mut hi, mut m_hi) = (cap, margin(cap));
    if m_hi >= 0.0 {
        return cap;
    }
    // Which end was kept last time (-1 lo, +1 hi), for the Illinois halving.
    let mut side = 0;
    for _ in 0..LIMIT_ITERATIONS {
        let x = (lo * m_hi - hi * m_lo) / (m_hi - m_lo);
        let m = margin(x);
        if m == 0.0 {
            return x;
        }
        if m > 0.0 {
            lo = x;
            m_lo = m;
            if side == 1 {
                m_hi *= 0.5;
            }
            side = 1;
        } else {
            hi = x;
            m_hi = m;
            if side == -1 {
                m_lo *= 0.5;
            }
            side = -1;
        }
        if hi - lo <= LIMIT_TOLERANCE * hi {
            break;
        }
    }
    lo
}

/// The present current limits of a pulse battery (PulseBatteryLimits).
///
/// `at_soc(soc)` gives the string's OCV and circuit elements at that SOC
/// (the temperature held); `soc`, `vc_v` are the present states; `charge_c`
/// is the string's charge capacity. For a current i held over the horizon h:
/// - the SOC at the end is soc - i h / Q (coulomb counting, exact);
/// - the capacitor voltage at the end is the exact solution of the RC
///   branch with Rt moving linearly from its value now to its value at the
///   end SOC ([`capacitor_voltage_over`]; with the elements held it is
///   vC(h) = Rt i + (vC0 - Rt i) exp(-h / tau));
/// - the terminal voltage at the end is the circuit at the end SOC with vC(h).
///
/// Over the horizon the terminal voltage is the sum of a V0 that moves
/// linearly with time inside a table segment and an exponential, so its
/// extreme lies at one end: the limit keeps both the voltage at the start
/// (right after the current is applied, v = V0 - Rt vC0 / (Rt + Rc) -
/// R_inst i) and at the end within [v_min, v_max]. The SOC limit is the
/// current that takes the SOC to soc_min (soc_max) in exactly h. Each limit
/// is the largest current meeting all three, >= 0 (0 at empty or full).
pub fn current_limits(
    at_soc: impl Fn(f64) -> (f64, RcBranch),
    soc: f64,
    vc_v: f64,
    charge_c: f64,
    w: &Window,
) -> Limits {
    let h = w.horizon_s;
    let (ocv_now, now) = at_soc(soc);
    // Voltage right after a step to current i: v(0+) = v_rest - R_inst i.
    let rest_v = ocv_now - now.rt_ohm * vc_v / (now.rt_ohm + now.rc_ohm);
    let r_inst = now.instantaneous_resistance_ohm();
    let end_voltage = |current_a: f64| {
        let soc_end = (soc - current_a * h / charge_c).clamp(0.0, 1.0);
        let (ocv_end, end) = at_soc(soc_end);
        let vc_end = capacitor_voltage_over(&now, &end, vc_v, current_a, h);
        end.evaluate(ocv_end, current_a, vc_end).voltage_v
    };
    // Discharge: current x >= 0, margin v - v_min falling with x.
    let soc_cap = (soc - w.soc_min) * charge_c / h;
    let start_cap = (rest_v - w.v_min) / r_inst;
    let max_discharge_a = largest_within(|x| end_voltage(x) - w.v_min, soc_cap.min(start_cap));
    // Charge: current -x, margin v_max - v falling with x.
    let soc_cap = (w.soc_max - soc) * charge_c / h;
    let start_cap = (w.v_max - rest_v) / r_inst;
    let max_charge_a = largest_within(|x| w.v_max - end_voltage(-x), soc_cap.min(start_cap));
    Limits { max_discharge_a, max_charge_a }
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: RcBranch = RcBranch { re_ohm: 0.05, rt_ohm: 0.04, rc_ohm: 0.01, c_f: 500.0 };

    #[test]
    fn figure_10_is_ohms_law_behind_the_ocv() {
        let p = rint(600.0, 0.1, 50.0);
        assert_eq!(p.voltage_v, 595.0);
        assert_eq!(p.loss_w, 250.0);
        assert_eq!(rint(600.0, 0.1, -50.0).voltage_v, 605.0);
    }

    #[test]
    fn the_node_and_loop_equations_hold() {
        let (ocv, i, vc) = (620.0, 80.0, 1.5);
        let p = B.evaluate(ocv, i, vc);
        // KCL: the Rt current plus the capacitor current is the string current.
        let i_rt = p.parallel_v / B.rt_ohm;
        assert!((i_rt + p.capacitor_current_a - i).abs() < 1e-12);
        // The capacitor branch: vp = vC + Rc iC.
        assert!((p.parallel_v - (vc + B.rc_ohm * p.capacitor_current_a)).abs() < 1e-12);
        // KVL.
        assert!((p.voltage_v - (ocv - B.re_ohm * i - p.parallel_v)).abs() < 1e-12);
        // Joule.
        let joule = B.re_ohm * i * i + B.rt_ohm * i_rt * i_rt + B.rc_ohm * p.capacitor_current_a.powi(2);
        assert!((p.loss_w - joule).abs() < 1e-9);
    }

    #[test]
    fn without_a_charge_resistor_the_capacitor_sits_across_rt() {
        let b = RcBranch { rc_ohm: 0.0, ..B };
        let p = b.evaluate(600.0, 100.0, 2.0);
        assert_eq!(p.parallel_v, 2.0);
        assert!((p.capacitor_current_a - (100.0 - 2.0 / 0.04)).abs() < 1e-12);
        assert_eq!(b.instantaneous_resistance_ohm(), 0.05);
        assert_eq!(b.time_constant_s(), 20.0);
        assert!((B.time_constant_s() - 25.0).abs() < 1e-12);
        assert!((B.instantaneous_resistance_ohm() - (0.05 + 0.04 * 0.01 / 0.05)).abs() < 1e-15);
    }

    #[test]
    fn at_rest_and_in_steady_state_the_capacitor_carries_nothing() {
        assert_eq!(B.evaluate(600.0, 0.0, 0.0).voltage_v, 600.0);
        // Steady state under i: vC = Rt i, no capacitor current, v = V0 - (Re + Rt) i.
        let p = B.evaluate(600.0, 100.0, 4.0);
        assert!(p.capacitor_current_a.abs() < 1e-12);
        assert!((p.voltage_v - (600.0 - 0.09 * 100.0)).abs() < 1e-12);
        assert!((B.capacitor_voltage_after(0.0, 100.0, 1e6) - 4.0).abs() < 1e-12);
        assert!((B.capacitor_voltage_after(0.0, 100.0, 25.0) - 4.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-12);
    }

    #[test]
    fn the_drifting_branch_solution_matches_a_fine_integration() {
        // Rt rising linearly by 5 % over the step; the ODE integrated with
        // 20000 RK4 steps as the reference.
        let (start, end) = (B, RcBranch { rt_ohm: 0.042, ..B });
        let (vc0, i, h) = (1.0, 300.0, 2.0);
        let f = |t: f64, v: f64| {
            let rt = start.rt_ohm + (end.rt_ohm - start.rt_ohm) * t / h;
            (rt * i - v) / (B.c_f * (rt + B.rc_ohm))
        };
        let n = 20_000;
        let dt = h / n as f64;
        let mut v = vc0;
        for k in 0..n {
            let t = k as f64 * dt;
            let k1 = f(t, v);
            let k2 = f(t + dt / 2.0, v + dt / 2.0 * k1);
            let k3 = f(t + dt / 2.0, v + dt / 2.0 * k2);
            let k4 = f(t + dt, v + dt * k3);
            v += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let predicted = capacitor_voltage_over(&start, &end, vc0, i, h);
        // Exact for a linear Rt(t): only the reference's own error is left.
        assert!((predicted - v).abs() < 1e-13, "{predicted} vs {v}");
        // Held elements: the plain exponential.
        let held = capacitor_voltage_over(&B, &B, vc0, i, h);
        assert!((held - B.capacitor_voltage_after(vc0, i, h)).abs() < 1e-15);
        assert!((held - (12.0 + (1.0 - 12.0) * (-h / 25.0f64).exp())).abs() < 1e-12);
    }

    #[test]
    fn the_illinois_search_finds_the_root_and_respects_the_cap() {
        let root = largest_within(|x| 2.0 - x * x, 10.0);
        assert!((root - 2f64.sqrt()).abs() < 1e-12, "{root}");
        let kinked = largest_within(|x| if x < 1.0 { 3.0 - x } else { 2.0 - 5.0 * (x - 1.0) }, 10.0);
        assert!((kinked - 1.4).abs() < 1e-12, "{kinked}");
        assert_eq!(largest_within(|x| 5.0 - x, 2.0), 2.0);
        assert_eq!(largest_within(|x| -1.0 - x, 2.0), 0.0);
        assert_eq!(largest_within(|x| 5.0 - x, -1.0), 0.0);
    }

    fn window() -> Window {
        Window { v_min: 500.0, v_max: 700.0, soc_min: 0.0, soc_max: 1.0, horizon_s: 1.0 }
    }

    /// A linear OCV 560 + 100 soc V and the fixed branch B.
    fn linear(soc: f64) -> (f64, RcBranch) {
        (560.0 + 100.0 * soc, B)
    }

    #[test]
    fn with_fixed_elements_the_limits_meet_the_closed_form() {
        let q = 180_000.0;
        let (soc, vc, w) = (0.5, 0.0, window());
        let l = current_limits(linear, soc, vc, q, &w);
        // End voltage, linear in i: 610 - 100 i h / q - Re i - vp(h) with
        // vp = Rt (Rc i + vC(h)) / (Rt + Rc), vC(h) = Rt i (1 - a), a = exp(-h / tau).
        let a = (-1.0f64 / 25.0).exp();
        let slope = 100.0 / q + B.re_ohm + B.rt_ohm * (B.rc_ohm + B.rt_ohm * (1.0 - a)) / (B.rt_ohm + B.rc_ohm);
        assert!((l.max_discharge_a - 110.0 / slope).abs() < 1e-9 * l.max_discharge_a, "{l:?}");
        assert!((l.max_charge_a - 90.0 / slope).abs() < 1e-9 * l.max_charge_a, "{l:?}");
        // At full the charge limit is 0, at empty the discharge limit.
        assert_eq!(current_limits(linear, 1.0, vc, q, &w).max_charge_a, 0.0);
        assert_eq!(current_limits(linear, 0.0, vc, q, &w).max_discharge_a, 0.0);
    }

    #[test]
    fn the_soc_limit_takes_the_soc_to_its_limit_over_the_horizon() {
        let q = 100.0;
        let w = Window { soc_min: 0.45, soc_max: 0.52, ..window() };
        let l = current_limits(linear, 0.5, 0.0, q, &w);
        assert!((l.max_discharge_a - 5.0).abs() < 1e-12, "{l:?}");
        assert!((l.max_charge_a - 2.0).abs() < 1e-12, "{l:?}");
        let w = Window { soc_min: 0.55, ..w };
        assert_eq!(current_limits(linear, 0.5, 0.0, q, &w).max_discharge_a, 0.0);
    }

    #[test]
    fn a_charged_capacitor_makes_the_start_of_the_horizon_bind() {
        // After a heavy discharge the capacitor holds vC = 80 V (the steady
        // state of 2000 A): a smaller current lets it relax, so the voltage is
        // lowest right at the start.
        let q = 1e9;
        let w = Window { horizon_s: 50.0, ..window() };
        let vc = 80.0;
        let l = current_limits(linear, 0.5, vc, q, &w);
        let (ocv, b) = linear(0.5);
        let start = b.evaluate(ocv, l.max_discharge_a, vc).voltage_v;
        assert!((start - w.v_min).abs() < 1e-9, "{start}");
        let end = b.evaluate(ocv, l.max_discharge_a, b.capacitor_voltage_after(vc, l.max_discharge_a, 50.0));
        assert!(end.voltage_v > w.v_min);
    }
}
