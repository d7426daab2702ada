//! What a block's declaration says, resolved: value references, states and
//! their derivatives, output dependencies, units — and the GUID hashed from
//! all of it. The packaging tool writes `modelDescription.xml` from this,
//! and `fmi2Instantiate` compares the master's GUID with [`guid`], so the
//! XML and the binary cannot disagree.

use crate::block::{Block, DefaultExperiment, Documentation, Resource};
use crate::limits::{Limit, limits_of};
use crate::units;
use crate::variables::{Causality, Initial, Start, VarSpec, VarType, Variability};

/// Log categories every FMU declares (`LogCategories` in the XML).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Discrete events: on/off, shut-off, resets, limits reached"),
    ("logStatusWarning", "Calls and events that returned or reported fmi2Warning"),
    ("logStatusDiscard", "Calls that returned fmi2Discard"),
    ("logStatusError", "Calls that returned fmi2Error, with the variable and value at fault"),
    ("logStatusFatal", "Calls that returned fmi2Fatal"),
];

/// One variable, resolved.
#[derive(Clone, Debug)]
pub struct VariableInfo {
    pub value_reference: u32,
    pub var_type: VarType,
    pub spec: VarSpec,
    pub variability: Variability,
    pub initial: Option<Initial>,
    /// The start value, where the XML carries one.
    pub start: Option<Start>,
    /// For a derivative: the value reference of its state.
    pub derivative_of: Option<u32>,
    /// For an output: the value references of the inputs and states it depends on.
    pub depends_on: Vec<u32>,
}

/// Everything about a block that the XML and the documentation show.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub identifier: &'static str,
    pub description: &'static str,
    pub guid: String,
    pub documentation: Documentation,
    pub default_experiment: DefaultExperiment,
    pub resources: &'static [Resource],
    pub variables: Vec<VariableInfo>,
    /// (state, derivative) value-reference pairs, in declaration order.
    pub states: Vec<(u32, u32)>,
    /// The states' finite bounds, each an event indicator in Model Exchange.
    pub limits: Vec<Limit>,
    /// `numberOfEventIndicators`: one per limit, then the block's own.
    pub event_indicators: usize,
    /// For each state, in state order, the value references of the inputs
    /// and states its derivative depends on. A declaration does not say
    /// this (`None` here): the packaging tool measures it from the
    /// equations (`fmu-pack`'s `structure` module). Like the equations
    /// themselves, it is not part of the GUID.
    pub derivative_dependencies: Option<Vec<Vec<u32>>>,
}

impl ModelInfo {
    pub fn variable(&self, name: &str) -> Option<&VariableInfo> {
        self.variables.iter().find(|v| v.spec.name == name)
    }

    /// The units the variables use, in first-use order.
    pub fn units(&self) -> Vec<&'static units::Unit> {
        let mut out: Vec<&'static units::Unit> = Vec::new();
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

/// Resolves and checks a block's declaration. An `Err` names what is wrong;
/// every block's unit tests call this, so a bad declaration fails `cargo test`.
pub fn describe<B: Block>() -> Result<ModelInfo, String> {
    let vars = B::VARIABLES;
    let index_of_rust = |name: &str| vars.iter().position(|v| v.rust_name == name);
    let index_of_fmi = |name: &str| vars.iter().position(|v| v.spec.name == name);

    let mut variables = Vec::with_capacity(vars.len());
    let mut states = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        let spec = v.spec;
        let ty = v.field.var_type();
        let id = B::IDENTIFIER;
        if spec.name.is_empty() {
            return Err(format!("{id}: field `{}` has no FMI name", v.rust_name));
        }
        if vars[..i].iter().any(|w| w.spec.name == spec.name) {
            return Err(format!("{id}: variable name \"{}\" is declared twice", spec.name));
        }
        if ty == VarType::Real {
            if units::find(spec.unit).is_none() {
                return Err(format!(
                    "{id}: variable \"{}\" has unit \"{}\", which is not in units::UNITS",
                    spec.name, spec.unit
                ));
            }
            if !spec.display_unit.is_empty()
                && !units::find(spec.unit).unwrap().display.iter().any(|d| d.name == spec.display_unit)
            {
                return Err(format!(
                    "{id}: display unit \"{}\" of \"{}\" is not declared for unit \"{}\"",
                    spec.display_unit, spec.name, spec.unit
                ));
            }
        } else if !spec.unit.is_empty() {
            return Err(format!("{id}: non-Real variable \"{}\" has a unit", spec.name));
        }
        if let Start::Real(x) = v.start
            && !(spec.min..=spec.max).contains(&x)
        {
            return Err(format!("{id}: start {x} of \"{}\" is outside [{}, {}]", spec.name, spec.min, spec.max));
        }
        let derivative_of = if spec.derivative_of.is_empty() {
            None
        } else {
            let s = index_of_fmi(spec.derivative_of).ok_or_else(|| {
                format!("{id}: \"{}\" is the derivative of unknown \"{}\"", spec.name, spec.derivative_of)
            })?;
            if vars[s].field.var_type() != VarType::Real || ty != VarType::Real {
                return Err(format!("{id}: state and derivative \"{}\" must be Real", spec.name));
            }
            states.push((s as u32, i as u32));
            Some(s as u32)
        };
        let mut depends_on = Vec::new();
        for dep in v.depends_on {
            // The macro has already checked that the field exists.
            let d = index_of_rust(dep).expect("depends names a field");
            depends_on.push(d as u32);
        }
        if !depends_on.is_empty() && spec.causality != Causality::Output {
            return Err(format!("{id}: only outputs declare dependencies (\"{}\")", spec.name));
        }
        let start = spec.has_start().then_some(v.start);
        variables.push(VariableInfo {
            value_reference: i as u32,
            var_type: ty,
            variability: spec.variability(ty),
            initial: spec.initial(),
            spec,
            start,
            derivative_of,
            depends_on,
        });
    }
    let state_vrs: Vec<u32> = states.iter().map(|s| s.0).collect();
    for v in &variables {
        for d in &v.depends_on {
            let dv = &variables[*d as usize];
            if dv.spec.causality != Causality::Input && !state_vrs.contains(d) {
                return Err(format!(
                    "{}: output \"{}\" may depend only on inputs and states, not on \"{}\"",
                    B::IDENTIFIER,
                    v.spec.name,
                    dv.spec.name
                ));
            }
        }
    }
    let limits = limits_of(&states, &variables);
    let event_indicators = limits.len() + B::EVENT_INDICATORS;
    let guid = guid_of(B::IDENTIFIER, &variables, event_indicators);
    Ok(ModelInfo {
        identifier: B::IDENTIFIER,
        description: B::DESCRIPTION,
        guid,
        documentation: B::DOCUMENTATION,
        default_experiment: B::DEFAULT_EXPERIMENT,
        resources: B::RESOURCES,
        variables,
        states,
        limits,
        event_indicators,
        derivative_dependencies: None,
    })
}

