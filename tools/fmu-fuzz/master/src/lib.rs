//! A small FMI 2.0 Co-Simulation master on the `fmi` crate's importer
//! (rust-fmi): load an FMU, set start values by name, step with a fixed
//! communication step, read the Real outputs. No `unsafe` here: the
//! importer owns the C calls. Used by `tests/every_fmu.rs` and by the
//! `fmu-master` command that tests/fmi/test_masters.py compares with fmpy.
//! [`system`] runs a whole system description with fixed-step Jacobi.

pub mod system;

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::schema::fmi2::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;

/// A start value given by a user: `true`/`false`, or a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Number(f64),
    Bool(bool),
}

impl Value {
    pub fn parse(text: &str) -> Result<Value, String> {
        match text {
            "true" => Ok(Value::Bool(true)),
            "false" => Ok(Value::Bool(false)),
            _ => text.parse().map(Value::Number).map_err(|_| format!("\"{text}\" is neither a number nor a Boolean")),
        }
    }
}

/// An extracted FMU with its model description.
pub struct Fmu {
    pub import: Fmi2Import,
}

/// The base type of a variable, as far as this master sets and reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    Other,
}

impl Fmu {
    pub fn load(path: &Path) -> Result<Fmu, String> {
        let import: Fmi2Import = fmi::import::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Fmu { import })
    }

    pub fn identifier(&self) -> String {
        self.import.model_description().model_name.clone()
    }

    /// (name, value reference, kind) of every variable.
    pub fn variables(&self) -> Vec<(String, u32, Kind, Causality)> {
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| {
                let kind = match v.elem {
                    ScalarVariableElement::Real(_) => Kind::Real,
                    ScalarVariableElement::Integer(_) => Kind::Integer,
                    ScalarVariableElement::Boolean(_) => Kind::Boolean,
                    _ => Kind::Other,
                };
                (v.name.clone(), v.value_reference, kind, v.causality.clone())
            })
            .collect()
    }

    /// (name, value reference) of every Real output, in declaration order.
    pub fn real_outputs(&self) -> Vec<(String, u32)> {
        self.variables()
            .into_iter()
            .filter(|(_, _, k, c)| *k == Kind::Real && *c == Causality::Output)
            .map(|(n, vr, _, _)| (n, vr))
            .collect()
    }

    /// The DefaultExperiment's (step size, stop time), with the fallbacks fmpy uses.
    pub fn default_experiment(&self) -> (f64, f64) {
        let de = self.import.model_description().default_experiment.as_ref();
        let step = de.and_then(|d| d.step_size).unwrap_or(1e-2);
        let stop = de.and_then(|d| d.stop_time).unwrap_or(1.0);
        (step, stop)
    }
}

/// One running instance with its communication time.
pub struct Session {
    pub instance: InstanceCS,
    pub time: f64,
    outputs: Vec<u32>,
}

fn fail<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> String + '_ {
    move |e| format!("{what}: {e:?}")
}

impl Session {
    /// Instantiates, sets up an experiment from t = 0 without a stop time,
    /// sets the start values in initialization mode, and initializes.
    pub fn start(fmu: &Fmu, name: &str, start_values: &[(String, Value)]) -> Result<Session, String> {
        let instance = fmu.import.instantiate_cs(name, false, false).map_err(fail("fmi2Instantiate"))?;
        let outputs = fmu.real_outputs().into_iter().map(|(_, vr)| vr).collect();
        let mut session = Session { instance, time: 0.0, outputs };
        session.initialize(fmu, start_values)?;
        Ok(session)
    }

    /// fmi2Reset, then the same initialization as [`Session::start`].
    pub fn restart(&mut self, fmu: &Fmu, start_values: &[(String, Value)]) -> Result<(), String> {
        Common::reset(&mut self.instance).map_err(fail("fmi2Reset"))?;
        self.initialize(fmu, start_values)
    }

    fn initialize(&mut self, fmu: &Fmu, start_values: &[(String, Value)]) -> Result<(), String> {
        let instance = &mut self.instance;
        Common::setup_experiment(instance, None, 0.0, None).map_err(fail("fmi2SetupExperiment"))?;
        Common::enter_initialization_mode(instance).map_err(fail("fmi2EnterInitializationMode"))?;
        let vars = fmu.variables();
        for (name, value) in start_values {
            let (_, vr, kind, _) =
                vars.iter().find(|v| &v.0 == name).ok_or_else(|| format!("no variable \"{name}\""))?;
            match (kind, value) {
                (Kind::Real, Value::Number(x)) => Common::set_real(instance, &[*vr], &[*x]).map(|_| ()),
                (Kind::Integer, Value::Number(x)) => Common::set_integer(instance, &[*vr], &[*x as i32]).map(|_| ()),
                (Kind::Boolean, Value::Bool(b)) => Common::set_boolean(instance, &[*vr], &[*b as i32]).map(|_| ()),
                _ => return Err(format!("\"{name}\" cannot take {value:?}")),
            }
            .map_err(fail("fmi2Set"))?;
        }
        Common::exit_initialization_mode(instance).map_err(fail("fmi2ExitInitializationMode"))?;
        self.time = 0.0;
        Ok(())
    }

    /// One communication step of h; the time advances by t += h, as fmpy's does.
    pub fn step(&mut self, h: f64) -> Result<(), String> {
        CoSimulation::do_step(&self.instance, self.time, h, true).map_err(fail("fmi2DoStep"))?;
        self.time += h;
        Ok(())
    }

    /// Every Real output, in declaration order.
    pub fn outputs(&mut self) -> Result<Vec<f64>, String> {
        let mut values = vec![0.0; self.outputs.len()];
        Common::get_real(&mut self.instance, &self.outputs, &mut values).map_err(fail("fmi2GetReal"))?;
        Ok(values)
    }
}
