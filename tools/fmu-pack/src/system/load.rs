//! Reading a system description and checking it against the blocks'
//! declarations: each rule of `tools/systems/README.md` is one check below,
//! run in the file's order, and every problem found is kept so that all are
//! reported at once.

use fmu_runtime::DefaultExperiment;
use fmu_runtime::model_info::VariableInfo;
use fmu_runtime::variables::{Causality, VarType, Variability};
use serde::Deserialize;
use serde_json::Value as Json;

use super::{Component, Endpoint, Exposed, System, Value};
use crate::libraries::PackagedBlock;

/// The description file as written (tools/systems/README.md).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DescriptionFile {
    name: String,
    #[serde(default)]
    description: String,
    experiment: ExperimentFile,
    components: Vec<ComponentFile>,
    #[serde(default)]
    connections: Vec<ConnectionFile>,
    #[serde(default)]
    outputs: Vec<OutputFile>,
    #[serde(default)]
    parameters: Vec<ParameterFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
struct ExperimentFile {
    start_time: f64,
    stop_time: f64,
    step_size: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ComponentFile {
    name: String,
    fmu: String,
    /// A note for the reader of the file; not written anywhere.
    #[serde(default, rename = "description")]
    _description: String,
    /// Sorted by name (serde_json's map), which keeps the output stable.
    #[serde(default)]
    parameters: serde_json::Map<String, Json>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConnectionFile {
    from: (String, String),
    to: (String, String),
    /// A note for the reader of the file; not written anywhere.
    #[serde(default, rename = "description")]
    _description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct OutputFile {
    name: String,
    from: (String, String),
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    name: String,
    to: Vec<(String, String)>,
    #[serde(default)]
    description: String,
}

/// (component name, variable name), as the file names a variable.
type VariableName = (String, String);

/// Why a description was refused.
#[derive(Debug)]
pub enum LoadError {
    /// Not JSON of the description's format.
    NotADescription(serde_json::Error),
    /// Well-formed, but these rules are broken: one message a problem, each
    /// naming the component, the variable and the value at fault.
    Problems(Vec<String>),
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoadError::NotADescription(e) => write!(f, "not a system description: {e}"),
            LoadError::Problems(problems) => write!(
                f,
                "{} problem{} in the description:\n  {}",
                problems.len(),
                if problems.len() == 1 { "" } else { "s" },
                problems.join("\n  ")
            ),
        }
    }
}

impl std::error::Error for LoadError {}

/// Reads and checks a description. Every problem found is reported, one a
/// line, each naming the component, the variable and the value at fault.
pub fn load(text: &str, blocks: &[PackagedBlock]) -> Result<System, LoadError> {
    let file: DescriptionFile = serde_json::from_str(text).map_err(LoadError::NotADescription)?;
    let e = &file.experiment;
    let mut checker = Checker {
        system: System {
            name: file.name.clone(),
            description: file.description.clone(),
            experiment: DefaultExperiment { start_time: e.start_time, stop_time: e.stop_time, step_size: e.step_size },
            components: Vec::new(),
            connections: Vec::new(),
            outputs: Vec::new(),
            parameters: Vec::new(),
        },
        problems: Vec::new(),
    };
    checker.check_name(&file.name);
    checker.check_experiment(&file.experiment);
    checker.resolve_components(&file.components, blocks);
    checker.resolve_connections(&file.connections);
    checker.bind_start_values(&file.components);
    checker.check_exposed_names(&file.outputs, &file.parameters);
    checker.resolve_outputs(&file.outputs);
    checker.resolve_parameters(&file.parameters);
    if checker.problems.is_empty() { Ok(checker.system) } else { Err(LoadError::Problems(checker.problems)) }
}

/// The system as resolved so far, and the problems found on the way.
struct Checker {
    system: System,
    problems: Vec<String>,
}

impl Checker {
    fn check_name(&mut self, name: &str) {
        if !is_identifier(name) {
            self.problems.push(format!("name \"{name}\" is not an identifier ([A-Za-z][A-Za-z0-9_]*)"));
        }
    }

    fn check_experiment(&mut self, e: &ExperimentFile) {
        if !(e.step_size > 0.0 && e.step_size.is_finite() && e.stop_time > e.start_time && e.start_time.is_finite()) {
            self.problems.push(format!(
                "experiment: needs stepSize > 0 and stopTime > startTime (got startTime {}, stopTime {}, stepSize {})",
                e.start_time, e.stop_time, e.step_size
            ));
        }
    }

