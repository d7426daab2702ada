//! The integrator of the co-simulation step: the classical fourth-order
//! Runge-Kutta method with a fixed internal step (Hairer, Norsett & Wanner,
//! "Solving Ordinary Differential Equations I", 2nd ed., section II.1,
//! table 1.2). Inputs are held constant over the communication step.
//!
//! A communication step `[t, t + h]` is cut into sub-steps no longer than
//! the block's `integrator.maxStep`; sub-step `k` starts at `t + k * h_int`
//! (computed, never accumulated, so time does not drift) and the last one is
//! the partial remainder, so the step lands exactly on `t + h`.
//! After each sub-step every state is clamped to its declared `[min, max]`:
//! that is how limited integrators (a throttle lag held to 0..1, a fuel mass
//! that never goes negative) are expressed, as in Simulink's limited
//! Integrator block.

use crate::block::Block;
use crate::variables::VarType;

/// The FMI name of the parameter that bounds the internal step. Every block
/// with states declares it (ARCHITECTURE.md); without it a communication
/// step is one RK4 step.
pub const MAX_STEP_PARAMETER: &str = "integrator.maxStep";

/// The value reference of block `B`'s Real [`MAX_STEP_PARAMETER`], if it
/// declares one.
pub fn max_step_vr<B: Block>() -> Option<usize> {
    B::VARIABLES.iter().position(|v| v.spec.name == MAX_STEP_PARAMETER && v.field.var_type() == VarType::Real)
}

/// Scratch space for RK4, allocated once per instance.
pub struct Rk4 {
    /// (state, derivative) indices into the variable table.
    states: Vec<(usize, usize)>,
    x0: Vec<f64>,
    k: [Vec<f64>; 4],
}

/// Sub-steps shorter than this fraction of the step are merged into the
/// previous one instead of being taken on their own.
const REMAINDER_TOLERANCE: f64 = 1e-9;

impl Rk4 {
    pub fn new(states: Vec<(usize, usize)>) -> Self {
        let n = states.len();
        Rk4 { states, x0: vec![0.0; n], k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]] }
    }

    /// Number of continuous states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The number of internal sub-steps that a step of `h` takes.
    #[inline]
    pub fn sub_steps(h: f64, max_step: f64) -> u64 {
        let ratio = h / max_step;
        let n = ratio.ceil();
        // A ratio just above an integer by rounding is that integer.
        let n = if n - ratio > 1.0 - REMAINDER_TOLERANCE { n - 1.0 } else { n };
        (n as u64).max(1)
    }

    /// Integrates the block's states from `t` over `h`, inputs held.
    pub fn integrate<B: Block>(&mut self, block: &mut B, tables: &B::Tables, t: f64, h: f64, max_step: f64) {
        if self.states.is_empty() {
            return;
        }
        let max_step = if max_step > 0.0 && max_step.is_finite() { max_step.min(h) } else { h };
        let n = Self::sub_steps(h, max_step);
        let end = t + h;
        for k in 0..n {
            let t_k = t + k as f64 * max_step;
            let t_next = if k + 1 == n { end } else { t + (k + 1) as f64 * max_step };
            self.step(block, tables, t_k, t_next - t_k);
        }
    }

    fn step<B: Block>(&mut self, block: &mut B, tables: &B::Tables, t: f64, h: f64) {
        let vars = B::VARIABLES;
        // States and derivatives are Real (checked by describe).
        let read = |block: &B, i: usize| block.real_field(i);
        let write = |block: &mut B, i: usize, x: f64| block.set_real_field(i, x);
        for (j, &(s, _)) in self.states.iter().enumerate() {
            self.x0[j] = read(block, s);
        }
        // Stage c_i, weight a_i of the previous slope, for stages 2..4.
        const STAGES: [(f64, f64); 3] = [(0.5, 0.5), (0.5, 0.5), (1.0, 1.0)];
        block.derivatives(t, tables);
        for (j, &(_, d)) in self.states.iter().enumerate() {
            self.k[0][j] = read(block, d);
        }
        for (stage, &(c, a)) in STAGES.iter().enumerate() {
            for (j, &(s, _)) in self.states.iter().enumerate() {
                write(block, s, self.x0[j] + a * h * self.k[stage][j]);
            }
            block.derivatives(t + c * h, tables);
            for (j, &(_, d)) in self.states.iter().enumerate() {
                self.k[stage + 1][j] = read(block, d);
            }
        }
        for (j, &(s, _)) in self.states.iter().enumerate() {
            let slope = (self.k[0][j] + 2.0 * self.k[1][j] + 2.0 * self.k[2][j] + self.k[3][j]) / 6.0;
            let spec = &vars[s].spec;
            write(block, s, (self.x0[j] + h * slope).clamp(spec.min, spec.max));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_steps_land_on_the_step() {
        assert_eq!(Rk4::sub_steps(1.0, 0.1), 10);
        assert_eq!(Rk4::sub_steps(1.0, 0.3), 4);
        assert_eq!(Rk4::sub_steps(0.05, 0.1), 1);
        // 0.3 / 0.1 is 2.9999999999999996 in floating point: three sub-steps.
        assert_eq!(Rk4::sub_steps(0.3, 0.1), 3);
        assert_eq!(Rk4::sub_steps(0.1 * 3.0, 0.1), 3);
    }
}
