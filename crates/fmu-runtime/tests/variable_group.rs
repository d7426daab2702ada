//! `variable_group!` spliced into `block_variables!` gives exactly the table
//! of the same fields written out: names, order (value references),
//! attributes, starts, dependencies, and the GUID.

use fmu_runtime::variables::{Start, Variables};
use fmu_runtime::{Block, BlockError, DefaultExperiment, Documentation, Resources, block_variables};

mod family {
    fmu_runtime::variable_group! {
        /// Two parameters every member of the family has.
        pub(crate) group gains {
            /// Gain
            #[parameter(name = "gain", unit = "1", min = 0.0)]
            gain: f64 = 2.0,
            /// Steps
            #[parameter(name = "steps", min = 1.0)]
            steps: i32 = 3,
        }
        impl {
            /// A shared equation over the group's fields.
            pub(crate) fn scaled(&self, x: f64) -> f64 {
                self.gain * x * self.steps as f64
            }
        }
    }

    fmu_runtime::variable_group! {
        /// The output, its description a slot; a run of the block's own
        /// fields goes in between (a second slot); and a nested group.
        pub(crate) group tail(y_doc, between) {
            use crate::family::gains;
            $between
            #[doc = $y_doc]
            #[output(name = "y", unit = "1")]
            #[depends(u)]
            y: f64 = 0.0,
        }
        impl {
            pub(crate) fn update(&mut self) {
                self.y = self.scaled(self.u) + self.offset();
            }
        }
    }
}

block_variables! {
    /// Written with groups.
    pub struct Grouped {
        /// Input
        #[input(name = "u", unit = "1")]
        u: f64 = 0.0,
        use family::tail {
            y_doc: "Output of the grouped block",
            between: {
                /// Offset
                #[parameter(name = "offset", unit = "1")]
                offset_value: f64 = 0.5,
            },
        };
        /// Flag
        #[local(name = "flag")]
        flag: bool = true,
    }
}

impl Grouped {
    fn offset(&self) -> f64 {
        self.offset_value
    }
}

block_variables! {
    /// The same, written out.
    pub struct Flat {
        /// Input
        #[input(name = "u", unit = "1")]
        u: f64 = 0.0,
        /// Gain
        #[parameter(name = "gain", unit = "1", min = 0.0)]
        gain: f64 = 2.0,
        /// Steps
        #[parameter(name = "steps", min = 1.0)]
        steps: i32 = 3,
        /// Offset
        #[parameter(name = "offset", unit = "1")]
        offset_value: f64 = 0.5,
        /// Output of the grouped block
        #[output(name = "y", unit = "1")]
        #[depends(u)]
        y: f64 = 0.0,
        /// Flag
        #[local(name = "flag")]
        flag: bool = true,
    }
}

macro_rules! test_block {
    ($t:ident) => {
        impl Block for $t {
            const IDENTIFIER: &'static str = "Same";
            const DESCRIPTION: &'static str = "test";
            const DOCUMENTATION: Documentation =
                Documentation { impact_name: "-", purpose: "-", equations: &[], default_data: "-", limitations: "-" };
            const DEFAULT_EXPERIMENT: DefaultExperiment =
                DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 };
            type Tables = ();
            fn load_tables(&self, _: &Resources<'_>) -> Result<(), BlockError> {
                Ok(())
            }
            fn outputs(&mut self, _: f64, _: &()) {}
        }
    };
}
test_block!(Grouped);
test_block!(Flat);

#[test]
fn a_grouped_declaration_is_the_flat_one() {
    let (g, f) = (Grouped::VARIABLES, Flat::VARIABLES);
    assert_eq!(g.len(), f.len());
    for (a, b) in g.iter().zip(f.iter()) {
        // A slot's description literal has no doc comment's leading space;
        // descriptions are written trimmed (and are not part of the GUID).
        let trimmed = |mut spec: fmu_runtime::variables::VarSpec| {
            spec.description = spec.description.trim();
            format!("{spec:?}")
        };
        assert_eq!(trimmed(a.spec), trimmed(b.spec));
        assert_eq!(a.start, b.start);
        assert_eq!(a.depends_on, b.depends_on);
        assert_eq!(a.rust_name, b.rust_name);
        assert_eq!(a.field.var_type(), b.field.var_type());
    }
    let names: Vec<_> = g.iter().map(|v| v.spec.name).collect();
    assert_eq!(names, ["u", "gain", "steps", "offset", "y", "flag"]);
    assert_eq!(g[4].spec.description, "Output of the grouped block");
    assert_eq!(g[2].start, Start::Integer(3));
    let (ig, if_) = (fmu_runtime::describe::<Grouped>().unwrap(), fmu_runtime::describe::<Flat>().unwrap());
    assert_eq!(ig.guid, if_.guid);
}

#[test]
fn the_group_equations_are_methods_of_the_block() {
    let mut b = Grouped::from_start_values();
    b.set_settable_real(0, 1.5);
    b.update();
    assert_eq!(b.y, 2.0 * 1.5 * 3.0 + 0.5);
    assert_eq!(b.real_field(4), b.y);
    b.set_settable_real(3, 1.0);
    assert_eq!(b.offset_value, 1.0);
}
