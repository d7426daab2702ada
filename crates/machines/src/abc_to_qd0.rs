//! Reference Frame Transformation: abc to qd0 (IMPACT Toolbox v3.00 summary,
//! section 3, "Miscellaneous"): Park's transformation of three stator
//! quantities from the fixed abc frame of the stator to a qd0 frame at a
//! given angle (the rotor's, for the rotor reference frame). Equations in
//! [`crate::park`], shared with Qd0ToAbc, VoltageSource3Ph and InductionDynamic.

use fmu_runtime::block_variables;
use fmu_runtime::{Block, DefaultExperiment, Documentation};

use crate::park::{self, Abc};

block_variables! {
    /// Park's transformation: three phase quantities to the qd0 frame at a given angle.
    pub struct AbcToQd0 {
        /// Phase a quantity (any unit: a voltage, a current, a flux linkage; the transformation is linear)
        #[input(name = "a", unit = "1")]
        a: f64 = 0.0,
        /// Phase b quantity, in the unit of a
        #[input(name = "b", unit = "1")]
        b: f64 = 0.0,
        /// Phase c quantity, in the unit of a
        #[input(name = "c", unit = "1")]
        c: f64 = 0.0,
        /// Angle of the q axis from the phase a axis (the rotor's electrical angle for the rotor frame), any real value
        #[input(name = "angle", unit = "rad", display_unit = "deg")]
        angle_rad: f64 = 0.0,

        /// q component, 2/3 [a cos θ + b cos(θ - 2π/3) + c cos(θ + 2π/3)] (a balanced set's peak value)
        #[output(name = "q", unit = "1")]
        #[depends(a, b, c, angle_rad)]
        q: f64 = 0.0,
        /// d component, 2/3 [a sin θ + b sin(θ - 2π/3) + c sin(θ + 2π/3)]
        #[output(name = "d", unit = "1")]
        #[depends(a, b, c, angle_rad)]
        d: f64 = 0.0,
        /// Zero-sequence component, (a + b + c) / 3
        #[output(name = "zero", unit = "1")]
        #[depends(a, b, c)]
        zero: f64 = 0.0,
    }
}

pub const LIMITATIONS: &str = "The ports carry no physical unit (declared \"1\"): the block transforms whatever \
    three-phase quantity it is given, and q, d and zero are in the unit of a, b and c. The angle is taken as \
    it is at each communication point (no interpolation between points).";

impl Block for AbcToQd0 {
    const IDENTIFIER: &'static str = "AbcToQd0";
    const DESCRIPTION: &'static str =
        "Reference frame transformation abc to qd0 (Park's transformation, Krause's 2/3 factor) at a given angle";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Reference Frame Transformation: abc to qdO",
        purpose: "Transforms three stator quantities from the fixed abc frame of the stator to the rotating qd0 frame \
            at the angle given (Park's transformation). With the rotor's electrical angle (InductionDynamic's \
            rotor.angle) it gives the rotor reference frame, where InductionDynamic reports iqs and ids; with the \
            angle of a VoltageSource3Ph it gives the synchronously rotating frame, where a balanced set is q = \
            amplitude, d = 0. Krause's convention with the 2/3 factor: qd magnitudes are peak phase values. \
            Qd0ToAbc is its exact inverse.",
        equations: &[park::EQ_PARK, park::EQ_SHIFTED_ANGLES],
        default_data: "No parameters: a transformation.",
        limitations: LIMITATIONS,
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment = crate::DEFAULT_EXPERIMENT;

    fmu_runtime::no_tables!();

    fn outputs(&mut self, _time: f64, _: &()) {
        // Krause 2002, section 3.3 (K_s), in crate::park.
        let qd0 = park::abc_to_qd0(Abc { a: self.a, b: self.b, c: self.c }, self.angle_rad);
        self.q = qd0.q;
        self.d = qd0.d;
        self.zero = qd0.zero;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qd0_to_abc::Qd0ToAbc;
    use crate::testing::Harness;
    use std::f64::consts::PI;

    #[test]
    fn the_declaration_is_valid_without_states() {
        let info = fmu_runtime::describe::<AbcToQd0>().unwrap();
        assert!(info.states.is_empty());
        let zero = info.variable("zero").unwrap();
        assert_eq!(zero.depends_on.len(), 3, "zero does not depend on the angle");
    }

    #[test]
    fn a_balanced_set_at_its_angle_is_q_equal_to_the_amplitude() {
        for k in 0..40 {
            let theta = -7.0 + 0.61 * k as f64;
            let amplitude = 325.0;
            let mut t = Harness::<AbcToQd0>::init(&[
                ("a", amplitude * theta.cos()),
                ("b", amplitude * (theta - 2.0 * PI / 3.0).cos()),
                ("c", amplitude * (theta + 2.0 * PI / 3.0).cos()),
                ("angle", theta),
            ]);
            assert!((t.get("q") - amplitude).abs() < 1e-12 * amplitude);
            assert!(t.get("d").abs() < 1e-12 * amplitude && t.get("zero").abs() < 1e-12 * amplitude);
            t.step(0.01);
            assert!((t.get("q") - amplitude).abs() < 1e-12 * amplitude);
        }
    }

    #[test]
    fn through_qd0_to_abc_and_back_is_the_identity() {
        let mut forward = Harness::<AbcToQd0>::init(&[]);
        let mut inverse = Harness::<Qd0ToAbc>::init(&[]);
        for k in 0..200 {
            let x = k as f64;
            let (a, b, c, theta) = (100.0 * (0.3 * x).sin(), -50.0 + x, 70.0 * (0.7 * x).cos(), 0.37 * x - 30.0);
            for (name, value) in [("a", a), ("b", b), ("c", c), ("angle", theta)] {
                forward.set(name, value);
            }
            for name in ["q", "d", "zero"] {
                let value = forward.get(name);
                inverse.set(name, value);
            }
            inverse.set("angle", theta);
            for (name, value) in [("a", a), ("b", b), ("c", c)] {
                assert!((inverse.get(name) - value).abs() <= 1e-12 * value.abs().max(1.0), "{name}");
            }
        }
    }
}
