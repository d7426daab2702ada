//! The dependency structure of a block, measured from its equations.
//!
//! FMI 2.0 section 2.2.8 lets `<ModelStructure>` list, for each state
//! derivative and each output, the knowns it depends on: the inputs and the
//! continuous states. "Depends" is meant directly, within one evaluation of
//! the equations — not through a discrete state that changes at an event
//! (`fmi2NewDiscreteStates`). A master uses the lists to order its
//! evaluations and to give its implicit integrator a sparse Jacobian.
//!
//! A declaration names an output's dependencies (`#[depends(...)]`); the
//! derivatives' dependencies follow from the equations, so they are
//! measured here rather than written a second time in every block: the
//! block is instantiated for Model Exchange, brought to several operating
//! points, and each known is moved a little at each point while every
//! derivative and output is watched. A derivative depends on a known if any
//! move changes it, bit for bit. The same measurement checks each output's
//! declared dependencies ([`Measured::undeclared_output_dependencies`]).
//!
//! The operating points are the initialized defaults and
//! [`OPERATING_POINTS`]` - 1` others drawn from a fixed seed inside the
//! declared ranges, with the Boolean and Integer inputs varied too, so that
//! a dependency switched off at the defaults (a machine disabled, a clutch
//! open) is still seen. The points are the same on every run, so the XML is
//! reproducible. A point at which the block refuses its inputs (a table
//! extrapolated too far) is passed over.
//!
//! Measuring goes through the same calls a master makes ([`Model`]), on a
//! scratch copy of the block's resources.

use std::collections::BTreeSet;

use fmu_runtime::testing::ScratchFmu;
use fmu_runtime::variables::{Causality, VarType};
use fmu_runtime::{BlockEntry, FmiError, Interface, Model, ModelInfo, NoLog};

/// How many operating points the knowns are moved at.
pub const OPERATING_POINTS: usize = 32;

/// The relative size of a move (of `max(|x|, 1)`).
const RELATIVE_MOVE: f64 = 1e-4;

/// What the measurement found.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// For each state, in state order: the value references of the knowns
    /// its derivative depends on, ascending.
    pub derivatives: Vec<Vec<u32>>,
    /// (output value reference, the knowns it depends on), in value-reference order.
    pub outputs: Vec<(u32, Vec<u32>)>,
    /// How many operating points the block accepted.
    pub points_used: usize,
}

impl Measured {
    /// The outputs whose measured dependencies the declaration does not
    /// name: (output name, the names of the knowns it leaves out).
    pub fn undeclared_output_dependencies(&self, info: &ModelInfo) -> Vec<(&'static str, Vec<&'static str>)> {
        let name = |vr: u32| info.variables[vr as usize].spec.name;
        self.outputs
            .iter()
            .filter_map(|(vr, measured)| {
                let declared = &info.variables[*vr as usize].depends_on;
                let missing: Vec<&str> = measured.iter().filter(|k| !declared.contains(k)).map(|&k| name(k)).collect();
                (!missing.is_empty()).then(|| (name(*vr), missing))
            })
            .collect()
    }
}

/// One known, as the measurement moves it.
#[derive(Clone, Copy, Debug)]
enum Known {
    /// A continuous state: its position in the state vector.
    State(usize),
    /// An input (Real, Integer or Boolean): its value reference and type.
    Input(u32, VarType),
}

