//! The whole system as one FMI 2.0 Co-Simulation FMU: fmpy's FMU container
//! (`fmpy.container_fmu`). Its binary is fmpy's; the model description,
//! `resources/container.json`, the documentation page and the nested FMUs
//! under `resources/<Identifier>/` are written here.

use std::fmt::Write;
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};

use fmu_runtime::DefaultExperiment;
use fmu_runtime::variables::{Causality, Initial, VarType, Variability};
use serde_json::Value as Json;

use super::{Endpoint, Exposed, System};
use crate::fmu::{self, ZipEntry};
use crate::view::{self, DocumentationText, Model, Spec, Start, Variable};
use crate::xml;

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

/// One variable of the container: what it maps to in the components.
struct ContainerVariable<'s> {
    /// The signal the model description declares; None for an inner setting.
    exposed: Option<&'s Exposed>,
    causality: Causality,
    targets: Vec<Endpoint>,
    start: Option<Start<'s>>,
}

/// The container's variables, in value-reference order from 1 (its value
/// reference 0 is the time): the exposed outputs, the exposed parameters,
/// then every other start value of the description, which the container
/// sets at instantiation and reset but the model description does not
/// declare (they are the system's inner settings, not its interface).
fn container_variables(system: &System) -> Vec<ContainerVariable<'_>> {
    let mut out = Vec::new();
    for o in &system.outputs {
        let (causality, targets) = (Causality::Output, o.targets.clone());
        out.push(ContainerVariable { exposed: Some(o), causality, targets, start: None });
    }
    for p in &system.parameters {
        let (causality, targets, start) = (Causality::Parameter, p.targets.clone(), system.start_ref(p.targets[0]));
        out.push(ContainerVariable { exposed: Some(p), causality, targets, start });
    }
    for (index, c) in system.components.iter().enumerate() {
        for (vr, value) in &c.bindings {
            let e = Endpoint { component: index, value_reference: *vr };
            if !system.parameters.iter().any(|p| p.targets.contains(&e)) {
                let (causality, start) = (Causality::Local, Some(value.as_start()));
                out.push(ContainerVariable { exposed: None, causality, targets: vec![e], start });
            }
        }
    }
    out
}

/// The container's declaration. It owns what the description adds to the
/// components' declarations (the GUID, the documentation's text); its
/// variables borrow their names from the system and the rest from their
/// targets' declarations.
pub struct ContainerInfo<'s> {
    pub guid: String,
    /// One per exposed signal, from value reference 1.
    pub variables: Vec<Variable<'s>>,
    description: &'s str,
    default_experiment: DefaultExperiment,
    purpose: String,
    default_data: String,
}

impl ContainerInfo<'_> {
    /// The declaration as the model-description and documentation writers read it.
    pub fn model(&self) -> Model<'_> {
        Model {
            identifier: CONTAINER_IDENTIFIER,
            description: self.description,
            guid: &self.guid,
            documentation: DocumentationText {
                // Not one IMPACT block: the catalogue lists a system apart.
                impact_name: "",
                purpose: &self.purpose,
                equations: std::slice::from_ref(&EQ_COUPLING),
                default_data: &self.default_data,
                limitations: LIMITATIONS,
            },
            default_experiment: self.default_experiment,
            resources: &[],
            variables: self.variables.clone(),
            states: &[],
            event_indicators: 0,
            derivative_dependencies: None,
        }
    }
}

