//! Test helpers shared by the two engine blocks' unit tests: an instance
//! driven through the runtime's own calls, variables addressed by FMI name.

use std::fmt;
use std::path::PathBuf;

use fmu_runtime::{Block, Instance, Log, Model, NoLog};

use crate::map::EngineMap;

pub const RESOURCES_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/resources");

/// An initialized instance of engine block `B`.
pub struct Engine<B: Block<Tables = EngineMap>> {
    pub instance: Instance<B>,
}

impl<B: Block<Tables = EngineMap>> Engine<B> {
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

    fn prepared(reals: &[(&str, f64)], map_file: Option<&str>) -> Instance<B> {
        let mut i = Self::fresh();
        for &(name, value) in reals {
            i.set_real(&[Self::vr(name)], &[value]).unwrap();
        }
        if let Some(file) = map_file {
            i.set_string(&[Self::vr("mapFile")], &[file]).unwrap();
        }
        i.setup_experiment(0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i
    }

    /// Sets the given Reals (parameters and inputs) and initializes.
    pub fn init(reals: &[(&str, f64)]) -> Self {
        let mut instance = Self::prepared(reals, None);
        instance.exit_initialization_mode().unwrap();
        Engine { instance }
    }

    /// The error that leaving initialization mode gives with these Reals.
    pub fn init_err(reals: &[(&str, f64)]) -> String {
        Self::prepared(reals, None).exit_initialization_mode().unwrap_err().to_string()
    }

    /// The error that leaving initialization mode gives with this map file.
    pub fn init_map_err(file: &str) -> String {
        Self::prepared(&[], Some(file)).exit_initialization_mode().unwrap_err().to_string()
    }

    pub fn set(&mut self, name: &str, value: f64) {
        self.instance.set_real(&[Self::vr(name)], &[value]).unwrap();
    }

    pub fn set_bool(&mut self, name: &str, value: bool) {
        self.instance.set_boolean(&[Self::vr(name)], &[value as i32]).unwrap();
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

    /// Steps for `duration` seconds in communication steps of `h`.
    pub fn run(&mut self, duration: f64, h: f64) {
        let n = (duration / h).round() as usize;
        for _ in 0..n {
            let t = self.instance.time();
            self.instance.do_step(t, h, &mut NoLog).unwrap();
        }
    }

    /// Steps until the instance's time is `t_end`.
    pub fn run_to(&mut self, t_end: f64, h: f64) {
        self.run(t_end - self.instance.time(), h);
        assert!((self.instance.time() - t_end).abs() < 1e-9, "time {} is not {t_end}", self.instance.time());
    }

    pub fn map(&self) -> &EngineMap {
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
    let dir = std::env::temp_dir().join(format!("engines-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}
