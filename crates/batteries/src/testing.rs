//! Test helpers shared by the battery blocks' unit tests: an instance driven
//! through the runtime's own calls, variables addressed by FMI name.

use std::fmt;
use std::path::PathBuf;

use fmu_runtime::{Block, Instance, Log, Model, NoLog};

pub const RESOURCES_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

/// An initialized instance of battery block `B`.
pub struct Bat<B: Block> {
    pub instance: Instance<B>,
}

/// A start value for [`Bat::init`]: Reals, Integers (cell counts) and Strings.
#[derive(Clone, Copy)]
pub enum V<'a> {
    R(f64),
    I(i32),
    S(&'a str),
}

impl<B: Block> Bat<B> {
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

    fn prepared(values: &[(&str, V<'_>)]) -> Result<Instance<B>, String> {
        let mut i = Self::fresh();
        for &(name, value) in values {
            let vr = [Self::vr(name)];
            match value {
                V::R(x) => i.set_real(&vr, &[x]),
                V::I(n) => i.set_integer(&vr, &[n]),
                V::S(s) => i.set_string(&vr, &[s]),
            }
            .map_err(|e| e.to_string())?;
        }
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        Ok(i)
    }

    /// Sets the given values (parameters and inputs) and initializes.
    pub fn init(values: &[(&str, V<'_>)]) -> Self {
        let mut instance = Self::prepared(values).unwrap();
        instance.exit_initialization_mode().unwrap();
        Bat { instance }
    }

    /// Initializes with Real values only.
    pub fn init_reals(reals: &[(&str, f64)]) -> Self {
        let values: Vec<(&str, V<'_>)> = reals.iter().map(|&(n, x)| (n, V::R(x))).collect();
        Self::init(&values)
    }

    /// The error that setting these values or leaving initialization mode gives.
    pub fn init_err(values: &[(&str, V<'_>)]) -> String {
        match Self::prepared(values) {
            Err(e) => e,
            Ok(mut i) => i.exit_initialization_mode().unwrap_err().to_string(),
        }
    }

    pub fn set(&mut self, name: &str, value: f64) {
        self.instance.set_real(&[Self::vr(name)], &[value]).unwrap();
    }

    pub fn get(&mut self, name: &str) -> f64 {
        let mut out = [0.0];
        self.instance.get_real(&[Self::vr(name)], &mut out).unwrap();
        out[0]
    }

    pub fn get_bool(&mut self, name: &str) -> bool {
        let mut out = [0];
        self.instance.get_boolean(&[Self::vr(name)], &mut out).unwrap();
        out[0] != 0
    }

    /// One communication step of `h` with the given logger.
    pub fn step_logged(&mut self, h: f64, log: &mut dyn Log) {
        let t = self.instance.time();
        self.instance.do_step(t, h, log).unwrap();
    }

    /// Steps for `duration` seconds in communication steps of `h`.
    pub fn run(&mut self, duration: f64, h: f64) {
        let n = (duration / h).round() as usize;
        for _ in 0..n {
            self.step_logged(h, &mut NoLog);
        }
    }
}

/// A logger that keeps the warnings it receives.
#[derive(Default)]
pub struct Warnings {
    pub messages: Vec<String>,
}

impl Log for Warnings {
    fn warning(&mut self, message: fmt::Arguments<'_>) {
        self.messages.push(message.to_string());
    }
    fn event(&mut self, _message: fmt::Arguments<'_>) {}
}

/// Writes `contents` to a file named `name` in a per-process temporary
/// folder and returns its absolute path.
pub fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("batteries-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// The shipped cell file with one table's text replaced, as a temporary file.
pub fn shipped_with(name: &str, from: &str, to: &str) -> PathBuf {
    let text = crate::cell::CELL_RESOURCE.contents;
    assert!(text.contains(from), "the shipped file has no {from:?}");
    temp_file(name, &text.replacen(from, to, 1))
}