    /// Each component's block and its declaration; names unique identifiers.
    fn resolve_components(&mut self, components: &[ComponentFile], blocks: &[PackagedBlock]) {
        for c in components {
            if !is_identifier(&c.name) {
                self.problems
                    .push(format!("component \"{}\": the name is not an identifier ([A-Za-z][A-Za-z0-9_]*)", c.name));
            }
            if self.component_index(&c.name).is_some() {
                self.problems.push(format!("component \"{}\" is declared twice", c.name));
                continue;
            }
            let Some(block) = blocks.iter().find(|b| b.identifier() == c.fmu) else {
                self.problems
                    .push(format!("component \"{}\": no block \"{}\" (fmu-pack list shows the blocks)", c.name, c.fmu));
                continue;
            };
            match crate::describe(block) {
                Ok(info) => self.system.components.push(Component { name: c.name.clone(), info, bindings: Vec::new() }),
                Err(e) => self.problems.push(format!("component \"{}\": {e}", c.name)),
            }
        }
    }

    /// Connections: output to input, one type and unit, each input once.
    fn resolve_connections(&mut self, connections: &[ConnectionFile]) {
        for k in connections {
            let what = format!("connection {}.{} -> {}.{}", k.from.0, k.from.1, k.to.0, k.to.1);
            let (from, to) = match (self.find(&k.from), self.find(&k.to)) {
                (Ok(from), Ok(to)) => (from, to),
                (a, b) => {
                    for e in [a.err(), b.err()].into_iter().flatten() {
                        self.problems.push(format!("{what}: {e}"));
                    }
                    continue;
                }
            };
            let problems = self.connection_problems(from, to);
            self.problems.extend(problems.into_iter().map(|p| format!("{what}: {p}")));
            self.system.connections.push((from, to));
        }
    }

    /// What is wrong with a connection `from` -> `to`, given the ones before it.
    fn connection_problems(&self, from: Endpoint, to: Endpoint) -> Vec<String> {
        let system = &self.system;
        let (a, b) = (system.variable(from), system.variable(to));
        let mut problems = Vec::new();
        for (e, v, wanted) in [(from, a, Causality::Output), (to, b, Causality::Input)] {
            if v.spec.causality != wanted {
                let (is, not) = (a_causality(v.spec.causality), a_causality(wanted));
                problems.push(format!("{} is {is}, not {not}", system.path(e)));
            }
        }
        if a.var_type != b.var_type {
            problems.push(format!("types differ ({} to {})", a.var_type.xml_name(), b.var_type.xml_name()));
        } else if a.spec.unit != b.spec.unit {
            problems.push(format!("units differ (\"{}\" to \"{}\")", a.spec.unit, b.spec.unit));
        }
        if let Some((earlier, _)) = system.connections.iter().find(|(_, t)| *t == to) {
            problems.push(format!(
                "input {} is already driven by {}; an input takes one connection (sum currents in a DcBusJunction)",
                system.path(to),
                system.path(*earlier)
            ));
        }
        problems
    }

    /// Each component's start values, typed and within range, on variables
    /// that may be set.
    fn bind_start_values(&mut self, components: &[ComponentFile]) {
        for c in components {
            let Some(index) = self.component_index(&c.name) else { continue };
            if self.system.components[index].info.identifier != c.fmu {
                continue; // a second component of the same name, reported above
            }
            for (name, json) in &c.parameters {
                let what = format!("component \"{}\": parameter \"{name}\" = {json}", c.name);
                let e = match self.find(&(c.name.clone(), name.clone())) {
                    Ok(e) => e,
                    Err(e) => {
                        self.problems.push(format!("{what}: {e}"));
                        continue;
                    }
                };
                match self.settable(e).and_then(|v| typed_value(json, v)) {
                    Ok(value) => self.system.components[index].bindings.push((e.value_reference, value)),
                    Err(e) => self.problems.push(format!("{what}: {e}")),
                }
            }
        }
    }

    /// What the whole-system FMU exposes: structured names, one namespace.
    fn check_exposed_names(&mut self, outputs: &[OutputFile], parameters: &[ParameterFile]) {
        let exposed_names =
            outputs.iter().map(|o| ("output", &o.name)).chain(parameters.iter().map(|p| ("parameter", &p.name)));
        let mut names: Vec<&String> = Vec::new();
        for (kind, name) in exposed_names {
            if !is_structured_name(name) {
                self.problems.push(format!("{kind} \"{name}\": not a structured name (identifiers joined by dots)"));
            }
            if names.contains(&name) {
                self.problems
                    .push(format!("{kind} \"{name}\" is declared twice (outputs and parameters share one namespace)"));
            }
            names.push(name);
        }
    }