/// The GUID: a 128-bit FNV-1a hash (two 64-bit lanes with different offset
/// bases) over the identifier, every attribute of every variable and the
/// number of event indicators, so it
/// changes whenever the interface changes and never otherwise. FNV-1a is
/// defined by Fowler, Noll and Vo (IETF draft-eastlake-fnv); it is used here
/// because it is stable across Rust versions, unlike `DefaultHasher`.
/// Public for fmu-pack's system FMU, whose GUID is made the same way
/// through [`guid_of_entries`].
pub fn guid_of(identifier: &str, variables: &[VariableInfo], event_indicators: usize) -> String {
    guid_of_entries(
        identifier,
        event_indicators,
        variables.iter().map(|v| GuidEntry {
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

/// One variable as the GUID hashes it: every attribute the model
/// description shows, the enumerations and options by their `Debug` text,
/// so that a model described with borrowed text (fmu-pack's system FMU)
/// hashes exactly as a block's declaration does.
pub struct GuidEntry<'a> {
    pub value_reference: u32,
    pub name: &'a str,
    pub type_name: &'a str,
    pub causality: &'a str,
    pub variability: &'a dyn std::fmt::Debug,
    pub initial: &'a dyn std::fmt::Debug,
    pub unit: &'a str,
    pub display_unit: &'a str,
    pub min: f64,
    pub max: f64,
    pub start: &'a dyn std::fmt::Debug,
    pub derivative_of: &'a dyn std::fmt::Debug,
    pub depends_on: &'a dyn std::fmt::Debug,
}

/// The GUID over an identifier, the number of event indicators and each
/// variable's entry (see [`guid_of`] for the hash).
pub fn guid_of_entries<'a>(
    identifier: &str,
    event_indicators: usize,
    entries: impl IntoIterator<Item = GuidEntry<'a>>,
) -> String {
    use std::fmt::Write;
    let mut text = String::new();
    text.push_str(identifier);
    let _ = write!(text, "|z:{event_indicators}");
    for v in entries {
        let _ = write!(
            text,
            "|{}:{}:{}:{}:{:?}:{:?}:{}:{}:{:e}:{:e}:{:?}:{:?}:{:?}",
            v.value_reference,
            v.name,
            v.type_name,
            v.causality,
            v.variability,
            v.initial,
            v.unit,
            v.display_unit,
            v.min,
            v.max,
            v.start,
            v.derivative_of,
            v.depends_on
        );
    }
    // FNV-1a, 64-bit, over two offset bases: 128 bits for the GUID's digits.
    let lane = |basis: u64| text.bytes().fold(basis, |h, byte| (h ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3));
    let a = lane(0xcbf2_9ce4_8422_2325);
    let b = lane(0x6c62_272e_07bb_0142);
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The GUID of a block (what `fmi2Instantiate` expects).
pub fn guid<B: Block>() -> Result<String, String> {
    describe::<B>().map(|m| m.guid)
}