/// The container's declaration: one variable per exposed signal, with the
/// unit, display unit and range of its (first) target.
pub fn container_info(system: &System) -> Result<ContainerInfo<'_>, String> {
    let mut variables = Vec::new();
    for (i, variable) in container_variables(system).into_iter().enumerate() {
        let Some(exposed) = variable.exposed else { continue };
        let target = Variable::of(system.variable(variable.targets[0]));
        let causality = variable.causality;
        let (variability, initial) = match causality {
            Causality::Output => match target.variability {
                v @ (Variability::Continuous | Variability::Discrete) => (v, Initial::Calculated),
                _ => (Variability::Discrete, Initial::Calculated),
            },
            _ => (Variability::Fixed, Initial::Exact),
        };
        let description =
            if exposed.description.is_empty() { target.spec.description } else { exposed.description.as_str() };
        variables.push(Variable {
            value_reference: i as u32 + 1,
            var_type: target.var_type,
            spec: Spec { name: &exposed.name, description, causality, ..target.spec },
            variability,
            initial: Some(initial),
            start: variable.start,
            derivative_of: None,
            depends_on: &[],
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
    Ok(ContainerInfo {
        guid: view::guid_of(&inside, &variables, 0),
        variables,
        description: &system.description,
        default_experiment: system.experiment,
        purpose: purpose(system),
        default_data: format!(
            "The components' parameters as tools/systems/{}.json sets them (the same start values as the \
             SSP's parameter bindings); every other value is the block's own default.",
            system.name
        ),
    })
}

/// How the container couples its components, for its documentation page.
const EQ_COUPLING: fmu_runtime::Equation = fmu_runtime::Equation {
    text: "every communication point t_k = t0 + k h: each connection's output read and set on its input, \
           connection by connection in the description's order; then every component's fmi2DoStep(t_k, h)",
    source: "fmpy's FMU container (fmpy.container_fmu); the other masters' couplings and their O(h) \
             differences in tools/systems/README.md",
};

/// The limitations the container's documentation page states.
const LIMITATIONS: &str = "Fixed-step co-simulation at the container's communication step (inputs held over a \
    step); results differ from other masters' couplings at O(h). The nested FMUs are the blocks' own \
    FMUs under resources/, run by fmpy's container binary.";

/// The head of the container's `documentation/index.html`: what the system
/// is and what it is made of. Each block's equations are on its own page
/// (in its FMU, and in the docs site).
fn purpose(system: &System) -> String {
    let components: Vec<String> =
        system.components.iter().map(|c| format!("{} ({})", c.name, c.info.identifier)).collect();
    format!(
        "{} The whole system as one FMU: {} components ({}) and {} connections, declared once in \
         tools/systems/{}.json; its outputs and parameters below are the description's exposed signals, \
         each a component's variable.",
        system.description,
        components.len(),
        components.join(", "),
        system.connections.len(),
        system.name
    )
}

/// The container's `modelDescription.xml`.
pub fn container_model_description(system: &System, info: &ContainerInfo<'_>) -> Result<String, String> {
    let model = info.model();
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
        xml::escape(&xml::one_line(model.description)),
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
    xml::write_unit_definitions(&mut x, &model.units());
    x.push_str("  <LogCategories>\n");
    for (category, description) in [
        ("logStatusError", "Errors of the container and of its components"),
        ("logFMICalls", "The FMI calls the container makes on its components"),
        ("logNested", "Messages of the components, prefixed with the component's name"),
    ] {
        let _ = writeln!(x, "    <Category name=\"{category}\" description=\"{description}\"/>");
    }
    x.push_str("  </LogCategories>\n");
    let e = &model.default_experiment;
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
    for v in &model.variables {
        xml::write_scalar_variable(&mut x, v)?;
    }
    x.push_str("  </ModelVariables>\n");
    xml::write_model_structure(&mut x, &model)?;
    x.push_str("</fmiModelDescription>\n");
    Ok(x)
}

/// The container's configuration, `resources/container.json`.
pub fn container_configuration(system: &System, info: &ContainerInfo<'_>, version: &str) -> String {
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
        .map(|ContainerVariable { targets, start, .. }| {
            let mappings: Vec<Json> = targets
                .iter()
                .map(|e| serde_json::json!({"component": e.component, "valueReference": e.value_reference}))
                .collect();
            let mut v = serde_json::json!({
                "variableType": variable_type(system.variable(targets[0]).var_type),
                "mappings": mappings,
            });
            if let Some(start) = start {
                v["start"] = serde_json::json!([xml::start_text(&start)]);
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
    let documentation = crate::doc::render_as(&info.model(), "systems", &system.name, "Co-Simulation")?;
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
    use crate::system::test_systems::{SMALL, demo_vehicle, load_text};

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
