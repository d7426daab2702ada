//! Test helpers shared by the library's unit tests: an instance of any
//! block driven through the runtime's own calls (the same ones the C
//! boundary makes), variables addressed by their FMI names.

use std::fmt;
use std::path::PathBuf;

use fmu_runtime::{Block, Instance, Log, Model, NoLog};

pub const RESOURCES_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

/// A start value for [`Harness::init_with`], by FMI type.
#[derive(Clone, Copy, Debug)]
pub enum Value<'a> {
    Real(f64),
    Integer(i32),
    String(&'a str),
}

/// An instance of block `B`.
pub struct Harness<B: Block> {
    pub instance: Instance<B>,
}

impl<B: Block> Harness<B> {
    /// The value reference of the variable named `name`.
    pub fn vr(name: &str) -> u32 {
        B::VARIABLES
            .iter()
            .position(|v| v.spec.name == name)
            .unwrap_or_else(|| panic!("{} has no variable \"{name}\"", B::IDENTIFIER)) as u32
    }

    pub fn fresh() -> Instance<B> {
        Instance::<B>::new(PathBuf::from(RESOURCES_DIR)).unwrap()
    }

    fn prepared(values: &[(&str, Value<'_>)]) -> Instance<B> {
        let mut i = Self::fresh();
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        for &(name, value) in values {
            let vr = [Self::vr(name)];
            match value {
                Value::Real(x) => i.set_real(&vr, &[x]),
                Value::Integer(x) => i.set_integer(&vr, &[x]),
                Value::String(x) => i.set_string(&vr, &[x]),
            }
            .unwrap_or_else(|e| panic!("setting {name}: {e}"));
        }
        i
    }

    /// Sets the given values (parameters and inputs) and initializes.
    pub fn init_with(values: &[(&str, Value<'_>)]) -> Self {
        let mut instance = Self::prepared(values);
        instance.exit_initialization_mode().unwrap_or_else(|e| panic!("{}: {e}", B::IDENTIFIER));
        Harness { instance }
    }

    /// Sets the given Reals (parameters and inputs) and initializes.
    pub fn init(reals: &[(&str, f64)]) -> Self {
        let values: Vec<_> = reals.iter().map(|&(n, x)| (n, Value::Real(x))).collect();
        Self::init_with(&values)
    }

    /// The error that leaving initialization mode gives with these values.
    pub fn init_err_with(values: &[(&str, Value<'_>)]) -> String {
        Self::prepared(values).exit_initialization_mode().unwrap_err().to_string()
    }

    /// The error that leaving initialization mode gives with these Reals.
    pub fn init_err(reals: &[(&str, f64)]) -> String {
        let values: Vec<_> = reals.iter().map(|&(n, x)| (n, Value::Real(x))).collect();
        Self::init_err_with(&values)
    }

    pub fn set(&mut self, name: &str, value: f64) {
        self.instance.set_real(&[Self::vr(name)], &[value]).unwrap();
    }

    pub fn set_int(&mut self, name: &str, value: i32) {
        self.instance.set_integer(&[Self::vr(name)], &[value]).unwrap();
    }

    pub fn set_bool(&mut self, name: &str, value: bool) {
        self.instance.set_boolean(&[Self::vr(name)], &[value as i32]).unwrap();
    }

    pub fn get(&mut self, name: &str) -> f64 {
        let mut out = [0.0];
        self.instance.get_real(&[Self::vr(name)], &mut out).unwrap();
        out[0]
    }

    pub fn get_int(&mut self, name: &str) -> i32 {
        let mut out = [0];
        self.instance.get_integer(&[Self::vr(name)], &mut out).unwrap();
        out[0]
    }

    pub fn get_bool(&mut self, name: &str) -> bool {
        let mut out = [0];
        self.instance.get_boolean(&[Self::vr(name)], &mut out).unwrap();
        out[0] != 0
    }

    /// One communication step of `h`.
    pub fn step(&mut self, h: f64) {
        let t = self.instance.time();
        self.instance.do_step(t, h, &mut NoLog).unwrap_or_else(|e| panic!("step at t = {t}: {e}"));
    }

    /// One communication step of `h` that is expected to fail: its message.
    pub fn step_err(&mut self, h: f64) -> String {
        let t = self.instance.time();
        self.instance.do_step(t, h, &mut NoLog).unwrap_err().to_string()
    }

    /// One step with a logger that keeps the warnings.
    pub fn step_logged(&mut self, h: f64, log: &mut WarningCount) {
        let t = self.instance.time();
        self.instance.do_step(t, h, log).unwrap_or_else(|e| panic!("step at t = {t}: {e}"));
    }

    /// Steps for `duration` seconds in communication steps of `h`.
    pub fn run(&mut self, duration: f64, h: f64) {
        let n = (duration / h).round() as usize;
        for _ in 0..n {
            self.step(h);
        }
    }

    /// Steps until the instance's time is `t_end`.
    pub fn run_to(&mut self, t_end: f64, h: f64) {
        self.run(t_end - self.instance.time(), h);
        assert!((self.instance.time() - t_end).abs() < 1e-9, "time {} is not {t_end}", self.instance.time());
    }

    pub fn tables(&self) -> &B::Tables {
        self.instance.tables().expect("initialized")
    }
}

/// A logger that keeps the warnings it receives.
#[derive(Default)]
pub struct WarningCount {
    pub warnings: usize,
    pub messages: Vec<String>,
}

impl Log for WarningCount {
    fn warning(&mut self, message: fmt::Arguments<'_>) {
        self.warnings += 1;
        self.messages.push(message.to_string());
    }
    fn event(&mut self, _message: fmt::Arguments<'_>) {}
}

/// Writes `contents` to a file named `name` in a per-process temporary
/// folder and returns its absolute path.
pub fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("loads-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// `|a - b| <= tol * max(1, |b|)`, with both in the message.
#[track_caller]
pub fn assert_close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol * b.abs().max(1.0), "{a} vs {b} (tolerance {tol})");
}