    /// An exposed output reads one component output.
    fn resolve_outputs(&mut self, outputs: &[OutputFile]) {
        for o in outputs {
            match self.find(&o.from) {
                Ok(e) if self.system.variable(e).spec.causality == Causality::Output => {
                    let exposed =
                        Exposed { name: o.name.clone(), description: o.description.clone(), targets: vec![e] };
                    self.system.outputs.push(exposed);
                }
                Ok(e) => self.problems.push(format!("output \"{}\": {} is not an output", o.name, self.system.path(e))),
                Err(e) => self.problems.push(format!("output \"{}\": {e}", o.name)),
            }
        }
    }

    /// An exposed parameter writes settable targets of one type and unit
    /// that start at the same value.
    fn resolve_parameters(&mut self, parameters: &[ParameterFile]) {
        for p in parameters {
            if p.to.is_empty() {
                self.problems.push(format!("parameter \"{}\": no target", p.name));
                continue;
            }
            let mut targets = Vec::new();
            for target in &p.to {
                match self.find(target).and_then(|e| self.settable(e).map(|_| e)) {
                    Ok(e) => targets.push(e),
                    Err(e) => {
                        self.problems.push(format!("parameter \"{}\": target {}.{}: {e}", p.name, target.0, target.1))
                    }
                }
            }
            self.check_targets_agree(&p.name, &targets);
            if targets.len() == p.to.len() {
                self.system.parameters.push(Exposed {
                    name: p.name.clone(),
                    description: p.description.clone(),
                    targets,
                });
            }
        }
    }

    /// The targets of parameter `name` agree with its first in type, unit and start.
    fn check_targets_agree(&mut self, name: &str, targets: &[Endpoint]) {
        let system = &self.system;
        let Some(&first) = targets.first() else { return };
        let (v0, start0) = (system.variable(first), system.start(first));
        for &e in &targets[1..] {
            let v = system.variable(e);
            let what = format!("parameter \"{name}\": targets {} and {}", system.path(first), system.path(e));
            if v.var_type != v0.var_type || v.spec.unit != v0.spec.unit {
                self.problems.push(format!(
                    "{what} differ in type or unit ({} \"{}\", {} \"{}\")",
                    v0.var_type.xml_name(),
                    v0.spec.unit,
                    v.var_type.xml_name(),
                    v.spec.unit
                ));
            } else if system.start(e) != start0 {
                self.problems.push(format!(
                    "{what} start at different values ({:?}, {:?}); the parameter's start is its first target's",
                    start0,
                    system.start(e)
                ));
            }
        }
    }

    fn component_index(&self, name: &str) -> Option<usize> {
        self.system.components.iter().position(|c| c.name == name)
    }

    /// The variable a (component, variable) pair of the file names.
    fn find(&self, (component, variable): &VariableName) -> Result<Endpoint, String> {
        let index = self.component_index(component).ok_or_else(|| format!("no component \"{component}\""))?;
        let info = &self.system.components[index].info;
        let v = info.variable(variable).ok_or_else(|| format!("{} has no variable \"{variable}\"", info.identifier))?;
        Ok(Endpoint { component: index, value_reference: v.value_reference })
    }