/// Measures the dependencies of block `entry`, whose declaration is `info`.
pub fn measure(entry: &BlockEntry, info: &ModelInfo) -> Result<Measured, String> {
    let id = info.identifier;
    let scratch = ScratchFmu::new(id, info.resources)
        .map_err(|e| format!("{id}: writing its resources to a scratch folder: {e}"))?;
    let mut model = (entry.instantiate_for)(scratch.resources(), Interface::ModelExchange)?;
    let fail = |what: &str, e: FmiError| format!("{id}: measuring its structure, {what} failed: {e}");
    model.setup_experiment(info.default_experiment.start_time, None).map_err(|e| fail("fmi2SetupExperiment", e))?;
    model.enter_initialization_mode().map_err(|e| fail("fmi2EnterInitializationMode", e))?;
    model.exit_initialization_mode().map_err(|e| fail("fmi2ExitInitializationMode", e))?;
    model.new_discrete_states(&mut NoLog).map_err(|e| fail("fmi2NewDiscreteStates", e))?;
    model.enter_continuous_time_mode().map_err(|e| fail("fmi2EnterContinuousTimeMode", e))?;
    let defaults = model.snapshot();

    let knowns: Vec<Known> = (0..info.states.len())
        .map(Known::State)
        .chain(
            info.variables
                .iter()
                .filter(|v| v.spec.causality == Causality::Input)
                .filter_map(|v| (v.var_type != VarType::String).then_some(Known::Input(v.value_reference, v.var_type))),
        )
        .collect();
    let known_vr = |k: Known| match k {
        Known::State(i) => info.states[i].0,
        Known::Input(vr, _) => vr,
    };
    let outputs: Vec<(u32, VarType)> = info
        .variables
        .iter()
        .filter(|v| v.spec.causality == Causality::Output && v.var_type != VarType::String)
        .map(|v| (v.value_reference, v.var_type))
        .collect();

    let mut derivative_sets = vec![BTreeSet::new(); info.states.len()];
    let mut output_sets = vec![BTreeSet::new(); outputs.len()];
    let mut random = SplitMix64(0x1a2b_3c4d_5e6f_7081);
    let mut points_used = 0;
    for point in 0..OPERATING_POINTS {
        model.restore(&defaults).map_err(|e| fail("fmi2SetFMUstate", e))?;
        // Draw every point's numbers whether or not the block accepts it,
        // so that each point is the same whatever the others did.
        let draws: Vec<f64> = (0..knowns.len()).map(|_| random.unit()).collect();
        if point > 0 && go_to_point(model.as_mut(), info, &knowns, &draws).is_err() {
            continue;
        }
        let base = model.snapshot();
        let Ok(reference) = Evaluation::of(model.as_mut(), info.states.len(), &outputs) else { continue };
        points_used += 1;
        for &known in &knowns {
            model.restore(&base).map_err(|e| fail("fmi2SetFMUstate", e))?;
            if move_known(model.as_mut(), info, known).is_err() {
                continue;
            }
            // A move the block refuses to evaluate (a non-finite result)
            // changes everything it reaches: counted as a dependency of all.
            let moved = Evaluation::of(model.as_mut(), info.states.len(), &outputs).ok();
            let vr = known_vr(known);
            for (i, set) in derivative_sets.iter_mut().enumerate() {
                if moved.as_ref().is_none_or(|m| m.derivatives[i].to_bits() != reference.derivatives[i].to_bits()) {
                    set.insert(vr);
                }
            }
            for (i, set) in output_sets.iter_mut().enumerate() {
                if moved.as_ref().is_none_or(|m| m.outputs[i].to_bits() != reference.outputs[i].to_bits()) {
                    set.insert(vr);
                }
            }
        }
    }
    if points_used == 0 {
        return Err(format!("{id}: measuring its structure, no operating point gave finite derivatives and outputs"));
    }
    Ok(Measured {
        derivatives: derivative_sets.into_iter().map(|s| s.into_iter().collect()).collect(),
        outputs: outputs.iter().zip(output_sets).map(|(&(vr, _), s)| (vr, s.into_iter().collect())).collect(),
        points_used,
    })
}

/// The derivatives and outputs at one point (Integers and Booleans as f64).
struct Evaluation {
    derivatives: Vec<f64>,
    outputs: Vec<f64>,
}

impl Evaluation {
    fn of(model: &mut dyn Model, states: usize, outputs: &[(u32, VarType)]) -> Result<Evaluation, FmiError> {
        let mut derivatives = vec![0.0; states];
        model.get_derivatives(&mut derivatives)?;
        let mut values = Vec::with_capacity(outputs.len());
        for &(vr, ty) in outputs {
            values.push(read(model, vr, ty)?);
        }
        Ok(Evaluation { derivatives, outputs: values })
    }
}

/// Variable `vr` of type `ty` (Real, Integer or Boolean) as an f64.
fn read(model: &mut dyn Model, vr: u32, ty: VarType) -> Result<f64, FmiError> {
    if ty == VarType::Real {
        let mut x = [0.0];
        model.get_real(&[vr], &mut x)?;
        return Ok(x[0]);
    }
    let mut x = [0];
    if ty == VarType::Integer {
        model.get_integer(&[vr], &mut x)?
    } else {
        model.get_boolean(&[vr], &mut x)?
    }
    Ok(x[0] as f64)
}

/// Sets input `vr` of type `ty` to `value` (a whole number for an
/// Integer, 0 or 1 for a Boolean).
fn write(model: &mut dyn Model, vr: u32, ty: VarType, value: f64) -> Result<(), FmiError> {
    match ty {
        VarType::Real => model.set_real(&[vr], &[value]),
        VarType::Integer => model.set_integer(&[vr], &[value as i32]),
        _ => model.set_boolean(&[vr], &[(value != 0.0) as i32]),
    }
}

/// Sets every known to a value drawn from its range: the states in
/// Continuous-Time Mode, then the inputs in Event Mode, and the discrete
/// states updated to both as at an event (a vehicle set moving gets its
/// direction of motion), back in Continuous-Time Mode.
fn go_to_point(model: &mut dyn Model, info: &ModelInfo, knowns: &[Known], draws: &[f64]) -> Result<(), FmiError> {
    let mut x = vec![0.0; info.states.len()];
    model.get_continuous_states(&mut x)?;
    for (&known, &u) in knowns.iter().zip(draws) {
        if let Known::State(i) = known {
            let spec = &info.variables[info.states[i].0 as usize].spec;
            x[i] = drawn(x[i], spec.min, spec.max, u);
        }
    }
    model.set_continuous_states(&x)?;
    model.enter_event_mode()?;
    for (&known, &u) in knowns.iter().zip(draws) {
        let Known::Input(vr, ty) = known else { continue };
        let spec = &info.variables[vr as usize].spec;
        let now = read(model, vr, ty)?;
        let value = match ty {
            VarType::Real => drawn(now, spec.min, spec.max, u),
            VarType::Integer => {
                let (lo, hi) = (spec.min.max(now - 2.0), spec.max.min(now + 2.0));
                (lo + (u * (hi - lo + 1.0)).floor()).min(hi)
            }
            _ => (u < 0.5) as i32 as f64,
        };
        write(model, vr, ty, value)?;
    }
    model.new_discrete_states(&mut NoLog)?;
    model.enter_continuous_time_mode()
}

