//! `fmu-pack system`: a system of blocks (the demonstration vehicle,
//! `tools/systems/DemoVehicle.json`, is one) declared once in a JSON
//! description (the format is `tools/systems/README.md`), checked against
//! the blocks' own declarations and written two ways:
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
//!
//! - `load.rs`: the description read and checked into a [`System`] ([`load()`]);
//! - `ssp.rs`: the SSP archive ([`ssp_archive`]);
//! - `container.rs`: the whole-system FMU ([`container_archive`]).

mod container;
mod load;
mod ssp;
#[cfg(test)]
mod test_systems;

use std::path::Path;

use fmu_runtime::model_info::VariableInfo;
use fmu_runtime::{DefaultExperiment, ModelInfo};

use crate::view::Start;
use crate::{fmu, xml};

pub use container::{
    CONTAINER_IDENTIFIER, ContainerInfo, ContainerRuntime, container_archive, container_configuration, container_info,
    container_model_description,
};
pub use load::{LoadError, load};
pub use ssp::{ssd, ssp_archive};

/// A value of one variable, typed by the variable's declaration.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    fn of_start(start: Start<'_>) -> Value {
        match start {
            Start::Real(x) => Value::Real(x),
            Start::Integer(i) => Value::Integer(i),
            Start::Boolean(b) => Value::Boolean(b),
            Start::String(s) => Value::String(s.to_string()),
        }
    }

    /// The value as the writers take a start value, borrowing its text.
    pub fn as_start(&self) -> Start<'_> {
        match self {
            Value::Real(x) => Start::Real(*x),
            Value::Integer(i) => Start::Integer(*i),
            Value::Boolean(b) => Start::Boolean(*b),
            Value::String(s) => Start::String(s),
        }
    }

    /// The text XML and the container's configuration use: Reals that parse
    /// back exactly, Booleans as `true`/`false`.
    pub fn text(&self) -> String {
        xml::start_text(&self.as_start())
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
        self.start_ref(e).map(Value::of_start)
    }

    /// [`System::start`], borrowed from the description or the declaration.
    pub fn start_ref(&self, e: Endpoint) -> Option<Start<'_>> {
        let c = &self.components[e.component];
        match c.bindings.iter().find(|(vr, _)| *vr == e.value_reference) {
            Some((_, value)) => Some(value.as_start()),
            None => self.variable(e).start.as_ref().map(Start::of),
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

/// The bytes of `dir/<Identifier>.fmu` for every block the system uses,
/// each checked to carry its declaration's GUID. Both archives embed them.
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
