//! One FMU instance of a block, in safe Rust: values, time, the
//! Co-Simulation step, the Model Exchange modes, and FMU states. The FFI module holds it inside its component (the step path
//! calls it as `Instance<B>`, every other call as `dyn Model`); Rust code
//! (tests, benchmarks, `crate::testing`) can drive it directly with the
//! same calls.
//!
//! The state machine's guard is not here: [`crate::component::dispatch`]
//! checks the table before any of these methods runs, and moves the instance
//! to `Error` when one of them fails.

use std::path::PathBuf;

use crate::block::{Block, Log, Resources};
use crate::error::{ErrorKind, FmiError};
use crate::integrator::{Rk4, max_step_vr};
use crate::limits::Limit;
use crate::model_info::describe;
use crate::snapshot::Snapshot;
use crate::state_machine::{Interface, ModelState};
use crate::variables::{Causality, Field, VarType, Variability, Variable};

/// What `fmi2NewDiscreteStates` reports (FMI 2.0 section 3.2.2,
/// `fmi2EventInfo`): one pass of `discrete_update` settles an event, so no
/// further pass is ever needed, and no block ends the simulation itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    /// The event changed a continuous state (a reset, a clamp onto a
    /// bound): the master must restart its integrator from the new values.
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if the block has one ahead.
    pub next_event_time: Option<f64>,
}

/// The object-safe face of an instance, used by the C boundary.
pub trait Model: Send {
    fn state(&self) -> ModelState;
    fn set_state(&mut self, state: ModelState);
    /// The interface it was instantiated for.
    fn interface(&self) -> Interface;
    fn identifier(&self) -> &'static str;
    fn guid(&self) -> &str;
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError>;
    fn enter_initialization_mode(&mut self) -> Result<(), FmiError>;
    fn exit_initialization_mode(&mut self) -> Result<(), FmiError>;
    fn terminate(&mut self) -> Result<(), FmiError>;
    fn reset(&mut self);
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError>;
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError>;
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError>;
    /// Calls `each(i, value)` for the i-th requested String variable.
    fn get_string(&mut self, vrs: &[u32], each: &mut dyn FnMut(usize, &str)) -> Result<(), FmiError>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError>;
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError>;
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError>;
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError>;
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), FmiError>;
    fn snapshot(&self) -> Snapshot;
    fn restore(&mut self, snapshot: &Snapshot) -> Result<(), FmiError>;
    fn last_successful_time(&self) -> f64;
    /// Whether the block ended the simulation itself (what
    /// `fmi2GetBooleanStatus(fmi2Terminated)` reports). No block of this
    /// project does: a physical impossibility is an error instead.
    fn terminated_by_model(&self) -> bool;

    // Model Exchange (FMI 2.0 chapter 3); the guard admits these only on a
    // Model Exchange instance.
    fn enter_event_mode(&mut self) -> Result<(), FmiError>;
    /// Runs `discrete_update` at the event, clamps the states onto the
    /// bounds they passed, and reports the next time event.
    fn new_discrete_states(&mut self, log: &mut dyn Log) -> Result<EventInfo, FmiError>;
    fn enter_continuous_time_mode(&mut self) -> Result<(), FmiError>;
    /// Whether the master must enter Event Mode after this integrator step.
    fn completed_integrator_step(&mut self) -> Result<bool, FmiError>;
    fn set_time(&mut self, time: f64) -> Result<(), FmiError>;
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmiError>;
    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmiError>;
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError>;
    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmiError>;
    fn get_nominals_of_continuous_states(&mut self, nominals: &mut [f64]) -> Result<(), FmiError>;
}

/// The values `fmi2SetReal` accepts for one value reference in one class
/// of states, `lo <= x <= hi`: the declared range of a parameter, every
/// finite value of an input, nothing (`lo > hi`) where the variable may not
/// be set or is not a Real. NaN and the infinities fail the test too. Made
/// once from the declaration, so the step path tests two numbers and
/// interprets no spec.
#[derive(Clone, Copy, Debug)]
struct Accepted {
    lo: f64,
    hi: f64,
}

impl Accepted {
    const NOTHING: Accepted = Accepted { lo: f64::INFINITY, hi: f64::NEG_INFINITY };

