//! `fmu-pack system`: a system of blocks (the demonstration vehicle of
//! issue 15) declared once in a JSON description (the format is
//! `tools/systems/README.md`), checked against the blocks' own declarations
//! and written two ways:
//!
//! - an SSP 1.0 archive (`SystemStructure.ssd` and the FMUs under
//!   `resources/`; SSP 1.0 standard, Modelica Association 2019, sections
//!   5.1-5.3 for the SSD, 6 for the parameter values), which libcosim and
//!   ecos load;
//! - one FMI 2.0 Co-Simulation FMU holding the whole system: fmpy's FMU
//!   container (`fmpy.container_fmu`, version 0.1.0 of its configuration).
//!   Its binary, `container_fmu.so`, is fmpy's and is copied from the fmpy
//!   wheel in the project's `.venv`; everything else (the model description,
//!   `resources/container.json`, the nested FMUs) is written here.
//!
//! The checks use the same declarations `fmi2Instantiate` matches the GUID
//! against ([`crate::describe`]), and the FMUs embedded must carry those
//! GUIDs, so a stale `dist/` is refused rather than packaged.

use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

use fmu_runtime::model_info::VariableInfo;
use fmu_runtime::variables::{Causality, Initial, Start, VarType, Variability};
use fmu_runtime::{DefaultExperiment, Documentation, ModelInfo};
use serde::Deserialize;
use serde_json::Value as Json;

use crate::fmu::{self, ZipEntry};
use crate::libraries::PackagedBlock;
use crate::xml;

// ---------------------------------------------------------------- the file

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

// ---------------------------------------------------------------- the system, checked

/// A value of one variable, typed by the variable's declaration.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    fn of_start(start: &Start) -> Value {
        match start {
            Start::Real(x) => Value::Real(*x),
            Start::Integer(i) => Value::Integer(*i),
            Start::Boolean(b) => Value::Boolean(*b),
            Start::String(s) => Value::String((*s).to_string()),
        }
    }

    /// The text XML and the container's configuration use: Reals that parse
    /// back exactly, Booleans as `true`/`false`.
    pub fn text(&self) -> String {
        match self {
            Value::Real(x) => xml::real(*x),
            Value::Integer(i) => i.to_string(),
            Value::Boolean(b) => b.to_string(),
            Value::String(s) => s.clone(),
        }
    }

    fn to_start(&self) -> Start {
        match self {
            Value::Real(x) => Start::Real(*x),
            Value::Integer(i) => Start::Integer(*i),
            Value::Boolean(b) => Start::Boolean(*b),
            Value::String(s) => Start::String(leak(s)),
        }
    }
}

/// One instance of a block in the system.
pub struct Component {
    pub name: String,
    /// The block's declaration (its identifier is the FMU's).
    pub info: ModelInfo,
    /// Start values the description sets: (value reference, value), in the
    /// file's (alphabetical) order.
    pub bindings: Vec<(u32, Value)>,
}

/// A variable of one component: (component index, value reference).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Endpoint {
    pub component: usize,
    pub value_reference: u32,
}

/// A signal the whole-system FMU exposes: an output read from one
/// component, or a parameter written to every target.
pub struct Exposed {
    pub name: String,
    pub description: String,
    pub targets: Vec<Endpoint>,
}

/// A description, resolved against the blocks' declarations.
pub struct System {
    pub name: String,
    pub description: String,
    pub experiment: DefaultExperiment,
    pub components: Vec<Component>,
    /// (from an output, to an input), in the file's order.
    pub connections: Vec<(Endpoint, Endpoint)>,
    pub outputs: Vec<Exposed>,
    pub parameters: Vec<Exposed>,
}

impl System {
    pub fn variable(&self, e: Endpoint) -> &VariableInfo {
        &self.components[e.component].info.variables[e.value_reference as usize]
    }

    /// `component.variable`, for messages.
    pub fn path(&self, e: Endpoint) -> String {
        format!("{}.{}", self.components[e.component].name, self.variable(e).spec.name)
    }

    /// The value a variable starts at in this system: the description's
    /// binding, else the block's own start (None for a calculated one).
    pub fn start(&self, e: Endpoint) -> Option<Value> {
        let c = &self.components[e.component];
        match c.bindings.iter().find(|(vr, _)| *vr == e.value_reference) {
            Some((_, value)) => Some(value.clone()),
            None => self.variable(e).start.as_ref().map(Value::of_start),
        }
    }

    /// Whether a connection drives this input.
    pub fn is_connected(&self, e: Endpoint) -> bool {
        self.connections.iter().any(|(_, to)| *to == e)
    }

    /// The distinct blocks used, in first-use order.
    pub fn identifiers(&self) -> Vec<&'static str> {
        let mut out: Vec<&'static str> = Vec::new();
        for c in &self.components {
            if !out.contains(&c.info.identifier) {
                out.push(c.info.identifier);
            }
        }
        out
    }
}

