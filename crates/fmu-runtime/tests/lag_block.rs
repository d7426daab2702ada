//! A first-order lag, the smallest block with a state, a parameter, a table
//! and an event: it exercises the runtime end to end without any library.

use fmu_runtime::block_variables;
use fmu_runtime::state_machine::ModelState;
use fmu_runtime::{
    Block, BlockError, DefaultExperiment, Documentation, Equation, Instance, Log, Model, NoLog, Resources,
};

block_variables! {
    /// y' = (k u - y) / T
    pub struct Lag {
        /// Input signal
        #[input(name = "u", unit = "1")]
        u: f64 = 0.0,
        /// Holds the output at zero while true
        #[input(name = "hold")]
        hold: bool = false,
        /// Time constant
        #[parameter(name = "timeConstant", unit = "s", min = 0.0)]
        time_constant_s: f64 = 0.5,
        /// Gain
        #[parameter(name = "gain", unit = "1", variability = Some(fmu_runtime::variables::Variability::Tunable))]
        gain: f64 = 2.0,
        /// Largest internal step
        #[parameter(name = "integrator.maxStep", unit = "s", min = 1e-9)]
        max_step_s: f64 = 0.01,
        /// Lagged output
        #[output(name = "y", unit = "1")]
        #[depends(y)]
        y: f64 = 0.0,
        /// Derivative of y
        #[local(name = "der(y)", unit = "1/s", derivative_of = "y")]
        der_y: f64 = 0.0,
        /// Number of steps taken with hold on
        #[output(name = "holds")]
        #[depends(hold)]
        holds: i32 = 0,
        /// Data file
        #[parameter(name = "tableFile")]
        table_file: String = "none",
    }
}

impl Block for Lag {
    const IDENTIFIER: &'static str = "Lag";
    const DESCRIPTION: &'static str = "First-order lag (runtime test block)";
    const DOCUMENTATION: Documentation = Documentation {
        impact_name: "-",
        purpose: "Test block.",
        equations: &[Equation { text: "dy/dt = (k u - y) / T", source: "definition" }],
        default_data: "-",
        limitations: "-",
    };
    const DEFAULT_EXPERIMENT: DefaultExperiment =
        DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 0.01 };
    type Tables = ();

    fn load_tables(&self, _: &Resources<'_>) -> Result<(), BlockError> {
        if self.table_file != "none" {
            return Err(BlockError::Table { file: self.table_file.clone(), reason: "cannot be read".into() });
        }
        Ok(())
    }

    fn validate(&self, _: &()) -> Result<(), BlockError> {
        if self.time_constant_s <= 0.0 {
            return Err(BlockError::InvalidParameter {
                name: "timeConstant",
                value: self.time_constant_s,
                reason: "must be > 0",
            });
        }
        Ok(())
    }

    fn discrete_update(&mut self, _t: f64, _: &(), log: &mut dyn Log) -> Result<(), BlockError> {
        if self.hold {
            self.y = 0.0;
            self.holds += 1;
            log.event(format_args!("held"));
        }
        Ok(())
    }

    fn derivatives(&mut self, _t: f64, _: &()) {
        self.der_y = (self.gain * self.u - self.y) / self.time_constant_s;
    }

    fn outputs(&mut self, _t: f64, _: &()) {}
}

fn initialized(max_step: f64) -> Instance<Lag> {
    let mut i = Instance::<Lag>::new(std::env::temp_dir()).unwrap();
    i.set_real(&[4], &[max_step]).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

fn run(max_step: f64, h: f64, t_end: f64) -> f64 {
    let mut i = initialized(max_step);
    i.set_real(&[0], &[1.0]).unwrap();
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        i.do_step(k as f64 * h, h, &mut NoLog).unwrap();
    }
    let mut y = [0.0];
    i.get_real(&[5], &mut y).unwrap();
    y[0]
}