/// A value for a known now at `x`, from `u` in [0, 1): inside [lo, hi]
/// where both bounds are finite, else within a scale of `x` on the open side.
fn drawn(x: f64, lo: f64, hi: f64, u: f64) -> f64 {
    // On an open side the distance from x is log-uniform over five decades
    // of its scale, so that limits far from the start (a torque limit, a
    // field-weakening speed) are reached at some points.
    let open = |u: f64| 10f64.powf(5.0 * u - 2.0);
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => lo + (hi - lo) * (0.05 + 0.9 * u),
        (true, false) => lo + (x - lo).max(1.0) * open(u),
        (false, true) => hi - (hi - x).max(1.0) * open(u),
        (false, false) if u < 0.5 => x - x.abs().max(1.0) * open(2.0 * u),
        (false, false) => x + x.abs().max(1.0) * open(2.0 * u - 1.0),
    }
}

/// Moves one known a little, as a master would between two evaluations:
/// a state or a Real input in Continuous-Time Mode, a Boolean or Integer
/// input in Event Mode (where FMI 2.0 lets them change), without
/// `fmi2NewDiscreteStates`, so only direct dependencies show.
fn move_known(model: &mut dyn Model, info: &ModelInfo, known: Known) -> Result<(), FmiError> {
    let moved = |x: f64, lo: f64, hi: f64| {
        let step = RELATIVE_MOVE * x.abs().max(1.0);
        if x + step <= hi { x + step } else { (x - step).max(lo) }
    };
    match known {
        Known::State(i) => {
            let spec = &info.variables[info.states[i].0 as usize].spec;
            let mut x = vec![0.0; info.states.len()];
            model.get_continuous_states(&mut x)?;
            x[i] = moved(x[i], spec.min, spec.max);
            model.set_continuous_states(&x)
        }
        Known::Input(vr, ty) => {
            let spec = &info.variables[vr as usize].spec;
            let now = read(model, vr, ty)?;
            let value = match ty {
                VarType::Real => moved(now, spec.min, spec.max),
                VarType::Integer if now + 1.0 <= spec.max => now + 1.0,
                VarType::Integer => now - 1.0,
                _ => (now == 0.0) as i32 as f64,
            };
            if ty != VarType::Real {
                model.enter_event_mode()?;
            }
            write(model, vr, ty, value)
        }
    }
}

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number
/// generators", OOPSLA 2014): a fixed, portable sequence for the points.
struct SplitMix64(u64);

impl SplitMix64 {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_block;

    #[test]
    fn the_lags_derivatives_depend_on_what_their_equations_read() {
        let info = test_block::info();
        let m = measure(&test_block::BLOCKS[0], &info).unwrap();
        let vr = |name: &str| info.variable(name).unwrap().value_reference;
        // der(y1) = (u - y1) rate; der(y2) = (y1 - y2) rate. `enable` is read by neither.
        assert_eq!(m.derivatives, vec![vec![vr("u"), vr("y1")], vec![vr("y1"), vr("y2")]]);
        assert_eq!(m.points_used, OPERATING_POINTS);
        // y2 declares u, which it does not read: over-declaring is allowed.
        assert!(m.undeclared_output_dependencies(&info).is_empty());
        let y2 = m.outputs.iter().find(|(o, _)| *o == vr("y2")).unwrap();
        assert_eq!(y2.1, vec![vr("y2")]);
    }

    #[test]
    fn an_undeclared_output_dependency_is_named() {
        let mut info = test_block::info();
        let y1 = info.variable("y1").unwrap().value_reference as usize;
        info.variables[y1].depends_on.clear();
        let m = measure(&test_block::BLOCKS[0], &info).unwrap();
        assert_eq!(m.undeclared_output_dependencies(&info), vec![("y1", vec!["y1"])]);
    }

    #[test]
    fn the_points_stay_inside_the_declared_range() {
        for u in [0.0, 0.3, 0.999] {
            let x = drawn(0.5, 0.0, 1.0, u);
            assert!((0.05..=0.95).contains(&x), "{x}");
            assert!(drawn(3.0, 0.0, f64::INFINITY, u) > 0.0);
            assert!(drawn(-3.0, f64::NEG_INFINITY, 0.0, u) < 0.0);
        }
    }
}