/// The system container FMU's strings live as long as the process (the
/// model-description writer takes the runtime's `&'static` declarations);
/// the tool runs once per process, so the few bytes are never reclaimed.
fn leak(text: &str) -> &'static str {
    Box::leak(text.to_owned().into_boxed_str())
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

/// The value of a JSON parameter for a variable of type `ty`, or why not.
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

/// Reads and checks a description. Every problem found is reported, one a
/// line, each naming the component, the variable and the value at fault.
pub fn load(text: &str, blocks: &[PackagedBlock]) -> Result<System, String> {
    let file: DescriptionFile = serde_json::from_str(text).map_err(|e| format!("not a system description: {e}"))?;
    let mut errors: Vec<String> = Vec::new();

    if !is_identifier(&file.name) {
        errors.push(format!("name \"{}\" is not an identifier ([A-Za-z][A-Za-z0-9_]*)", file.name));
    }
    let e = &file.experiment;
    if !(e.step_size > 0.0 && e.step_size.is_finite() && e.stop_time > e.start_time && e.start_time.is_finite()) {
        errors.push(format!(
            "experiment: needs stepSize > 0 and stopTime > startTime (got startTime {}, stopTime {}, stepSize {})",
            e.start_time, e.stop_time, e.step_size
        ));
    }

    // Components and their declarations.
    let mut components: Vec<Component> = Vec::new();
    for c in &file.components {
        if !is_identifier(&c.name) {
            errors.push(format!("component \"{}\": the name is not an identifier ([A-Za-z][A-Za-z0-9_]*)", c.name));
        }
        if components.iter().any(|k| k.name == c.name) {
            errors.push(format!("component \"{}\" is declared twice", c.name));
            continue;
        }
        let Some(block) = blocks.iter().find(|b| b.identifier() == c.fmu) else {
            errors.push(format!("component \"{}\": no block \"{}\" (fmu-pack list shows the blocks)", c.name, c.fmu));
            continue;
        };
        match crate::describe(block) {
            Ok(info) => components.push(Component { name: c.name.clone(), info, bindings: Vec::new() }),
            Err(e) => errors.push(format!("component \"{}\": {e}", c.name)),
        }
    }
    let find = |components: &[Component], (component, variable): &(String, String)| -> Result<Endpoint, String> {
        let index = components
            .iter()
            .position(|c| c.name == *component)
            .ok_or_else(|| format!("no component \"{component}\""))?;
        let info = &components[index].info;
        let v = info.variable(variable).ok_or_else(|| format!("{} has no variable \"{variable}\"", info.identifier))?;
        Ok(Endpoint { component: index, value_reference: v.value_reference })
    };
    let variable = |components: &[Component], e: Endpoint| -> VariableInfo {
        components[e.component].info.variables[e.value_reference as usize].clone()
    };
    let path = |components: &[Component], e: Endpoint| {
        format!("{}.{}", components[e.component].name, variable(components, e).spec.name)
    };

    // Connections: output to input, one type and unit, each input once.
    let mut connections: Vec<(Endpoint, Endpoint)> = Vec::new();
    for k in &file.connections {
        let what = format!("connection {}.{} -> {}.{}", k.from.0, k.from.1, k.to.0, k.to.1);
        let (from, to) = match (find(&components, &k.from), find(&components, &k.to)) {
            (Ok(from), Ok(to)) => (from, to),
            (a, b) => {
                for e in [a.err(), b.err()].into_iter().flatten() {
                    errors.push(format!("{what}: {e}"));
                }
                continue;
            }
        };
        let (a, b) = (variable(&components, from), variable(&components, to));
        for (e, v, wanted) in [(from, &a, Causality::Output), (to, &b, Causality::Input)] {
            if v.spec.causality != wanted {
                let (is, not) = (a_causality(v.spec.causality), a_causality(wanted));
                errors.push(format!("{what}: {} is {is}, not {not}", path(&components, e)));
            }
        }
        if a.var_type != b.var_type {
            errors.push(format!("{what}: types differ ({} to {})", a.var_type.xml_name(), b.var_type.xml_name()));
        } else if a.spec.unit != b.spec.unit {
            errors.push(format!("{what}: units differ (\"{}\" to \"{}\")", a.spec.unit, b.spec.unit));
        }
        if let Some((earlier, _)) = connections.iter().find(|(_, t)| *t == to) {
            errors.push(format!(
                "{what}: input {} is already driven by {}; an input takes one connection (sum currents in a DcBusJunction)",
                path(&components, to),
                path(&components, *earlier)
            ));
        }
        connections.push((from, to));
    }
    let connected = |e: Endpoint| connections.iter().any(|(_, to)| *to == e);

    // A start value goes to a parameter, or to an input no connection drives.
    let settable = |components: &[Component], e: Endpoint| -> Result<VariableInfo, String> {
        let v = variable(components, e);
        match v.spec.causality {
            Causality::Parameter if v.variability != Variability::Constant => Ok(v),
            Causality::Input if !connected(e) => Ok(v),
            Causality::Input => Err("is an input driven by a connection".into()),
            other => Err(format!("is {} and cannot be set", a_causality(other))),
        }
    };
    for c in &file.components {
        let Some(index) = components.iter().position(|k| k.name == c.name) else { continue };
        if components[index].info.identifier != c.fmu {
            continue; // a second component of the same name, reported above
        }
        for (name, json) in &c.parameters {
            let what = format!("component \"{}\": parameter \"{name}\" = {json}", c.name);
            let e = match find(&components, &(c.name.clone(), name.clone())) {
                Ok(e) => e,
                Err(e) => {
                    errors.push(format!("{what}: {e}"));
                    continue;
                }
            };
            match settable(&components, e).and_then(|v| typed_value(json, &v)) {
                Ok(value) => components[index].bindings.push((e.value_reference, value)),
                Err(e) => errors.push(format!("{what}: {e}")),
            }
        }
    }

    // What the whole-system FMU exposes.
    let exposed_names =
        file.outputs.iter().map(|o| ("output", &o.name)).chain(file.parameters.iter().map(|p| ("parameter", &p.name)));
    let mut names: Vec<&String> = Vec::new();
    for (kind, name) in exposed_names {
        if !is_structured_name(name) {
            errors.push(format!("{kind} \"{name}\": not a structured name (identifiers joined by dots)"));
        }
        if names.contains(&name) {
            errors.push(format!("{kind} \"{name}\" is declared twice (outputs and parameters share one namespace)"));
        }
        names.push(name);
    }
    let mut outputs = Vec::new();
    for o in &file.outputs {
        match find(&components, &o.from) {
            Ok(e) if variable(&components, e).spec.causality == Causality::Output => {
                outputs.push(Exposed { name: o.name.clone(), description: o.description.clone(), targets: vec![e] });
            }
            Ok(e) => errors.push(format!("output \"{}\": {} is not an output", o.name, path(&components, e))),
            Err(e) => errors.push(format!("output \"{}\": {e}", o.name)),
        }
    }
    let start_of = |components: &[Component], e: Endpoint| -> Option<Value> {
        match components[e.component].bindings.iter().find(|(vr, _)| *vr == e.value_reference) {
            Some((_, value)) => Some(value.clone()),
            None => variable(components, e).start.as_ref().map(Value::of_start),
        }
    };
    let mut parameters = Vec::new();
    for p in &file.parameters {
        if p.to.is_empty() {
            errors.push(format!("parameter \"{}\": no target", p.name));
            continue;
        }
        let mut targets = Vec::new();
        for target in &p.to {
            match find(&components, target).and_then(|e| settable(&components, e).map(|_| e)) {
                Ok(e) => targets.push(e),
                Err(e) => errors.push(format!("parameter \"{}\": target {}.{}: {e}", p.name, target.0, target.1)),
            }
        }
        let Some(&first) = targets.first() else { continue };
        let (v0, start0) = (variable(&components, first), start_of(&components, first));
        for &e in &targets[1..] {
            let v = variable(&components, e);
            let what =
                format!("parameter \"{}\": targets {} and {}", p.name, path(&components, first), path(&components, e));
            if v.var_type != v0.var_type || v.spec.unit != v0.spec.unit {
                errors.push(format!(
                    "{what} differ in type or unit ({} \"{}\", {} \"{}\")",
                    v0.var_type.xml_name(),
                    v0.spec.unit,
                    v.var_type.xml_name(),
                    v.spec.unit
                ));
            } else if start_of(&components, e) != start0 {
                errors.push(format!(
                    "{what} start at different values ({:?}, {:?}); the parameter's start is its first target's",
                    start0,
                    start_of(&components, e)
                ));
            }
        }
        if targets.len() == p.to.len() {
            parameters.push(Exposed { name: p.name.clone(), description: p.description.clone(), targets });
        }
    }

    if !errors.is_empty() {
        return Err(format!(
            "{} problem{} in the description:\n  {}",
            errors.len(),
            if errors.len() == 1 { "" } else { "s" },
            errors.join("\n  ")
        ));
    }
    Ok(System {
        name: file.name,
        description: file.description,
        experiment: DefaultExperiment { start_time: e.start_time, stop_time: e.stop_time, step_size: e.step_size },
        components,
        connections,
        outputs,
        parameters,
    })
}