#[test]
fn declaration_resolves_and_guid_is_stable() {
    let info = fmu_runtime::describe::<Lag>().unwrap();
    assert_eq!(info.states, vec![(5, 6)]);
    assert_eq!(info.variable("y").unwrap().depends_on, vec![5]);
    assert_eq!(info.variable("holds").unwrap().depends_on, vec![1]);
    assert_eq!(info.variable("u").unwrap().spec.description.trim(), "Input signal");
    assert_eq!(info.guid, fmu_runtime::describe::<Lag>().unwrap().guid);
    assert!(info.guid.starts_with('{') && info.guid.len() == 38, "{}", info.guid);
}

#[test]
fn step_response_matches_the_closed_form() {
    // y(t) = k u (1 - exp(-t / T)), k = 2, T = 0.5.
    let y = run(0.01, 0.1, 1.0);
    let exact = 2.0 * (1.0 - (-1.0f64 / 0.5).exp());
    assert!((y - exact).abs() < 1e-8, "{y} vs {exact}");
}

#[test]
fn rk4_converges_at_fourth_order_as_the_internal_step_shrinks() {
    let exact = 2.0 * (1.0 - (-1.0f64 / 0.5).exp());
    let e1 = (run(0.1, 0.1, 1.0) - exact).abs();
    let e2 = (run(0.05, 0.1, 1.0) - exact).abs();
    let e3 = (run(0.025, 0.1, 1.0) - exact).abs();
    let order1 = (e1 / e2).log2();
    let order2 = (e2 / e3).log2();
    assert!(order1 > 3.7 && order2 > 3.7, "observed orders {order1}, {order2}");
}

#[test]
fn a_partial_last_sub_step_lands_exactly_on_the_communication_point() {
    // h = 0.1 with maxStep 0.03: three full sub-steps and a partial one.
    let y = run(0.03, 0.1, 1.0);
    let exact = 2.0 * (1.0 - (-1.0f64 / 0.5).exp());
    assert!((y - exact).abs() < 1e-7, "{y} vs {exact}");
}

#[test]
fn parameters_are_validated_at_exit_initialization_mode() {
    let mut i = Instance::<Lag>::new(std::env::temp_dir()).unwrap();
    i.set_real(&[2], &[0.0]).unwrap();
    i.enter_initialization_mode().unwrap();
    let e = i.exit_initialization_mode().unwrap_err().to_string();
    assert_eq!(e, "parameter \"timeConstant\" = 0 is invalid: must be > 0");
}

#[test]
fn out_of_range_and_non_finite_values_are_refused_and_change_nothing() {
    let mut i = initialized(0.01);
    let e = i.set_real(&[0, 2], &[3.0, f64::NAN]).unwrap_err().to_string();
    assert!(e.contains("timeConstant") || e.contains("cannot be set"), "{e}");
    let e = i.set_real(&[0], &[f64::INFINITY]).unwrap_err().to_string();
    assert_eq!(e, "variable \"u\" set to inf: only finite values are accepted");
    let mut u = [9.0];
    i.get_real(&[0], &mut u).unwrap();
    assert_eq!(u[0], 0.0, "a refused call changed an input");
    let mut fresh = Instance::<Lag>::new(std::env::temp_dir()).unwrap();
    let e = fresh.set_real(&[2], &[-1.0]).unwrap_err().to_string();
    assert!(e.contains("\"timeConstant\" set to -1: outside its range [0, inf]"), "{e}");
}

#[test]
fn fixed_parameters_cannot_change_after_initialization_but_tunable_ones_can() {
    let mut i = initialized(0.01);
    let e = i.set_real(&[2], &[1.0]).unwrap_err().to_string();
    assert_eq!(e, "variable \"timeConstant\" (parameter) cannot be set in state StepComplete");
    i.set_real(&[3], &[1.0]).unwrap();
}