    /// What a Real that is [`settable`] accepts: a parameter its declared
    /// range, an input every finite value.
    fn of<B>(var: &Variable<B>, while_stepping: bool) -> Accepted {
        let spec = &var.spec;
        if var.field.var_type() != VarType::Real || !settable(var, while_stepping) {
            return Accepted::NOTHING;
        }
        match spec.causality {
            Causality::Parameter => Accepted { lo: spec.min.max(-f64::MAX), hi: spec.max.min(f64::MAX) },
            _ => Accepted { lo: -f64::MAX, hi: f64::MAX },
        }
    }

    #[inline(always)]
    fn accepts(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// Whether `var` may be set, before stepping (Instantiated and
/// InitializationMode: inputs and parameters) or while stepping (inputs and
/// tunable parameters): FMI 2.0.4 section 4.2.4, the table of which
/// variables may be set in which state. The one encoding of that rule.
fn settable<B>(var: &Variable<B>, while_stepping: bool) -> bool {
    let spec = &var.spec;
    match (spec.causality, spec.variability(var.field.var_type())) {
        (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => true,
        (Causality::Parameter, Variability::Fixed) => !while_stepping,
        _ => false,
    }
}

/// Whether `state` counts as stepping for [`settable`].
#[inline(always)]
fn stepping(state: ModelState) -> bool {
    !matches!(state, ModelState::Instantiated | ModelState::InitializationMode)
}

/// A block's instance.
pub struct Instance<B: Block> {
    /// The block's fields. Set inputs and parameters through the instance
    /// (`set_real`), which keeps [`Instance::reals`] in step.
    pub block: B,
    /// Every Real variable's value by value reference (other slots unused),
    /// so `fmi2GetReal` is an indexed read. `fmi2SetReal` writes an input or
    /// parameter here and into its field (`set_settable_real`, a jump
    /// table); after each computation every computed Real is copied here
    /// (`store_computed_reals`, straight-line). Both are generated by
    /// `block_variables!`.
    reals: Box<[f64]>,
    /// Whether each value reference is a Real (fmi2GetReal may read it).
    is_real: Box<[bool]>,
    /// What fmi2SetReal accepts for each value reference, before stepping
    /// and while stepping.
    accepted_before_stepping: Box<[Accepted]>,
    accepted_while_stepping: Box<[Accepted]>,
    tables: Option<B::Tables>,
    state: ModelState,
    guid: String,
    resources_dir: PathBuf,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    terminated_by_model: bool,
    /// Inputs or parameters changed since the outputs were last computed.
    outputs_stale: bool,
    integrator: Rk4,
    /// The latest end of a step that `stop_time` allows (+inf without one).
    step_end_limit: f64,
    /// Where `integrator.maxStep` is in `reals`, if the block declares it.
    max_step_vr: Option<usize>,
    interface: Interface,
    /// (state, derivative) value references, in state order: Model
    /// Exchange's state vector.
    states: Box<[(usize, usize)]>,
    /// The states' finite bounds (Model Exchange events, `crate::limits`).
    limits: Box<[Limit]>,
    /// `numberOfEventIndicators`: the limits', then the block's own.
    event_indicators: usize,
    /// Model Exchange: each state's derivative as the block computed it,
    /// before the limits held it (the limits' event indicators need it).
    raw_derivatives: Box<[f64]>,
    /// Model Exchange: the states before an event, to tell whether it changed them.
    states_before_event: Box<[f64]>,
}

/// Relative tolerance on the communication point: the master's `t` may
/// differ from the instance's time by rounding of `t + h` sums.
const TIME_TOLERANCE: f64 = 1e-9;

/// The latest step end `stop` allows, with the same tolerance.
fn step_end_limit(stop: Option<f64>) -> f64 {
    stop.map_or(f64::INFINITY, |stop| stop + TIME_TOLERANCE * stop.abs().max(1.0))
}

impl<B: Block> Instance<B> {
    /// A fresh Co-Simulation instance, in state `Instantiated`, every
    /// variable at its start.
    pub fn new(resources_dir: PathBuf) -> Result<Self, String> {
        Self::with_interface(resources_dir, Interface::CoSimulation)
    }

    /// A fresh instance for `interface`, in state `Instantiated`, every
    /// variable at its start.
    pub fn with_interface(resources_dir: PathBuf, interface: Interface) -> Result<Self, String> {
        let info = describe::<B>()?;
        let states: Vec<(usize, usize)> = info.states.iter().map(|&(s, d)| (s as usize, d as usize)).collect();
        let n = states.len();
        let block = B::from_start_values();
        let mut reals = vec![0.0; B::VARIABLES.len()].into_boxed_slice();
        for (slot, var) in reals.iter_mut().zip(B::VARIABLES) {
            if let Field::Real(get, _) = var.field {
                *slot = *get(&block);
            }
        }
        Ok(Instance {
            block,
            reals,
            is_real: B::VARIABLES.iter().map(|v| v.field.var_type() == VarType::Real).collect(),
            accepted_before_stepping: B::VARIABLES.iter().map(|v| Accepted::of(v, false)).collect(),
            accepted_while_stepping: B::VARIABLES.iter().map(|v| Accepted::of(v, true)).collect(),
            tables: None,
            state: ModelState::Instantiated,
            guid: info.guid,
            resources_dir,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            terminated_by_model: false,
            outputs_stale: true,
            integrator: Rk4::new(states.clone()),
            step_end_limit: f64::INFINITY,
            max_step_vr: max_step_vr::<B>(),
            interface,
            states: states.into_boxed_slice(),
            limits: info.limits.into_boxed_slice(),
            event_indicators: info.event_indicators,
            raw_derivatives: vec![0.0; n].into_boxed_slice(),
            states_before_event: vec![0.0; n].into_boxed_slice(),
        })
    }

    /// The current time of the instance (the last communication point).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The loaded tables (after initialization).
    pub fn tables(&self) -> Option<&B::Tables> {
        self.tables.as_ref()
    }

    #[inline]
    fn variable(vr: u32) -> Result<&'static Variable<B>, FmiError> {
        match B::VARIABLES.get(vr as usize) {
            Some(var) => Ok(var),
            None => Err(unknown_value_reference(vr)),
        }
    }

    /// Copies every Real the block computed into `reals`; true if all of
    /// them are finite.
    #[inline]
    fn store_computed(&mut self) -> bool {
        #[cfg(debug_assertions)]
        self.debug_assert_settable_untouched();
        self.block.store_computed_reals(&mut self.reals)
    }

    /// The first computed Real that is not finite, for the message of a
    /// refused step (Co-Simulation) or evaluation (Model Exchange, which
    /// has no step: the value is that at the instance's time).
    #[cold]
    #[inline(never)]
    fn not_finite_computed(&self) -> FmiError {
        let bad = B::VARIABLES.iter().zip(self.reals.iter()).find(|(var, x)| {
            var.field.var_type() == VarType::Real
                && !matches!(var.spec.causality, Causality::Input | Causality::Parameter)
                && !x.is_finite()
        });
        let (name, value) = bad.map_or(("?", f64::NAN), |(var, &x)| (var.spec.name, x));
        const WHY: &str = "an input, state or parameter is far outside the range the physics holds for";
        let t = self.time;
        match self.interface {
            Interface::CoSimulation => {
                ErrorKind::BadStep { reason: format!("\"{name}\" became {value} over the step to t = {t}: {WHY}") }
            }
            Interface::ModelExchange => {
                ErrorKind::BadEvaluation { reason: format!("\"{name}\" is {value} at t = {t}: {WHY}") }
            }
        }
        .into()
    }

    /// A block must not write its own inputs or parameters: the next
    /// computation would copy the master's values over them.
    #[cfg(debug_assertions)]
    fn debug_assert_settable_untouched(&self) {
        for (vr, var) in B::VARIABLES.iter().enumerate() {
            if let Field::Real(get, _) = var.field
                && matches!(var.spec.causality, Causality::Input | Causality::Parameter)
            {
                let (field, master) = (*get(&self.block), self.reals[vr]);
                debug_assert!(
                    field.to_bits() == master.to_bits(),
                    "{}: the block changed its {} \"{}\" from {master} to {field}",
                    B::IDENTIFIER,
                    var.spec.causality.xml_name(),
                    var.spec.name
                );
            }
        }
    }

    #[inline]
    fn ensure_tables(&mut self) -> Result<(), FmiError> {
        if self.tables.is_none() {
            let resources = Resources { dir: &self.resources_dir };
            self.tables = Some(self.block.load_tables(&resources)?);
        }
        Ok(())
    }

    /// Brings the derivatives and outputs up to date with time, inputs and
    /// states. In initialization mode the states are first set from the
    /// parameters. In Model Exchange the limits hold the derivatives
    /// (`crate::limits`), and a value that is not finite is an error (the
    /// Co-Simulation step checks its own at the step's end).
    #[inline]
    fn refresh_outputs(&mut self) -> Result<(), FmiError> {
        if !self.outputs_stale {
            return Ok(());
        }
        self.ensure_tables()?;
        let tables = self.tables.as_ref().expect("tables loaded above");
        if self.state == ModelState::InitializationMode {
            self.block.initialize(tables);
        }
        self.block.derivatives(self.time, tables);
        self.block.outputs(self.time, tables);
        // After `outputs`, which may write the derivatives again.
        let model_exchange = self.interface == Interface::ModelExchange;
        if model_exchange {
            hold_at_limits(&mut self.block, &self.states, &self.limits, &mut self.raw_derivatives);
        }
        let finite = self.store_computed();
        if model_exchange && !finite {
            // Left stale, so that every later call that reads these values
            // (a getter in Error state, say) computes them again and is
            // refused the same way, rather than handing them out.
            return Err(self.not_finite_computed());
        }
        self.outputs_stale = false;
        Ok(())
    }

    /// Refuses a state or indicator array of the wrong length.
    #[inline]
    fn check_length(argument: &'static str, given: usize, expected: usize) -> Result<(), FmiError> {
        if given == expected { Ok(()) } else { Err(wrong_length(argument, given, expected)) }
    }

    /// Whether `var` may be set in the present state (FMI 2.0 section 4.2.4,
    /// the table of which variables may be set in which state).
    #[inline]
    fn check_settable(&self, var: &Variable<B>) -> Result<(), FmiError> {
        let spec = &var.spec;
        if settable(var, stepping(self.state)) {
            Ok(())
        } else {
            Err(ErrorKind::NotSettable { variable: spec.name, causality: spec.causality.xml_name(), state: self.state }
                .into())
        }
    }

    /// Why `fmi2SetReal` refuses `value` for `vr`: worked out only after
    /// the fast check of [`Model::set_real`] failed.
    #[cold]
    #[inline(never)]
    fn refused_real(&self, vr: u32, value: f64) -> FmiError {
        let var = match Self::variable(vr) {
            Ok(var) => var,
            Err(e) => return e,
        };
        let declared = var.field.var_type();
        if declared != VarType::Real {
            return wrong_type(var, VarType::Real);
        }
        if let Err(e) = self.check_settable(var) {
            return e;
        }
        match check_real(var, value) {
            Err(e) => e,
            Ok(()) => unreachable!("\"{}\" = {value} passes every check that refused it", var.spec.name),
        }
    }

    /// Validates every value first and writes only if all are good, so a
    /// refused call changes nothing.
    #[inline]
    fn set_values<T: Copy>(
        &mut self,
        vrs: &[u32],
        values: &[T],
        requested: VarType,
        check: impl Fn(&Variable<B>, T) -> Result<(), FmiError>,
        write: impl Fn(&mut B, &Variable<B>, T),
    ) -> Result<(), FmiError> {
        if vrs.len() != values.len() {
            return Err(length_differs());
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            let var = Self::variable(vr)?;
            if var.field.var_type() != requested {
                return Err(wrong_type(var, requested));
            }
            self.check_settable(var)?;
            check(var, value)?;
        }
        for (&vr, &value) in vrs.iter().zip(values) {
            write(&mut self.block, &B::VARIABLES[vr as usize], value);
        }
        self.outputs_stale = true;
        Ok(())
    }

    #[inline]
    fn get_values<T>(
        &mut self,
        vrs: &[u32],
        out: &mut [T],
        requested: VarType,
        read: impl Fn(&B, &Variable<B>) -> Option<T>,
    ) -> Result<(), FmiError> {
        if vrs.len() != out.len() {
            return Err(length_differs());
        }
        if self.state != ModelState::Error {
            self.refresh_outputs()?;
        }
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            let var = Self::variable(vr)?;
            *slot = match read(&self.block, var) {
                Some(value) => value,
                None => return Err(wrong_type(var, requested)),
            };
        }
        Ok(())
    }

    /// Checks the declared range of every parameter (FMI `min`/`max`) and
    /// then the block's own parameter checks.
    fn validate_parameters(&self) -> Result<(), FmiError> {
        for var in B::VARIABLES {
            if var.spec.causality != Causality::Parameter {
                continue;
            }
            if let Field::Real(get, _) = var.field {
                let value = *get(&self.block);
                check_range(var, value)?;
            }
            if let Field::Integer(get, _) = var.field {
                check_range(var, *get(&self.block) as f64)?;
            }
        }
        let tables = self.tables.as_ref().expect("tables are loaded before validation");
        self.block.validate(tables)?;
        Ok(())
    }
}

/// The most RK4 sub-steps one communication step may take: about a second
/// of computing for the dearest block. Beyond it a step (say 1e300 s) would
/// not return in any useful time.
const MAX_SUB_STEPS: u64 = 10_000_000;

#[cold]
#[inline(never)]
fn unknown_value_reference(vr: u32) -> FmiError {
    ErrorKind::UnknownValueReference { vr }.into()
}

#[cold]
#[inline(never)]
fn wrong_type<B>(var: &Variable<B>, requested: VarType) -> FmiError {
    ErrorKind::WrongType {
        variable: var.spec.name,
        declared: var.field.var_type().xml_name(),
        requested: requested.xml_name(),
    }
    .into()
}

#[cold]
#[inline(never)]
fn wrong_length(argument: &'static str, given: usize, expected: usize) -> FmiError {
    ErrorKind::WrongLength { argument, given, expected }.into()
}

#[cold]
#[inline(never)]
fn length_differs() -> FmiError {
    ErrorKind::BadState { reason: "value array length differs".into() }.into()
}

#[cold]
#[inline(never)]
fn too_many_sub_steps(h: f64, max_step: f64) -> FmiError {
    bad_step(format_args!(
        "communicationStepSize {h} needs {} sub-steps of integrator.maxStep = {max_step} s, \
         more than the {MAX_SUB_STEPS} one step may take: take shorter steps or raise integrator.maxStep",
        Rk4::sub_steps(h, max_step)
    ))
}

/// A refused step: formatted out of line, so the step itself stays short.
#[cold]
#[inline(never)]
fn bad_step(reason: std::fmt::Arguments<'_>) -> FmiError {
    ErrorKind::BadStep { reason: reason.to_string() }.into()
}

#[inline]
fn check_range<B>(var: &Variable<B>, value: f64) -> Result<(), FmiError> {
    let spec = &var.spec;
    if value < spec.min || value > spec.max {
        return Err(ErrorKind::OutOfRange { variable: spec.name, value, min: spec.min, max: spec.max }.into());
    }
    Ok(())
}

#[inline]
fn check_real<B>(var: &Variable<B>, value: f64) -> Result<(), FmiError> {
    if !value.is_finite() {
        return Err(ErrorKind::NotFinite { variable: var.spec.name, value }.into());
    }
    if var.spec.causality == Causality::Parameter {
        check_range(var, value)?;
    }
    Ok(())
}

impl<B: Block> Model for Instance<B> {
    fn state(&self) -> ModelState {
        self.state
    }