// ---------------------------------------------------------------- SSP

/// The SSD namespaces (SSP 1.0 section 5).
const SSP_NAMESPACES: &str = "xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
     xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
     xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"";

/// `SystemStructure.ssd`: every component with the connectors the system
/// uses (connected, bound or exposed variables), its start values inline as
/// one ParameterSet named after the system (libcosim applies it at load,
/// ecos when `init` is given its name), the connections, the experiment.
pub fn ssd(system: &System) -> String {
    use std::fmt::Write;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<!-- Generated by fmu-pack system from the description {}.json (tools/systems/README.md). Do not edit. -->",
        xml::escape(&system.name)
    );
    let name = xml::escape(&system.name);
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription {SSP_NAMESPACES} version=\"1.0\" name=\"{name}\" generationTool=\"{}\">",
        xml::escape(xml::GENERATION_TOOL)
    );
    let _ = writeln!(x, "  <ssd:System name=\"{name}\" description=\"{}\">", xml::escape(&system.description));
    x.push_str("    <ssd:Elements>\n");
    for (index, c) in system.components.iter().enumerate() {
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">",
            xml::escape(&c.name),
            c.info.identifier
        );
        x.push_str("        <ssd:Connectors>\n");
        for v in &c.info.variables {
            let e = Endpoint { component: index, value_reference: v.value_reference };
            let used = system.connections.iter().any(|(a, b)| *a == e || *b == e)
                || c.bindings.iter().any(|(vr, _)| *vr == v.value_reference)
                || system.outputs.iter().chain(&system.parameters).any(|o| o.targets.contains(&e));
            if !used {
                continue;
            }
            let kind = match v.spec.causality {
                Causality::Input => "input",
                Causality::Output => "output",
                _ => "parameter",
            };
            let _ = writeln!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>",
                xml::escape(v.spec.name),
                v.var_type.xml_name()
            );
        }
        x.push_str("        </ssd:Connectors>\n");
        if !c.bindings.is_empty() {
            x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
            let _ = writeln!(
                x,
                "              <ssv:ParameterSet version=\"1.0\" name=\"{name}\">\n                <ssv:Parameters>"
            );
            for (vr, value) in &c.bindings {
                let v = &c.info.variables[*vr as usize];
                let _ = writeln!(
                    x,
                    "                  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
                    xml::escape(v.spec.name),
                    v.var_type.xml_name(),
                    xml::escape(&value.text())
                );
            }
            x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
            x.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for &(from, to) in &system.connections {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
            xml::escape(&system.components[from.component].name),
            xml::escape(system.variable(from).spec.name),
            xml::escape(&system.components[to.component].name),
            xml::escape(system.variable(to).spec.name)
        );
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    let e = &system.experiment;
    let _ = writeln!(
        x,
        "  <ssd:DefaultExperiment startTime=\"{}\" stopTime=\"{}\"/>",
        xml::real(e.start_time),
        xml::real(e.stop_time)
    );
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

// ---------------------------------------------------------------- the container FMU

/// The model identifier of fmpy's container binary.
pub const CONTAINER_IDENTIFIER: &str = "container_fmu";

/// fmpy's container: its binary for linux64 and the configuration version
/// it expects.
pub struct ContainerRuntime {
    pub binary: Vec<u8>,
    pub version: String,
}

impl ContainerRuntime {
    /// From fmpy's `container_fmu` package folder: `dir`, or the one in the
    /// project's `.venv` (installed by `make deps`, tests/requirements.txt).
    pub fn find(dir: Option<&Path>) -> Result<ContainerRuntime, String> {
        let dir = match dir {
            Some(d) => d.to_path_buf(),
            None => venv_container_dir().ok_or_else(|| {
                "fmpy's container_fmu package is not in .venv/lib/python3*/site-packages/fmpy \
                 (make deps installs fmpy); give its folder with --container DIR"
                    .to_string()
            })?,
        };
        let binary_path = dir.join("binaries/x86_64-linux/container_fmu.so");
        let binary = std::fs::read(&binary_path).map_err(|e| format!("{}: {e}", binary_path.display()))?;
        let init = dir.join("__init__.py");
        let source = std::fs::read_to_string(&init).map_err(|e| format!("{}: {e}", init.display()))?;
        // `__version__ = "0.1.0"`: the version container.json must declare.
        let version = source
            .lines()
            .find_map(|l| l.trim().strip_prefix("__version__"))
            .and_then(|rest| rest.split('"').nth(1))
            .ok_or_else(|| format!("{}: no __version__", init.display()))?
            .to_string();
        Ok(ContainerRuntime { binary, version })
    }
}

fn venv_container_dir() -> Option<PathBuf> {
    let lib = crate::workspace_root().join(".venv/lib");
    let mut pythons: Vec<PathBuf> = std::fs::read_dir(&lib).ok()?.flatten().map(|e| e.path()).collect();
    pythons.sort();
    pythons
        .into_iter()
        .map(|p| p.join("site-packages/fmpy/container_fmu"))
        .find(|d| d.join("binaries/x86_64-linux/container_fmu.so").is_file())
}

/// The container's variables, in value-reference order from 1 (its value
/// reference 0 is the time): the exposed outputs, the exposed parameters,
/// then every other start value of the description, which the container
/// sets at instantiation and reset but the model description does not
/// declare (they are the system's inner settings, not its interface).
fn container_variables(system: &System) -> Vec<(Option<&Exposed>, Causality, Vec<Endpoint>, Option<Value>)> {
    let mut out = Vec::new();
    for o in &system.outputs {
        out.push((Some(o), Causality::Output, o.targets.clone(), None));
    }
    for p in &system.parameters {
        out.push((Some(p), Causality::Parameter, p.targets.clone(), system.start(p.targets[0])));
    }
    for (index, c) in system.components.iter().enumerate() {
        for (vr, value) in &c.bindings {
            let e = Endpoint { component: index, value_reference: *vr };
            if !system.parameters.iter().any(|p| p.targets.contains(&e)) {
                out.push((None, Causality::Local, vec![e], Some(value.clone())));
            }
        }
    }
    out
}

/// The container's declaration: one variable per exposed signal, with the
/// unit, display unit and range of its (first) target.
pub fn container_info(system: &System) -> Result<ModelInfo, String> {
    let mut variables = Vec::new();
    for (i, (exposed, causality, targets, start)) in container_variables(system).into_iter().enumerate() {
        let Some(exposed) = exposed else { continue };
        let target = system.variable(targets[0]);
        let (variability, initial) = match causality {
            Causality::Output => match target.variability {
                v @ (Variability::Continuous | Variability::Discrete) => (v, Initial::Calculated),
                _ => (Variability::Discrete, Initial::Calculated),
            },
            _ => (Variability::Fixed, Initial::Exact),
        };
        let description =
            if exposed.description.is_empty() { target.spec.description } else { leak(&exposed.description) };
        let spec = fmu_runtime::variables::VarSpec {
            name: leak(&exposed.name),
            description,
            causality,
            variability: Some(variability),
            initial: Some(initial),
            derivative_of: "",
            ..target.spec
        };
        variables.push(VariableInfo {
            value_reference: i as u32 + 1,
            var_type: target.var_type,
            spec,
            variability,
            initial: Some(initial),
            start: start.as_ref().map(Value::to_start),
            derivative_of: None,
            depends_on: Vec::new(),
        });
    }
    // The GUID covers the interface and everything inside: each component's
    // block GUID, every start value and every connection.
    let mut inside = format!("system {}", system.name);
    for c in &system.components {
        inside += &format!("|{}={}{}", c.name, c.info.identifier, c.info.guid);
        for (vr, value) in &c.bindings {
            inside += &format!(",{vr}={value:?}");
        }
    }
    for (a, b) in &system.connections {
        inside += &format!("|{}:{}>{}:{}", a.component, a.value_reference, b.component, b.value_reference);
    }
    let guid = fmu_runtime::model_info::guid_of(&inside, &variables, 0);
    Ok(ModelInfo {
        identifier: CONTAINER_IDENTIFIER,
        description: leak(&system.description),
        guid,
        documentation: documentation(system),
        default_experiment: system.experiment,
        resources: &[],
        variables,
        states: Vec::new(),
        limits: Vec::new(),
        event_indicators: 0,
        derivative_dependencies: None,
    })
}

/// How the container couples its components, for its documentation page.
const EQ_COUPLING: fmu_runtime::Equation = fmu_runtime::Equation {
    text: "every communication point t_k = t0 + k h: each connection's output read and set on its input, \
           connection by connection in the description's order; then every component's fmi2DoStep(t_k, h)",
    source: "fmpy's FMU container (fmpy.container_fmu); the other masters' couplings and their O(h) \
             differences in tools/systems/README.md",
};

/// The container's `documentation/index.html` content: what the system is,
/// what it is made of and how it is coupled. Each block's equations are on
/// its own page (in its FMU, and in the docs site).
fn documentation(system: &System) -> Documentation {
    let components: Vec<String> =
        system.components.iter().map(|c| format!("{} ({})", c.name, c.info.identifier)).collect();
    let purpose = format!(
        "{} The whole system as one FMU: {} components ({}) and {} connections, declared once in \
         tools/systems/{}.json; its outputs and parameters below are the description's exposed signals, \
         each a component's variable.",
        system.description,
        components.len(),
        components.join(", "),
        system.connections.len(),
        system.name
    );
    Documentation {
        // Not one IMPACT block: the catalogue lists a system apart.
        impact_name: "",
        purpose: leak(&purpose),
        equations: std::slice::from_ref(&EQ_COUPLING),
        default_data: leak(&format!(
            "The components' parameters as tools/systems/{}.json sets them (the same start values as the \
             SSP's parameter bindings); every other value is the block's own default.",
            system.name
        )),
        limitations: "Fixed-step co-simulation at the container's communication step (inputs held over a \
            step); results differ from other masters' couplings at O(h). The nested FMUs are the blocks' own \
            FMUs under resources/, run by fmpy's container binary.",
    }
}

/// The container's `modelDescription.xml`.
pub fn container_model_description(system: &System, info: &ModelInfo) -> Result<String, String> {
    use std::fmt::Write;
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<!-- Generated by fmu-pack system from the description {}.json (tools/systems/README.md); \
         the binary is fmpy's FMU container. Do not edit. -->",
        xml::escape(&system.name)
    );
    let _ = writeln!(
        x,
        "<fmiModelDescription\n  fmiVersion=\"2.0\"\n  modelName=\"{}\"\n  guid=\"{}\"\n  description=\"{}\"\n  \
         generationTool=\"{}\"\n  variableNamingConvention=\"structured\"\n  numberOfEventIndicators=\"0\">",
        xml::escape(&system.name),
        xml::escape(&info.guid),
        xml::escape(&xml::one_line(info.description)),
        xml::escape(xml::GENERATION_TOOL)
    );
    // What fmpy's container implements (its fmi2.rs): internal steps of the
    // experiment's stepSize up to each communication point (so a
    // communication step must be a multiple of it), no FMU state, no
    // directional derivatives.
    let _ = writeln!(
        x,
        "  <CoSimulation\n    modelIdentifier=\"{CONTAINER_IDENTIFIER}\"\n    canHandleVariableCommunicationStepSize=\"false\"\n    \
         canInterpolateInputs=\"false\"\n    maxOutputDerivativeOrder=\"0\"\n    canRunAsynchronuously=\"false\"\n    \
         canBeInstantiatedOnlyOncePerProcess=\"false\"\n    canNotUseMemoryManagementFunctions=\"true\"\n    \
         canGetAndSetFMUstate=\"false\"\n    canSerializeFMUstate=\"false\"\n    providesDirectionalDerivative=\"false\"/>"
    );
    xml::write_unit_definitions(&mut x, &info.units());
    x.push_str("  <LogCategories>\n");
    for (category, description) in [
        ("logStatusError", "Errors of the container and of its components"),
        ("logFMICalls", "The FMI calls the container makes on its components"),
        ("logNested", "Messages of the components, prefixed with the component's name"),
    ] {
        let _ = writeln!(x, "    <Category name=\"{category}\" description=\"{description}\"/>");
    }
    x.push_str("  </LogCategories>\n");
    let e = &info.default_experiment;
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" stepSize=\"{}\"/>",
        xml::real(e.start_time),
        xml::real(e.stop_time),
        xml::real(e.step_size)
    );
    x.push_str("  <ModelVariables>\n");
    x.push_str("    <!-- index 1: the container's value reference 0 is the time -->\n");
    x.push_str(
        "    <ScalarVariable name=\"time\" valueReference=\"0\" description=\"Simulation time\" \
         causality=\"independent\" variability=\"continuous\">\n      <Real/>\n    </ScalarVariable>\n",
    );
    for v in &info.variables {
        xml::write_scalar_variable(&mut x, v)?;
    }
    x.push_str("  </ModelVariables>\n");
    xml::write_model_structure(&mut x, info)?;
    x.push_str("</fmiModelDescription>\n");
    Ok(x)
}