#[test]
fn unknown_value_references_and_wrong_types_are_named() {
    let mut i = initialized(0.01);
    let mut out = [0.0];
    assert_eq!(i.get_real(&[99], &mut out).unwrap_err().to_string(), "unknown value reference 99");
    assert_eq!(i.get_real(&[1], &mut out).unwrap_err().to_string(), "variable \"hold\" is of type Boolean, not Real");
    // Setting a Real into a Boolean input is refused and changes nothing,
    // before stepping and while stepping alike.
    for mut i in [Instance::<Lag>::new(std::path::PathBuf::new()).unwrap(), initialized(0.01)] {
        assert_eq!(
            i.set_real(&[0, 1], &[0.5, 1.0]).unwrap_err().to_string(),
            "variable \"hold\" is of type Boolean, not Real"
        );
        let mut hold = [7];
        i.get_boolean(&[1], &mut hold).unwrap();
        assert_eq!(hold, [0]);
    }
}

#[test]
fn step_continuity_and_stop_time_are_enforced() {
    let mut i = initialized(0.01);
    assert!(i.do_step(0.5, 0.1, &mut NoLog).unwrap_err().to_string().contains("not the end of the previous step"));
    assert!(i.do_step(0.0, 0.0, &mut NoLog).unwrap_err().to_string().contains("not > 0"));
    assert!(i.do_step(0.0, -1.0, &mut NoLog).is_err());
    let mut j = Instance::<Lag>::new(std::env::temp_dir()).unwrap();
    j.setup_experiment(0.0, Some(1.0)).unwrap();
    j.enter_initialization_mode().unwrap();
    j.exit_initialization_mode().unwrap();
    assert!(j.do_step(0.0, 1.5, &mut NoLog).unwrap_err().to_string().contains("passes the stop time 1"));
    j.do_step(0.0, 1.0, &mut NoLog).unwrap();
}

#[test]
fn snapshot_restores_bit_identically_and_refuses_another_fmu() {
    let mut i = initialized(0.01);
    i.set_real(&[0], &[1.0]).unwrap();
    i.do_step(0.0, 0.1, &mut NoLog).unwrap();
    let saved = fmu_runtime::snapshot::Snapshot::from_bytes(&i.snapshot().to_bytes()).unwrap();
    i.do_step(0.1, 0.1, &mut NoLog).unwrap();
    let mut first = [0.0];
    i.get_real(&[5], &mut first).unwrap();
    i.restore(&saved).unwrap();
    i.do_step(0.1, 0.1, &mut NoLog).unwrap();
    let mut again = [0.0];
    i.get_real(&[5], &mut again).unwrap();
    assert_eq!(first[0].to_bits(), again[0].to_bits());
    let mut other = saved.clone();
    other.guid = "{other}".into();
    assert!(i.restore(&other).unwrap_err().to_string().contains("GUID {other}"));
}

#[test]
fn reset_returns_to_the_freshly_instantiated_instance() {
    let mut i = initialized(0.01);
    i.set_real(&[0], &[1.0]).unwrap();
    i.do_step(0.0, 0.1, &mut NoLog).unwrap();
    i.reset();
    assert_eq!(i.state(), ModelState::Instantiated);
    assert_eq!(i.block, <Lag as fmu_runtime::Variables>::from_start_values());
}

#[test]
fn a_trigger_acts_at_the_start_of_the_step() {
    let mut i = initialized(0.01);
    i.set_real(&[0], &[1.0]).unwrap();
    i.do_step(0.0, 0.1, &mut NoLog).unwrap();
    i.set_boolean(&[1], &[1]).unwrap();
    let mut holds = [0];
    i.get_integer(&[7], &mut holds).unwrap();
    assert_eq!(holds[0], 0);
    i.do_step(0.1, 0.1, &mut NoLog).unwrap();
    i.get_integer(&[7], &mut holds).unwrap();
    assert_eq!(holds[0], 1);
    // Held at zero at t = 0.1, then a fresh rise over 0.1 s.
    let mut y = [0.0];
    i.get_real(&[5], &mut y).unwrap();
    let exact = 2.0 * (1.0 - (-0.1f64 / 0.5).exp());
    assert!((y[0] - exact).abs() < 1e-9, "{} vs {exact}", y[0]);
}

