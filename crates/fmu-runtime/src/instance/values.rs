//! Getting and setting values (`fmi2Get*`, `fmi2Set*`): which variable may
//! be set in which state, the checks of a value before any is written, and
//! the errors that name the variable.

use super::Instance;
use crate::block::Block;
use crate::error::{ErrorKind, FmiError};
use crate::state_machine::ModelState;
use crate::variables::{Causality, Field, VarType, Variability, Variable};

/// The values `fmi2SetReal` accepts for one value reference in one class
/// of states, `lo <= x <= hi`: the declared range of a parameter, every
/// finite value of an input, nothing (`lo > hi`) where the variable may not
/// be set or is not a Real. NaN and the infinities fail the test too. Made
/// once from the declaration, so the step path tests two numbers and
/// interprets no spec.
#[derive(Clone, Copy, Debug)]
pub(super) struct Accepted {
    lo: f64,
    hi: f64,
}

impl Accepted {
    const NOTHING: Accepted = Accepted { lo: f64::INFINITY, hi: f64::NEG_INFINITY };

    /// What a Real that is [`settable`] accepts: a parameter its declared
    /// range, an input every finite value.
    pub(super) fn of<B>(var: &Variable<B>, while_stepping: bool) -> Accepted {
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

impl<B: Block> Instance<B> {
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
    pub(super) fn validate_parameters(&self) -> Result<(), FmiError> {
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

// Inlined into the boundary's step path (the block's `ffi::Calls`).
#[inline(always)]
pub(super) fn get_real<B: Block>(instance: &mut Instance<B>, vrs: &[u32], out: &mut [f64]) -> Result<(), FmiError> {
    if vrs.len() != out.len() {
        return Err(length_differs());
    }
    if instance.outputs_stale && instance.state != ModelState::Error {
        instance.refresh_outputs()?;
    }
    for (&vr, slot) in vrs.iter().zip(out.iter_mut()) {
        match instance.is_real.get(vr as usize) {
            Some(true) => *slot = instance.reals[vr as usize],
            _ => return Err(instance.refused_real(vr, f64::NAN)),
        }
    }
    Ok(())
}

pub(super) fn get_integer<B: Block>(instance: &mut Instance<B>, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
    instance.get_values(vrs, out, VarType::Integer, |b, v| match v.field {
        Field::Integer(get, _) => Some(*get(b)),
        _ => None,
    })
}

pub(super) fn get_boolean<B: Block>(instance: &mut Instance<B>, vrs: &[u32], out: &mut [i32]) -> Result<(), FmiError> {
    instance.get_values(vrs, out, VarType::Boolean, |b, v| match v.field {
        Field::Boolean(get, _) => Some(*get(b) as i32),
        _ => None,
    })
}

pub(super) fn get_string<B: Block>(
    instance: &mut Instance<B>,
    vrs: &[u32],
    each: &mut dyn FnMut(usize, &str),
) -> Result<(), FmiError> {
    if instance.state != ModelState::Error {
        instance.refresh_outputs()?;
    }
    for (i, &vr) in vrs.iter().enumerate() {
        let var = Instance::<B>::variable(vr)?;
        match var.field {
            Field::String(get, _) => each(i, get(&instance.block)),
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
pub(super) fn set_real<B: Block>(instance: &mut Instance<B>, vrs: &[u32], values: &[f64]) -> Result<(), FmiError> {
    if vrs.len() != values.len() {
        return Err(length_differs());
    }
    let accepted =
        if stepping(instance.state) { &instance.accepted_while_stepping } else { &instance.accepted_before_stepping };
    for (&vr, &x) in vrs.iter().zip(values) {
        match accepted.get(vr as usize) {
            Some(a) if a.accepts(x) => {}
            _ => return Err(instance.refused_real(vr, x)),
        }
    }
    for (&vr, &x) in vrs.iter().zip(values) {
        instance.reals[vr as usize] = x;
        instance.block.set_settable_real(vr as usize, x);
    }
    instance.outputs_stale = true;
    Ok(())
}

pub(super) fn set_integer<B: Block>(instance: &mut Instance<B>, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
    instance.set_values(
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
pub(super) fn set_boolean<B: Block>(instance: &mut Instance<B>, vrs: &[u32], values: &[i32]) -> Result<(), FmiError> {
    instance.set_values(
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

pub(super) fn set_string<B: Block>(instance: &mut Instance<B>, vrs: &[u32], values: &[&str]) -> Result<(), FmiError> {
    instance.set_values(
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
    instance.tables = None;
    Ok(())
}

#[cold]
#[inline(never)]
pub(super) fn unknown_value_reference(vr: u32) -> FmiError {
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
pub(super) fn wrong_length(argument: &'static str, given: usize, expected: usize) -> FmiError {
    ErrorKind::WrongLength { argument, given, expected }.into()
}

#[cold]
#[inline(never)]
fn length_differs() -> FmiError {
    ErrorKind::BadState { reason: "value array length differs".into() }.into()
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