/// The container's configuration, `resources/container.json`.
pub fn container_configuration(system: &System, info: &ModelInfo, version: &str) -> String {
    let variable_type = |ty: VarType| match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    };
    let components: Vec<Json> = system
        .components
        .iter()
        .map(|c| {
            serde_json::json!({
                "fmiMajorVersion": "2",
                "name": c.name,
                "instantiationToken": c.info.guid,
                "modelIdentifier": c.info.identifier,
                // resources/<Identifier>/: one extracted copy per block, shared by its instances.
                "path": c.info.identifier,
            })
        })
        .collect();
    let variables: Vec<Json> = container_variables(system)
        .into_iter()
        .map(|(_, _, targets, start)| {
            let mappings: Vec<Json> = targets
                .iter()
                .map(|e| serde_json::json!({"component": e.component, "valueReference": e.value_reference}))
                .collect();
            let mut v = serde_json::json!({
                "variableType": variable_type(system.variable(targets[0]).var_type),
                "mappings": mappings,
            });
            if let Some(start) = start {
                v["start"] = serde_json::json!([start.text()]);
            }
            v
        })
        .collect();
    let connections: Vec<Json> = system
        .connections
        .iter()
        .map(|&(from, to)| {
            serde_json::json!({
                "variableType": variable_type(system.variable(from).var_type),
                "srcComponent": from.component,
                "srcValueReferences": [from.value_reference],
                "dstComponent": to.component,
                "dstValueReferences": [to.value_reference],
            })
        })
        .collect();
    let configuration = serde_json::json!({
        "containerVersion": version,
        "instantiationToken": info.guid,
        "fixedStepSize": system.experiment.step_size,
        "parallelDoStep": false,
        "components": components,
        "variables": variables,
        "connections": connections,
    });
    serde_json::to_string_pretty(&configuration).expect("JSON values serialize") + "\n"
}