#[test]
fn a_missing_table_file_is_an_error_naming_the_file() {
    let mut i = Instance::<Lag>::new(std::env::temp_dir()).unwrap();
    i.set_string(&[8], &["missing.json"]).unwrap();
    i.enter_initialization_mode().unwrap();
    let e = i.exit_initialization_mode().unwrap_err().to_string();
    assert_eq!(e, "table file \"missing.json\": cannot be read");
}

#[test]
fn instances_on_many_threads_share_nothing() {
    let alone = run(0.01, 0.1, 1.0);
    let handles: Vec<_> = (0..8).map(|_| std::thread::spawn(|| run(0.01, 0.1, 1.0))).collect();
    for h in handles {
        assert_eq!(h.join().unwrap().to_bits(), alone.to_bits());
    }
}

#[test]
fn an_enormous_step_is_refused_instead_of_never_returning() {
    let mut i = initialized(0.01);
    let e = i.do_step(0.0, 1e300, &mut NoLog).unwrap_err().to_string();
    assert!(e.contains("needs 1e302 sub-steps") || e.contains("sub-steps of integrator.maxStep"), "{e}");
    assert_eq!(i.time(), 0.0, "a refused step does not move time");
}

#[test]
fn a_state_claiming_error_or_fatal_is_refused() {
    let mut i = initialized(0.01);
    for state in [ModelState::Error, ModelState::Fatal] {
        let mut crafted = i.snapshot();
        crafted.state = state;
        let e = i.restore(&crafted).unwrap_err().to_string();
        assert!(e.contains(&format!("claims state {}", state.name())), "{e}");
    }
    let mut crafted = i.snapshot();
    crafted.time = f64::NAN;
    assert!(i.restore(&crafted).unwrap_err().to_string().contains("non-finite time"));
}

#[test]
fn a_state_saved_with_an_infinite_stop_time_restores() {
    let mut i = Instance::<Lag>::new(std::env::temp_dir()).unwrap();
    i.setup_experiment(0.0, Some(f64::INFINITY)).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    let saved = i.snapshot();
    i.restore(&saved).unwrap();
}

#[test]
fn an_overflow_over_the_step_is_reported_naming_the_variable() {
    let mut i = initialized(0.01);
    // gain * u = 2 * 1e308 overflows: the physics holds no such input.
    i.set_real(&[0], &[1e308]).unwrap();
    let e = i.do_step(0.0, 0.1, &mut NoLog).unwrap_err().to_string();
    assert!(e.starts_with("\"y\" became"), "{e}");
}

#[test]
fn an_overflow_in_model_exchange_is_reported_at_the_instant_naming_the_variable() {
    use fmu_runtime::Interface;
    let mut i = Instance::<Lag>::with_interface(std::env::temp_dir(), Interface::ModelExchange).unwrap();
    i.setup_experiment(0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i.new_discrete_states(&mut NoLog).unwrap();
    i.enter_continuous_time_mode().unwrap();
    i.set_time(0.25).unwrap();
    // der(y) = (gain * u - y) / T with gain * u = 2 * 1e308: no step is involved, only the instant.
    i.set_real(&[0], &[1e308]).unwrap();
    let mut dx = [0.0];
    let e = i.get_derivatives(&mut dx).unwrap_err().to_string();
    assert!(e.starts_with("\"der(y)\" is inf at t = 0.25: "), "{e}");
    // Asked again (a master reading values after the error), it is refused
    // again rather than handing out the infinite derivative.
    let again = i.get_derivatives(&mut dx).unwrap_err().to_string();
    assert_eq!(again, e);
}
