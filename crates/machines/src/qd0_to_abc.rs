//! Inverse Reference Frame Transformation: qd0 to abc (IMPACT Toolbox
//! v3.00, IMPACT summary section 3, "Miscellaneous"): the inverse of Park's
//! transformation, from a qd0 frame at a given angle back to the stator's
//! fixed abc frame. Equations in [`crate::park`].

use fmu_runtime::block_variables;
use fmu_runtime::{Block, DefaultExperiment, Documentation};

use crate::park::{self, Qd0};

block_variables! {
    /// Inverse Park's transformation: qd0 components at a given angle to three phase quantities.
    pub struct Qd0ToAbc {
        /// q component (any unit: a voltage, a current, a flux linkage; the transformation is linear)
        #[input(name = "q", unit = "1")]
        q: f64 = 0.0,
        /// d component, in the unit of q
        #[input(name = "d", unit = "1")]
        d: f64 = 0.0,
        /// Zero-sequence component, in the unit of q
        #[input(name = "zero", unit = "1")]
        zero: f64 = 0.0,
        /// Angle of the q axis from the phase a axis, any real value
        #[input(name = "angle", unit = "rad", display_unit = "deg")]
        angle_rad: f64 = 0.0,

        /// Phase a, q cos θ + d sin θ + zero
        #[output(name = "a", unit = "1")]
        #[depends(q, d, zero, angle_rad)]
        a: f64 = 0.0,
        /// Phase b, q cos(θ - 2π/3) + d sin(θ - 2π/3) + zero
        #[output(name = "b", unit = "1")]
        #[depends(q, d, zero, angle_rad)]
        b: f64 = 0.0,
        /// Phase c, q cos(θ + 2π/3) + d sin(θ + 2π/3) + zero
        #[output(name = "c", unit = "1")]
        #[depends(q, d, zero, angle_rad)]
        c: f64 = 0.0,
    }
}

impl Block for Qd0ToAbc {
    const IDENTIFIER: &'static str = "Qd0ToAbc";
    const DESCRIPTION: &'static str =
        "Inverse reference frame transformation qd0 to abc (inverse Park's transformation) at a given angle";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Inverse Reference Frame Transformation: qdO to abc",
        purpose: "Transforms qd0 components at the angle given back to the three phase quantities of the stator's \
            fixed abc frame (the inverse of Park's transformation, Krause's convention with the 2/3 factor in the \
            forward direction, so q = amplitude, d = 0, zero = 0 gives a balanced set of that peak amplitude with \
            phase a at the angle). AbcToQd0 is its exact inverse.",
        equations: &[park::EQ_PARK_INVERSE, park::EQ_SHIFTED_ANGLES],
        default_data: "No parameters: a transformation.",
        limitations: crate::abc_to_qd0::LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn outputs(&mut self, _time: f64, _: &()) {
        // Krause 2002, section 3.3 (K_s^-1), in crate::park.
        let abc = park::qd0_to_abc(Qd0 { q: self.q, d: self.d, zero: self.zero }, self.angle_rad);
        self.a = abc.a;
        self.b = abc.b;
        self.c = abc.c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Harness;
    use std::f64::consts::PI;

    #[test]
    fn q_alone_is_a_balanced_set_with_phase_a_at_the_angle() {
        let mut t = Harness::<Qd0ToAbc>::init(&[("q", 100.0)]);
        for k in 0..40 {
            let theta = 0.3 * k as f64 - 4.0;
            t.set("angle", theta);
            assert!((t.get("a") - 100.0 * theta.cos()).abs() < 1e-12);
            assert!((t.get("b") - 100.0 * (theta - 2.0 * PI / 3.0).cos()).abs() < 1e-12);
            assert!((t.get("c") - 100.0 * (theta + 2.0 * PI / 3.0).cos()).abs() < 1e-12);
        }
        t.set("zero", 5.0);
        t.set("q", 0.0);
        for name in ["a", "b", "c"] {
            assert_eq!(t.get(name), 5.0);
        }
    }

    #[test]
    fn the_declaration_is_valid_without_states() {
        assert!(fmu_runtime::describe::<Qd0ToAbc>().unwrap().states.is_empty());
    }
}
