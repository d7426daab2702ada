//! The floor of the step-cost benchmark: the least a step can
//! cost through this runtime. `BenchPassThrough` copies two Real inputs to
//! two Real outputs and has no states, no tables and no parameters, so every
//! nanosecond `fmi2SetReal` + `fmi2DoStep` + `fmi2GetReal` take on it is
//! the runtime's own (guard, value-reference and finiteness checks, step
//! continuity, output refresh) and the C ABI's.
//!
//! Built only for `tools/fmu-bench`: it is in no library's `BLOCKS`, so
//! fmu-pack never packages it and the generic tests never see it. The C
//! fixture `tools/fmu-bench/c/passthrough_fmu.c` is the same pass-through
//! written by hand in C, with the same checks, for the floor's target.

use fmu_runtime::{Block, BlockEntry, BlockError, DefaultExperiment, Documentation, Equation, Resources};
use fmu_runtime::{block_variables, entry};

block_variables! {
    /// Two Real inputs copied to two Real outputs.
    pub struct BenchPassThrough {
        /// First input
        #[input(name = "u1", unit = "1")]
        u1: f64 = 0.0,
        /// Second input
        #[input(name = "u2", unit = "1")]
        u2: f64 = 0.0,
        /// First output, equal to u1
        #[output(name = "y1", unit = "1")]
        #[depends(u1)]
        y1: f64 = 0.0,
        /// Second output, equal to u2
        #[output(name = "y2", unit = "1")]
        #[depends(u2)]
        y2: f64 = 0.0,
    }
}

const EQ_PASS: Equation = Equation { text: "y1 = u1; y2 = u2", source: "definition (benchmark pass-through)" };

impl Block for BenchPassThrough {
    const IDENTIFIER: &'static str = "BenchPassThrough";
    const DESCRIPTION: &'static str = "Benchmark floor: two Real inputs copied to two Real outputs";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "(none: benchmark fixture)",
        purpose: "The cheapest possible block, to measure the runtime's own cost per step.",
        equations: &[EQ_PASS],
        default_data: "none",
        limitations: "none",
    };
    /// 1e5 steps per run, so that a benchmark repetition needs few instances.
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 100.0, step_size: 1e-3 };

    type Tables = ();

    fn load_tables(&self, _resources: &Resources<'_>) -> Result<(), BlockError> {
        Ok(())
    }

    fn outputs(&mut self, _time: f64, _tables: &()) {
        // Definition of the pass-through.
        self.y1 = self.u1;
        self.y2 = self.u2;
    }
}

/// The floor as a one-block library, for the direct bench and the tests.
pub const BLOCKS: &[BlockEntry] = &[entry::<BenchPassThrough>()];

fmu_runtime::export_fmi2!(BLOCKS);

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_runtime::{Instance, Model, NoLog};

    #[test]
    fn the_declaration_is_valid_and_has_the_c_fixtures_value_references() {
        let info = fmu_runtime::describe::<BenchPassThrough>().unwrap();
        let names: Vec<_> = info.variables.iter().map(|v| (v.value_reference, v.spec.name)).collect();
        // passthrough_fmu.c uses the same value references.
        assert_eq!(names, [(0, "u1"), (1, "u2"), (2, "y1"), (3, "y2")]);
        assert!(info.states.is_empty());
    }

    #[test]
    fn outputs_equal_the_inputs_after_every_step() {
        let mut i = Instance::<BenchPassThrough>::new(std::env::temp_dir()).unwrap();
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
        let mut y = [0.0; 2];
        for k in 0..100 {
            let u = [k as f64 * 0.5, -(k as f64)];
            i.set_real(&[0, 1], &u).unwrap();
            i.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog).unwrap();
            i.get_real(&[2, 3], &mut y).unwrap();
            assert_eq!(y, u);
        }
    }
}