    /// A start value goes to a parameter, or to an input no connection drives.
    fn settable(&self, e: Endpoint) -> Result<&VariableInfo, String> {
        let v = self.system.variable(e);
        match v.spec.causality {
            Causality::Parameter if v.variability != Variability::Constant => Ok(v),
            Causality::Input if !self.system.is_connected(e) => Ok(v),
            Causality::Input => Err("is an input driven by a connection".into()),
            other => Err(format!("is {} and cannot be set", a_causality(other))),
        }
    }
}

/// "an input", "a parameter": a causality in a message.
fn a_causality(causality: Causality) -> String {
    let name = causality.xml_name();
    format!("{} {name}", if name.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" })
}

fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic()) && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// An exposed name: identifiers joined by dots (FMI 2.0 section 2.2.9,
/// structured naming, without array subscripts).
fn is_structured_name(name: &str) -> bool {
    name.split('.').all(is_identifier)
}

/// The value of a JSON parameter for variable `v`, or why not.
fn typed_value(json: &Json, v: &VariableInfo) -> Result<Value, String> {
    let value = match (v.var_type, json) {
        (VarType::Real, Json::Number(n)) => Value::Real(n.as_f64().ok_or("not a finite number")?),
        (VarType::Integer, Json::Number(n)) => Value::Integer(
            n.as_i64().and_then(|i| i32::try_from(i).ok()).ok_or("an Integer (32-bit, no fraction) is expected")?,
        ),
        (VarType::Boolean, Json::Bool(b)) => Value::Boolean(*b),
        (VarType::String, Json::String(s)) => Value::String(s.clone()),
        (ty, _) => return Err(format!("a {} is expected", ty.xml_name())),
    };
    let within = |x: f64| (v.spec.min..=v.spec.max).contains(&x);
    match value {
        Value::Real(x) if !within(x) => Err(format!("outside [{}, {}]", v.spec.min, v.spec.max)),
        Value::Integer(i) if !within(i as f64) => Err(format!("outside [{}, {}]", v.spec.min, v.spec.max)),
        _ => Ok(value),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::system::test_systems::{SMALL, load_text};

    fn edited(from: &str, to: &str) -> String {
        assert!(SMALL.contains(from), "{from}");
        SMALL.replacen(from, to, 1)
    }

    #[test]
    fn a_small_system_resolves_with_its_bindings_and_starts() {
        let s = load_text(SMALL).unwrap();
        let engine = &s.components[0];
        assert_eq!(engine.info.identifier, "EngineSpeedOut");
        let rated = engine.info.variable("ratedPower").unwrap().value_reference;
        assert_eq!(s.start(Endpoint { component: 0, value_reference: rated }), Some(Value::Real(200000.0)));
        // "on" is an input no connection drives: its start value is set.
        let on = engine.info.variable("on").unwrap().value_reference;
        assert!(engine.bindings.contains(&(on, Value::Boolean(true))));
        assert_eq!(s.connections.len(), 2);
        assert_eq!(s.parameters[0].targets, [Endpoint { component: 0, value_reference: rated }]);
    }

    #[test]
    fn problems_are_reported_naming_component_variable_and_value() {
        for (from, to, expected) in [
            ("\"fmu\": \"Windage\"", "\"fmu\": \"Windmill\"", "component \"load\": no block \"Windmill\""),
            (
                "\"ratedPower\": 200000.0",
                "\"ratedPower\": \"big\"",
                "parameter \"ratedPower\" = \"big\": a Real is expected",
            ),
            ("\"ratedPower\": 200000.0", "\"ratedPower\": -5.0", "parameter \"ratedPower\" = -5.0: outside"),
            (
                "\"ratedPower\": 200000.0",
                "\"shaft.speed\": 1.0",
                "\"shaft.speed\" = 1.0: is an output and cannot be set",
            ),
            ("\"on\": true", "\"throtle\": 1.0", "EngineSpeedOut has no variable \"throtle\""),
            (
                r#"["load", "shaft.torque"], "to""#,
                r#"["load", "shaft.speed"], "to""#,
                "load.shaft.speed is an input, not an output",
            ),
            (
                r#"["load", "shaft.torque"], "to": ["engine", "shaft.torque"]"#,
                r#"["load", "shaft.torque"], "to": ["engine", "throttle"]"#,
                "units differ (\"N.m\" to \"1\")",
            ),
            (
                r#"["load", "shaft.torque"], "to": ["engine", "shaft.torque"]"#,
                r#"["load", "shaft.torque"], "to": ["load", "shaft.speed"]"#,
                "input load.shaft.speed is already driven by engine.shaft.speed",
            ),
            (
                r#""name": "engine.speed""#,
                r#""name": "engine..speed""#,
                "output \"engine..speed\": not a structured name",
            ),
            (r#""name": "engine.ratedPower""#, r#""name": "engine.speed""#, "\"engine.speed\" is declared twice"),
            (
                r#"[["engine", "ratedPower"]]"#,
                r#"[["engine", "ratedPower"], ["load", "shaft.speed"]]"#,
                "target load.shaft.speed: is an input driven by a connection",
            ),
            ("\"stepSize\": 0.01", "\"stepSize\": 0.0", "needs stepSize > 0"),
            ("\"components\"", "\"component\"", "unknown field `component`"),
        ] {
            let err = load_text(&edited(from, to)).err().unwrap_or_else(|| panic!("accepted: {to}"));
            assert!(err.contains(expected), "{to}\n{err}");
        }
    }

    #[test]
    fn targets_of_one_parameter_must_agree() {
        let two = SMALL.replace(
            r#""components": ["#,
            r#""components": [{"name": "engine2", "fmu": "EngineSpeedOut", "parameters": {"ratedPower": 100000.0}},"#,
        );
        let two =
            two.replace(r#"[["engine", "ratedPower"]]"#, r#"[["engine", "ratedPower"], ["engine2", "ratedPower"]]"#);
        let err = load_text(&two).err().unwrap();
        assert!(err.contains("targets engine.ratedPower and engine2.ratedPower start at different values"), "{err}");
        let same = two.replace("100000.0", "200000.0");
        assert_eq!(load_text(&same).unwrap().parameters[0].targets.len(), 2);
    }
}
