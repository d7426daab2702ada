//! A small block used only by this crate's unit tests, so that the XML
//! writer and the renderer are tested on every kind of variable without
//! waiting for a library: two states (one `exact`, one `approx`), every
//! causality, every type, text that needs escaping.

use fmu_runtime::variables::{Initial, Variability};
use fmu_runtime::{
    Block, BlockEntry, BlockError, DefaultExperiment, Documentation, Equation, Resource, Resources, block_variables,
    entry,
};

use crate::libraries::Library;

block_variables! {
    pub struct TwoLags {
        /// Input <signal> & "drive"
        #[input(name = "u", unit = "1")]
        u: f64 = 0.5,
        /// Enables the lags
        #[input(name = "enable")]
        enable: bool = true,
        /// Time constant
        #[parameter(name = "timeConstant", unit = "s", min = 1e-9, max = 1e3)]
        time_constant_s: f64 = 0.25,
        /// Number of lags used
        #[parameter(name = "order", min = 1.0, max = 2.0)]
        order: i32 = 2,
        /// Data file
        #[parameter(name = "tableFile")]
        table_file: String = "map's.csv",
        /// Inverse time constant
        #[calculated_parameter(name = "rate", unit = "1/s")]
        rate: f64 = 4.0,
        /// First lag
        #[output(name = "y1", unit = "rad/s", display_unit = "rpm")]
        #[depends(y1)]
        y1: f64 = 0.0,
        /// Derivative of y1
        #[local(name = "der(y1)", unit = "rad/s2", derivative_of = "y1")]
        der_y1: f64 = 0.0,
        /// Second lag, guessed
        #[output(name = "y2", unit = "rad/s", initial = Some(Initial::Approx))]
        #[depends(y2, u)]
        y2: f64 = 1.0,
        /// Derivative of y2
        #[local(name = "der(y2)", unit = "rad/s2", derivative_of = "y2")]
        der_y2: f64 = 0.0,
        /// Steps taken
        #[output(name = "count", variability = Some(Variability::Discrete))]
        count: i32 = 0,
        /// Stays at its start (exact output, not an initial unknown)
        #[output(name = "lag.state", unit = "rad", initial = Some(Initial::Exact))]
        angle: f64 = 1e-7,
    }
}

impl Block for TwoLags {
    const IDENTIFIER: &'static str = "TwoLags";
    const DESCRIPTION: &'static str = "Two first-order lags (fmu-pack test block)";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "Test <block>",
        purpose: "Tests the packaging tool.\n\nSecond paragraph.",
        equations: &[Equation { text: "dy/dt = (u - y) / T", source: "definition" }],
        default_data: "T = 0.25 s",
        limitations: "None & none.",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 0.01 };
    const RESOURCES: &'static [Resource] = &[Resource { file_name: "map.csv", contents: "x,y\n0,1\n" }];
    type Tables = ();

    fn load_tables(&self, _: &Resources<'_>) -> Result<(), BlockError> {
        Ok(())
    }

    fn derivatives(&mut self, _t: f64, _: &()) {
        self.der_y1 = (self.u - self.y1) * self.rate;
        self.der_y2 = (self.y1 - self.y2) * self.rate;
    }

    fn outputs(&mut self, _t: f64, _: &()) {}
}

pub const BLOCKS: &[BlockEntry] = &[entry::<TwoLags>()];

pub const LIBRARIES: &[Library] = &[Library { name: "testlib", blocks: BLOCKS, cdylib_package: "testlib-fmu" }];

pub fn info() -> fmu_runtime::ModelInfo {
    fmu_runtime::describe::<TwoLags>().expect("the test block's declaration resolves")
}