    fn set_state(&mut self, state: ModelState) {
        self.state = state;
    }

    fn identifier(&self) -> &'static str {
        B::IDENTIFIER
    }

    fn guid(&self) -> &str {
        &self.guid
    }

    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmiError> {
        if !start.is_finite() {
            return Err(ErrorKind::NotFinite { variable: "startTime", value: start }.into());
        }
        if let Some(stop) = stop
            && (stop.is_nan() || stop < start)
        {
            return Err(ErrorKind::BadStep { reason: format!("stopTime {stop} is before startTime {start}") }.into());
        }
        self.start_time = start;
        self.time = start;
        self.stop_time = stop;
        self.step_end_limit = step_end_limit(stop);
        Ok(())
    }

    fn enter_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.state = ModelState::InitializationMode;
        self.time = self.start_time;
        self.outputs_stale = true;
        Ok(())
    }

    fn exit_initialization_mode(&mut self) -> Result<(), FmiError> {
        self.ensure_tables()?;
        self.validate_parameters()?;
        // Still in initialization mode: the states are set from the parameters.
        self.outputs_stale = true;
        self.refresh_outputs()?;
        // FMI 2.0 sections 4.2.4 and 3.2.3: stepping, or the first event.
        self.state = match self.interface {
            Interface::CoSimulation => ModelState::StepComplete,
            Interface::ModelExchange => ModelState::EventMode,
        };
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), FmiError> {
        self.state = ModelState::Terminated;
        Ok(())
    }

    fn reset(&mut self) {
        let dir = std::mem::take(&mut self.resources_dir);
        *self = Instance::with_interface(dir, self.interface).expect("the declaration was valid at instantiation");
    }

    // Inlined into the boundary's step path (the block's `ffi::Calls`).
    #[inline(always)]
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
        if vrs.len() != out.len() {
            return Err(length_differs());
        }
        if self.outputs_stale && self.state != ModelState::Error {
            self.refresh_outputs()?;
        }
        for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
            match self.is_real.get(vr as usize) {
                Some(true) => *slot = self.reals[vr as usize],
                _ => return Err(self.refused_real(vr, f64::NAN)),
            }
        }
        Ok(())
    }

    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        self.get_values(vrs, out, VarType::Integer, |b, v| match v.field {
            Field::Integer(get, _) => Some(*get(b)),
            _ => None,
        })
    }

    fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
        self.get_values(vrs, out, VarType::Boolean, |b, v| match v.field {
            Field::Boolean(get, _) => Some(*get(b) as i32),
            _ => None,
        })
    }

    fn get_string(&mut self, vrs: &[u32], each: &mut dyn FnMut(usize, &str)) -> Result<(), FmiError> {
        if self.state != ModelState::Error {
            self.refresh_outputs()?;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            let var = Self::variable(vr)?;
            match var.field {
                Field::String(get, _) => each(i, get(&self.block)),
                _ => {
                    return Err(ErrorKind::WrongType {
                        variable: var.spec.name,
                        declared: var.field.var_type().xml_name(),
                        requested: "String",
                    }
                    .into());
                }
            }
        }
        Ok(())
    }

    /// Every value is checked before any is written, so a refused call
    /// changes nothing.
    // Inlined into the boundary's step path (the block's `ffi::Calls`).
    #[inline(always)]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
        if vrs.len() != values.len() {
            return Err(length_differs());
        }
        let accepted =
            if stepping(self.state) { &self.accepted_while_stepping } else { &self.accepted_before_stepping };
        for (&vr, &x) in vrs.iter().zip(values) {
            match accepted.get(vr as usize) {
                Some(a) if a.accepts(x) => {}
                _ => return Err(self.refused_real(vr, x)),
            }
        }
        for (&vr, &x) in vrs.iter().zip(values) {
            self.reals[vr as usize] = x;
            self.block.set_settable_real(vr as usize, x);
        }
        self.outputs_stale = true;
        Ok(())
    }

    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        self.set_values(
            vrs,
            values,
            VarType::Integer,
            |v, x| {
                if v.spec.causality == Causality::Parameter {
                    check_range(v, x as f64)?;
                }
                Ok(())
            },
            |b, v, x| {
                if let Field::Integer(_, get_mut) = v.field {
                    *get_mut(b) = x;
                }
            },
        )
    }

    /// FMI 2.0 Booleans are C ints: any non-zero value is true.
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
        self.set_values(
            vrs,
            values,
            VarType::Boolean,
            |_, _| Ok(()),
            |b, v, x| {
                if let Field::Boolean(_, get_mut) = v.field {
                    *get_mut(b) = x != 0;
                }
            },
        )
    }

    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
        self.set_values(
            vrs,
            values,
            VarType::String,
            |_, _| Ok(()),
            |b, v, x| {
                if let Field::String(_, get_mut) = v.field {
                    *get_mut(b) = x.to_string();
                }
            },
        )?;
        // A String parameter names a table file: load it again when next needed.
        self.tables = None;
        Ok(())
    }

    // Inlined into the boundary's step path (the block's `ffi::Calls`).
    #[inline(always)]
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), FmiError> {
        // Written so that NaN fails too (every comparison with NaN is false).
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(h > 0.0 && h <= f64::MAX) {
            return Err(bad_step(format_args!("communicationStepSize {h} is not > 0")));
        }
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !((t - self.time).abs() <= TIME_TOLERANCE * self.time.abs().max(1.0)) {
            return Err(bad_step(format_args!(
                "currentCommunicationPoint {t} is not the end of the previous step {}",
                self.time
            )));
        }
        let end = t + h;
        if end > self.step_end_limit {
            return Err(bad_step(format_args!(
                "step to {end} passes the stop time {}",
                self.stop_time.unwrap_or(f64::INFINITY)
            )));
        }
        self.ensure_tables()?;
        let tables = self.tables.as_ref().expect("tables loaded above");
        self.block.discrete_update(t, tables, log)?;
        if !self.integrator.is_empty() {
            let max_step = self.max_step_vr.map_or(h, |vr| self.reals[vr]);
            if Rk4::sub_steps(h, max_step) > MAX_SUB_STEPS {
                return Err(too_many_sub_steps(h, max_step));
            }
            self.integrator.integrate(&mut self.block, tables, t, h, max_step);
        }
        self.time = end;
        self.block.derivatives(end, tables);
        self.block.outputs(end, tables);
        self.outputs_stale = false;
        // A computed value that overflowed (an input far outside its
        // physical range) is reported, not handed on as if it were a result.
        if !self.store_computed() {
            return Err(self.not_finite_computed());
        }
        Ok(())
    }

    fn snapshot(&self) -> Snapshot {
        let mut s = Snapshot::new(&self.guid, self.state, self.time);
        s.start_time = self.start_time;
        s.stop_time = self.stop_time;
        s.terminated_by_model = self.terminated_by_model;
        s.outputs_stale = self.outputs_stale;
        for (vr, var) in B::VARIABLES.iter().enumerate() {
            match var.field {
                Field::Real(..) => s.reals.push(self.reals[vr]),
                Field::Integer(get, _) => s.integers.push(*get(&self.block)),
                Field::Boolean(get, _) => s.booleans.push(*get(&self.block)),
                Field::String(get, _) => s.strings.push(get(&self.block).clone()),
            }
        }
        s
    }

    fn restore(&mut self, s: &Snapshot) -> Result<(), FmiError> {
        if s.guid != self.guid {
            return Err(ErrorKind::BadState {
                reason: format!("the state belongs to the FMU with GUID {}, not {}", s.guid, self.guid),
            }
            .into());
        }
        let count = |ty: VarType| B::VARIABLES.iter().filter(|v| v.field.var_type() == ty).count();
        if s.reals.len() != count(VarType::Real)
            || s.integers.len() != count(VarType::Integer)
            || s.booleans.len() != count(VarType::Boolean)
            || s.strings.len() != count(VarType::String)
        {
            return Err(ErrorKind::BadState { reason: "the state does not match the variables".into() }.into());
        }
        if s.reals.iter().any(|x| !x.is_finite()) {
            return Err(ErrorKind::BadState { reason: "the state holds a non-finite Real".into() }.into());
        }
        // fmi2GetFMUstate is never legal in Error or Fatal, so no genuine
        // state holds them: such bytes were crafted or corrupted.
        if matches!(s.state, ModelState::Error | ModelState::Fatal) {
            return Err(ErrorKind::BadState {
                reason: format!("the state claims state {}, which no saved FMU state can hold", s.state.name()),
            }
            .into());
        }
        if !s.state.belongs_to(self.interface) {
            return Err(ErrorKind::BadState {
                reason: format!(
                    "the state was saved in state {}, which an instance of {} never has",
                    s.state.name(),
                    self.interface.name()
                ),
            }
            .into());
        }
        // A stop time of +inf is legal (fmi2SetupExperiment accepts it); the
        // times themselves are always finite.
        if !s.time.is_finite() || !s.start_time.is_finite() || s.stop_time.is_some_and(f64::is_nan) {
            return Err(ErrorKind::BadState { reason: "the state holds a non-finite time".into() }.into());
        }
        let old_strings: Vec<String> = self.snapshot().strings;
        let (mut r, mut i, mut b, mut st) = (0, 0, 0, 0);
        for (vr, var) in B::VARIABLES.iter().enumerate() {
            match var.field {
                Field::Real(_, m) => {
                    *m(&mut self.block) = s.reals[r];
                    self.reals[vr] = s.reals[r];
                    r += 1;
                }
                Field::Integer(_, m) => {
                    *m(&mut self.block) = s.integers[i];
                    i += 1;
                }
                Field::Boolean(_, m) => {
                    *m(&mut self.block) = s.booleans[b];
                    b += 1;
                }
                Field::String(_, m) => {
                    *m(&mut self.block) = s.strings[st].clone();
                    st += 1;
                }
            }
        }
        if old_strings != s.strings {
            self.tables = None;
        }
        self.state = s.state;
        self.time = s.time;
        self.start_time = s.start_time;
        self.stop_time = s.stop_time;
        self.step_end_limit = step_end_limit(s.stop_time);
        self.terminated_by_model = s.terminated_by_model;
        // Model Exchange recomputes, so that the limits' raw derivatives
        // (not saved: they follow from the rest) are those of the state.
        self.outputs_stale = s.outputs_stale || self.interface == Interface::ModelExchange;
        if matches!(
            self.state,
            ModelState::StepComplete
                | ModelState::StepFailed
                | ModelState::EventMode
                | ModelState::ContinuousTimeMode
                | ModelState::Terminated
        ) {
            self.ensure_tables()?;
        }
        Ok(())
    }

    fn last_successful_time(&self) -> f64 {
        self.time
    }

    fn terminated_by_model(&self) -> bool {
        self.terminated_by_model
    }

    fn interface(&self) -> Interface {
        self.interface
    }

    fn enter_event_mode(&mut self) -> Result<(), FmiError> {
        self.state = ModelState::EventMode;
        Ok(())
    }

    fn new_discrete_states(&mut self, log: &mut dyn Log) -> Result<EventInfo, FmiError> {
        self.ensure_tables()?;
        for (before, &(s, _)) in self.states_before_event.iter_mut().zip(self.states.iter()) {
            *before = self.block.real_field(s);
        }
        let tables = self.tables.as_ref().expect("tables loaded above");
        self.block.discrete_update(self.time, tables, log)?;
        // The state event of a limit: the state back onto the bound it passed.
        for limit in self.limits.iter() {
            let s = self.states[limit.state].0;
            let x = self.block.real_field(s);
            if limit.passed(x) {
                self.block.set_real_field(s, limit.clamp(x));
            }
        }
        let changed = self
            .states_before_event
            .iter()
            .zip(self.states.iter())
            .any(|(before, &(s, _))| before.to_bits() != self.block.real_field(s).to_bits());
        let next_event_time = self.block.next_event_time(self.time, tables).filter(|&t| t > self.time);
        self.outputs_stale = true;
        self.refresh_outputs()?;
        Ok(EventInfo { values_of_continuous_states_changed: changed, next_event_time })
    }

    fn enter_continuous_time_mode(&mut self) -> Result<(), FmiError> {
        self.state = ModelState::ContinuousTimeMode;
        Ok(())
    }

    fn completed_integrator_step(&mut self) -> Result<bool, FmiError> {
        self.refresh_outputs()?;
        let passed_a_limit = self.limits.iter().any(|l| l.passed(self.block.real_field(self.states[l.state].0)));
        Ok(B::SAMPLES_AT_INTEGRATOR_STEPS || passed_a_limit)
    }

    fn set_time(&mut self, time: f64) -> Result<(), FmiError> {
        if !time.is_finite() {
            return Err(ErrorKind::NotFinite { variable: "time", value: time }.into());
        }
        self.time = time;
        self.outputs_stale = true;
        Ok(())
    }

    #[inline]
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmiError> {
        Self::check_length("nx", x.len(), self.states.len())?;
        for (&value, &(s, _)) in x.iter().zip(self.states.iter()) {
            if !value.is_finite() {
                return Err(ErrorKind::NotFinite { variable: B::VARIABLES[s].spec.name, value }.into());
            }
        }
        for (&value, &(s, _)) in x.iter().zip(self.states.iter()) {
            self.block.set_real_field(s, value);
            self.reals[s] = value;
        }
        self.outputs_stale = true;
        Ok(())
    }

    fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmiError> {
        Self::check_length("nx", x.len(), self.states.len())?;
        for (slot, &(s, _)) in x.iter_mut().zip(self.states.iter()) {
            *slot = self.block.real_field(s);
        }
        Ok(())
    }

    #[inline]
    fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmiError> {
        Self::check_length("nx", dx.len(), self.states.len())?;
        self.refresh_outputs()?;
        for (slot, &(_, d)) in dx.iter_mut().zip(self.states.iter()) {
            *slot = self.reals[d];
        }
        Ok(())
    }

    fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmiError> {
        Self::check_length("ni", z.len(), self.event_indicators)?;
        self.refresh_outputs()?;
        let (of_limits, own) = z.split_at_mut(self.limits.len());
        for (slot, limit) in of_limits.iter_mut().zip(self.limits.iter()) {
            let x = self.block.real_field(self.states[limit.state].0);
            *slot = limit.indicator(x, self.raw_derivatives[limit.state]);
        }
        let tables = self.tables.as_ref().expect("tables loaded by refresh_outputs");
        self.block.event_indicators(self.time, tables, own);
        Ok(())
    }

    fn get_nominals_of_continuous_states(&mut self, nominals: &mut [f64]) -> Result<(), FmiError> {
        Self::check_length("nx", nominals.len(), self.states.len())?;
        // No state declares a nominal: FMI 2.0's default, 1.
        nominals.fill(1.0);
        Ok(())
    }
}

/// The limits' rule on the derivatives the block just computed
/// (`crate::limits`): keeps each raw derivative in `raw`, and holds at 0
/// the derivative of a state that sits on a bound it is pushed through.
#[inline]
fn hold_at_limits<B: Block>(block: &mut B, states: &[(usize, usize)], limits: &[Limit], raw: &mut [f64]) {
    for (slot, &(_, d)) in raw.iter_mut().zip(states) {
        *slot = block.real_field(d);
    }
    for limit in limits {
        let (s, d) = states[limit.state];
        let dx = raw[limit.state];
        let held = limit.held(block.real_field(s), dx);
        if held != dx {
            block.set_real_field(d, held);
        }
    }
}
