//! A model as the writers read it ([`crate::xml`], [`crate::doc`]): a
//! block's declaration ([`ModelInfo`], whose text is the program's), or a
//! system's container FMU, whose names and texts come from the description
//! file. Borrowed, so that neither needs its text to live for the whole
//! process.

use fmu_runtime::model_info::VariableInfo;
use fmu_runtime::units::{self, Unit};
use fmu_runtime::variables::{self, Causality, Initial, VarType, Variability};
use fmu_runtime::{DefaultExperiment, Equation, ModelInfo, Resource};

/// What `documentation/index.html` says about a model.
#[derive(Clone, Copy, Debug)]
pub struct DocumentationText<'a> {
    /// The block's name in the IMPACT Toolbox v3.00; empty for a system.
    pub impact_name: &'a str,
    pub purpose: &'a str,
    pub equations: &'a [Equation],
    pub default_data: &'a str,
    pub limitations: &'a str,
}

/// A model: a block, or a system as one FMU.
#[derive(Clone, Debug)]
pub struct Model<'a> {
    pub identifier: &'a str,
    pub description: &'a str,
    pub guid: &'a str,
    pub documentation: DocumentationText<'a>,
    pub default_experiment: DefaultExperiment,
    pub resources: &'a [Resource],
    /// In value-reference order.
    pub variables: Vec<Variable<'a>>,
    /// (state, derivative) value references, in state order.
    pub states: &'a [(u32, u32)],
    pub event_indicators: usize,
    /// Per state, the knowns its derivative reads, when measured.
    pub derivative_dependencies: Option<&'a [Vec<u32>]>,
}

/// The declared attributes of a variable (FMI 2.0 section 2.2.7).
#[derive(Clone, Copy, Debug)]
pub struct Spec<'a> {
    pub name: &'a str,
    pub description: &'a str,
    pub causality: Causality,
    pub unit: &'a str,
    pub display_unit: &'a str,
    pub min: f64,
    pub max: f64,
}

/// A start value, typed; a String's text borrowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

/// One variable of a model, its variability and initial resolved.
#[derive(Clone, Copy, Debug)]
pub struct Variable<'a> {
    pub value_reference: u32,
    pub var_type: VarType,
    pub spec: Spec<'a>,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<Start<'a>>,
    /// For a state derivative: the value reference of its state.
    pub derivative_of: Option<u32>,
    /// For an output: the knowns it depends on.
    pub depends_on: &'a [u32],
}

impl<'a> Model<'a> {
    /// A block's declaration.
    pub fn of(info: &'a ModelInfo) -> Model<'a> {
        let d = &info.documentation;
        Model {
            identifier: info.identifier,
            description: info.description,
            guid: &info.guid,
            documentation: DocumentationText {
                impact_name: d.impact_name,
                purpose: d.purpose,
                equations: d.equations,
                default_data: d.default_data,
                limitations: d.limitations,
            },
            default_experiment: info.default_experiment,
            resources: info.resources,
            variables: info.variables.iter().map(Variable::of).collect(),
            states: &info.states,
            event_indicators: info.event_indicators,
            derivative_dependencies: info.derivative_dependencies.as_deref(),
        }
    }

    /// The units the variables use, declared ones only, in first-use order.
    pub fn units(&self) -> Vec<&'static Unit> {
        let mut out: Vec<&'static Unit> = Vec::new();
        for v in &self.variables {
            if let Some(u) = units::find(v.spec.unit)
                && !out.iter().any(|o| o.name == u.name)
            {
                out.push(u);
            }
        }
        out
    }
}

impl<'a> Variable<'a> {
    /// A block's variable.
    pub fn of(v: &'a VariableInfo) -> Variable<'a> {
        let s = &v.spec;
        Variable {
            value_reference: v.value_reference,
            var_type: v.var_type,
            spec: Spec {
                name: s.name,
                description: s.description,
                causality: s.causality,
                unit: s.unit,
                display_unit: s.display_unit,
                min: s.min,
                max: s.max,
            },
            variability: v.variability,
            initial: v.initial,
            start: v.start.as_ref().map(Start::of),
            derivative_of: v.derivative_of,
            depends_on: &v.depends_on,
        }
    }
}

impl Start<'_> {
    /// A block's start value.
    pub fn of(start: &variables::Start) -> Start<'static> {
        match *start {
            variables::Start::Real(x) => Start::Real(x),
            variables::Start::Integer(i) => Start::Integer(i),
            variables::Start::Boolean(b) => Start::Boolean(b),
            variables::Start::String(s) => Start::String(s),
        }
    }
}

/// The GUID of a model with these variables, hashed as the runtime hashes
/// a block's declaration ([`fmu_runtime::model_info::guid_of_entries`]);
/// the test below holds the two to the same result for every block.
pub fn guid_of(identifier: &str, variables: &[Variable<'_>], event_indicators: usize) -> String {
    fmu_runtime::model_info::guid_of_entries(
        identifier,
        event_indicators,
        variables.iter().map(|v| fmu_runtime::model_info::GuidEntry {
            value_reference: v.value_reference,
            name: v.spec.name,
            type_name: v.var_type.xml_name(),
            causality: v.spec.causality.xml_name(),
            variability: &v.variability,
            initial: &v.initial,
            unit: v.spec.unit,
            display_unit: v.spec.display_unit,
            min: v.spec.min,
            max: v.spec.max,
            start: &v.start,
            derivative_of: &v.derivative_of,
            depends_on: &v.depends_on,
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::libraries::{LIBRARIES, all_blocks};
    use crate::test_block;

    #[test]
    fn the_guid_is_the_runtime_s_for_every_block() {
        let mut infos = vec![test_block::info()];
        for block in all_blocks(LIBRARIES) {
            infos.push(crate::describe(&block).unwrap());
        }
        for info in &infos {
            let model = Model::of(info);
            assert_eq!(
                guid_of(model.identifier, &model.variables, model.event_indicators),
                info.guid,
                "{}",
                info.identifier
            );
        }
    }

    #[test]
    fn a_model_s_units_are_the_declaration_s() {
        let info = test_block::info();
        let names = |units: Vec<&Unit>| units.iter().map(|u| u.name).collect::<Vec<_>>();
        assert_eq!(names(Model::of(&info).units()), names(info.units()));
    }
}