// ---------------------------------------------------------------- the archives

/// The bytes of `dir/<Identifier>.fmu` for every block the system uses,
/// each checked to carry its declaration's GUID.
pub fn read_fmus(system: &System, dir: &Path) -> Result<Vec<(&'static str, Vec<u8>)>, String> {
    let mut out = Vec::new();
    for identifier in system.identifiers() {
        let path = dir.join(format!("{identifier}.fmu"));
        let bytes = std::fs::read(&path).map_err(|e| format!("{}: {e} (fmu-pack build writes it)", path.display()))?;
        let model_description = fmu::read_entry(&path, "modelDescription.xml")?;
        let guid = model_description.split("guid=\"").nth(1).and_then(|rest| rest.split('"').next());
        let expected = &system.components.iter().find(|c| c.info.identifier == identifier).expect("used").info.guid;
        if guid != Some(expected.as_str()) {
            return Err(format!(
                "{}: GUID {} is not the declaration's {expected}; the FMU is stale, run fmu-pack build {identifier}",
                path.display(),
                guid.unwrap_or("(none)")
            ));
        }
        out.push((identifier, bytes));
    }
    Ok(out)
}

/// `DIR/<name>.ssp`.
pub fn ssp_archive(system: &System, fmus: &[(&'static str, Vec<u8>)]) -> Result<Vec<u8>, String> {
    let ssd = ssd(system);
    let mut entries = vec![ZipEntry { path: "SystemStructure.ssd".into(), bytes: ssd.as_bytes(), executable: false }];
    for (identifier, bytes) in fmus {
        entries.push(ZipEntry { path: format!("resources/{identifier}.fmu"), bytes, executable: false });
    }
    fmu::zip(&entries)
}

/// Every entry of a zip archive: (name, bytes, executable).
fn unzip(bytes: &[u8]) -> Result<Vec<(String, Vec<u8>, bool)>, String> {
    let mut zip = zip::ZipArchive::new(Cursor::new(bytes)).map_err(|e| format!("not a zip archive ({e})"))?;
    let mut out = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(|e| e.to_string())?;
        if entry.is_dir() {
            continue;
        }
        let mut data = Vec::with_capacity(entry.size() as usize);
        entry.read_to_end(&mut data).map_err(|e| format!("{}: {e}", entry.name()))?;
        let executable = entry.unix_mode().is_some_and(|m| m & 0o111 != 0);
        out.push((entry.name().to_string(), data, executable));
    }
    Ok(out)
}

/// `DIR/<name>.fmu`: fmpy's container binary, our model description and
/// configuration, and every block's FMU extracted under `resources/<Identifier>/`.
pub fn container_archive(
    system: &System,
    fmus: &[(&'static str, Vec<u8>)],
    runtime: &ContainerRuntime,
) -> Result<Vec<u8>, String> {
    let info = container_info(system)?;
    let model_description = container_model_description(system, &info)?;
    let configuration = container_configuration(system, &info, &runtime.version);
    let documentation = crate::doc::render_as(&info, "systems", &system.name, "Co-Simulation")?;
    let mut nested = Vec::new();
    for (identifier, bytes) in fmus {
        for (name, data, executable) in unzip(bytes).map_err(|e| format!("{identifier}.fmu: {e}"))? {
            nested.push((format!("resources/{identifier}/{name}"), data, executable));
        }
    }
    let mut entries = vec![
        ZipEntry { path: "modelDescription.xml".into(), bytes: model_description.as_bytes(), executable: false },
        ZipEntry {
            path: format!("binaries/{}/{CONTAINER_IDENTIFIER}.so", fmu::PLATFORM),
            bytes: &runtime.binary,
            executable: true,
        },
        ZipEntry { path: "resources/container.json".into(), bytes: configuration.as_bytes(), executable: false },
        ZipEntry { path: "documentation/index.html".into(), bytes: documentation.as_bytes(), executable: false },
    ];
    entries.extend(nested.iter().map(|(path, bytes, executable)| ZipEntry {
        path: path.clone(),
        bytes,
        executable: *executable,
    }));
    fmu::zip(&entries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::libraries::{LIBRARIES, all_blocks};

    fn demo_vehicle() -> String {
        std::fs::read_to_string(crate::workspace_root().join("tools/systems/DemoVehicle.json")).unwrap()
    }

    /// An engine loaded by windage: the shaft pair of the IMPACT summary's normal causality.
    const SMALL: &str = r#"{
      "name": "Small", "description": "engine and windage",
      "experiment": {"startTime": 0.0, "stopTime": 1.0, "stepSize": 0.01},
      "components": [
        {"name": "engine", "fmu": "EngineSpeedOut", "parameters": {"ratedPower": 200000.0, "on": true}},
        {"name": "load", "fmu": "Windage", "parameters": {}}
      ],
      "connections": [
        {"from": ["engine", "shaft.speed"], "to": ["load", "shaft.speed"]},
        {"from": ["load", "shaft.torque"], "to": ["engine", "shaft.torque"]}
      ],
      "outputs": [{"name": "engine.speed", "from": ["engine", "shaft.speed"]}],
      "parameters": [{"name": "engine.ratedPower", "to": [["engine", "ratedPower"]], "description": "P"}]
    }"#;

    fn load_text(text: &str) -> Result<System, String> {
        load(text, &all_blocks(LIBRARIES))
    }

    fn edited(from: &str, to: &str) -> String {
        assert!(SMALL.contains(from), "{from}");
        SMALL.replacen(from, to, 1)
    }

    #[test]
    fn the_demo_vehicle_resolves_against_the_blocks() {
        let system = load_text(&demo_vehicle()).unwrap();
        assert_eq!(system.name, "DemoVehicle");
        assert!(system.components.len() >= 10 && system.connections.len() >= 20);
        // Every input is connected at most once (load refuses otherwise) and
        // the container has an output for each of the main signals.
        let info = container_info(&system).unwrap();
        assert!(info.variables.iter().any(|v| v.spec.name == "vehicle.speed" && v.spec.unit == "m/s"));
        assert!(
            info.variables.iter().any(|v| v.spec.causality == Causality::Parameter && v.var_type == VarType::String)
        );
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

    #[test]
    fn the_ssd_lists_connectors_bindings_and_connections() {
        let ssd = ssd(&load_text(SMALL).unwrap());
        assert!(ssd.contains(r#"<ssd:Component name="engine" type="application/x-fmu-sharedlibrary" source="resources/EngineSpeedOut.fmu">"#));
        assert!(ssd.contains(r#"<ssd:Connector name="ratedPower" kind="parameter"><ssc:Real/></ssd:Connector>"#));
        assert!(ssd.contains(r#"<ssd:Connector name="on" kind="input"><ssc:Boolean/></ssd:Connector>"#));
        assert!(ssd.contains(r#"<ssv:Parameter name="ratedPower"><ssv:Real value="200000"/></ssv:Parameter>"#));
        assert!(ssd.contains(r#"<ssv:Parameter name="on"><ssv:Boolean value="true"/></ssv:Parameter>"#));
        assert!(ssd.contains(r#"<ssd:Connection startElement="load" startConnector="shaft.torque" endElement="engine" endConnector="shaft.torque"/>"#));
        assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0" stopTime="1"/>"#));
        // Windage has no binding: no empty ParameterBindings (the schema needs one at least).
        let load_part = &ssd[ssd.find("name=\"load\"").unwrap()..];
        assert!(!load_part[..load_part.find("</ssd:Component>").unwrap()].contains("ParameterBindings"));
    }

    #[test]
    fn the_container_maps_outputs_parameters_and_inner_settings() {
        let s = load_text(SMALL).unwrap();
        let info = container_info(&s).unwrap();
        let names: Vec<&str> = info.variables.iter().map(|v| v.spec.name).collect();
        assert_eq!(names, ["engine.speed", "engine.ratedPower"]);
        assert_eq!(info.variables[0].value_reference, 1, "0 is the container's time");
        assert_eq!(info.variables[1].start, Some(Start::Real(200000.0)));
        assert_eq!(info.variables[0].spec.unit, "rad/s");
        let md = container_model_description(&s, &info).unwrap();
        assert!(md.contains("modelIdentifier=\"container_fmu\"") && md.contains("modelName=\"Small\""));
        assert!(md.contains("<ScalarVariable name=\"time\" valueReference=\"0\""));
        assert!(md.contains("<Unknown index=\"2\" dependencies=\"\"/>"), "{md}");
        let config: Json = serde_json::from_str(&container_configuration(&s, &info, "0.1.0")).unwrap();
        assert_eq!(config["instantiationToken"], info.guid.as_str());
        assert_eq!(config["fixedStepSize"], 0.01);
        let variables = config["variables"].as_array().unwrap();
        // engine.speed, engine.ratedPower, then the inner setting "on".
        assert_eq!(variables.len(), 3);
        assert_eq!(variables[2]["variableType"], "Boolean");
        assert_eq!(variables[2]["start"][0], "true");
        assert_eq!(config["connections"][1]["srcComponent"], 1);
        assert_eq!(config["components"][1]["path"], "Windage");
        // The GUID follows what is inside.
        let other = load_text(&SMALL.replace("\"on\": true", "\"on\": false")).unwrap();
        assert_ne!(container_info(&other).unwrap().guid, info.guid);
    }
}
