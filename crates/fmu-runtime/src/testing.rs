//! A block driven by FMI variable names, without a master: the harness of
//! every library's unit tests, and a quick way to call a block from Rust.
//!
//! [`Harness`] goes through the same `Model` calls the C boundary makes
//! (set, initialize, step, get), so a test exercises the checks and the
//! state machine as well as the physics. Its resources are the block's
//! declared [`Block::RESOURCES`], written out once per process: a test reads
//! exactly the bytes the FMU ships.

use std::collections::HashSet;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::block::{Block, Log, NoLog, Resource};
use crate::instance::{Instance, Model};

/// A start value for [`Harness::init_with`], by FMI type.
#[derive(Clone, Copy, Debug)]
pub enum Value<'a> {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(&'a str),
}

/// An instance of block `B`, addressed by variable names.
pub struct Harness<B: Block> {
    pub instance: Instance<B>,
}

impl<B: Block> Harness<B> {
    /// The FMI names of the block's continuous states, in state order.
    pub fn state_names() -> Vec<&'static str> {
        let info = crate::model_info::describe::<B>().unwrap_or_else(|e| panic!("{}: {e}", B::IDENTIFIER));
        info.states.iter().map(|&(s, _)| info.variables[s as usize].spec.name).collect()
    }

    /// The value reference of the variable named `name`.
    pub fn vr(name: &str) -> u32 {
        B::VARIABLES
            .iter()
            .position(|v| v.spec.name == name)
            .unwrap_or_else(|| panic!("{} has no variable \"{name}\"", B::IDENTIFIER)) as u32
    }

    /// A freshly instantiated instance (state Instantiated).
    pub fn fresh() -> Instance<B> {
        Instance::<B>::new(resources_dir::<B>()).unwrap_or_else(|e| panic!("{}: {e}", B::IDENTIFIER))
    }

    /// An instance in initialization mode with `values` set.
    fn prepared(values: &[(&str, Value<'_>)]) -> Result<Instance<B>, String> {
        let mut i = Self::fresh();
        i.setup_experiment(0.0, None).map_err(|e| e.to_string())?;
        i.enter_initialization_mode().map_err(|e| e.to_string())?;
        for &(name, value) in values {
            let vr = [Self::vr(name)];
            match value {
                Value::Real(x) => i.set_real(&vr, &[x]),
                Value::Integer(x) => i.set_integer(&vr, &[x]),
                Value::Boolean(x) => i.set_boolean(&vr, &[x as i32]),
                Value::String(x) => i.set_string(&vr, &[x]),
            }
            .map_err(|e| e.to_string())?;
        }
        Ok(i)
    }

    /// Sets the given values (parameters and inputs) and initializes.
    pub fn init_with(values: &[(&str, Value<'_>)]) -> Self {
        let mut instance = Self::prepared(values).unwrap_or_else(|e| panic!("{}: {e}", B::IDENTIFIER));
        instance.exit_initialization_mode().unwrap_or_else(|e| panic!("{}: {e}", B::IDENTIFIER));
        Harness { instance }
    }

    /// Sets the given Reals (parameters and inputs) and initializes.
    pub fn init(reals: &[(&str, f64)]) -> Self {
        Self::init_with(&reals_as_values(reals))
    }

    /// The error that setting these values, or then leaving initialization
    /// mode, gives.
    pub fn init_err_with(values: &[(&str, Value<'_>)]) -> String {
        match Self::prepared(values) {
            Err(e) => e,
            Ok(mut i) => match i.exit_initialization_mode() {
                Err(e) => e.to_string(),
                Ok(()) => panic!("{}: {values:?} were expected to be refused", B::IDENTIFIER),
            },
        }
    }

    /// [`Harness::init_err_with`] for Reals.
    pub fn init_err(reals: &[(&str, f64)]) -> String {
        Self::init_err_with(&reals_as_values(reals))
    }

    pub fn set(&mut self, name: &str, value: f64) {
        self.instance.set_real(&[Self::vr(name)], &[value]).unwrap_or_else(|e| panic!("setting {name}: {e}"));
    }

    pub fn set_int(&mut self, name: &str, value: i32) {
        self.instance.set_integer(&[Self::vr(name)], &[value]).unwrap_or_else(|e| panic!("setting {name}: {e}"));
    }

    pub fn set_bool(&mut self, name: &str, value: bool) {
        self.instance.set_boolean(&[Self::vr(name)], &[value as i32]).unwrap_or_else(|e| panic!("setting {name}: {e}"));
    }

    pub fn get(&mut self, name: &str) -> f64 {
        let mut out = [0.0];
        self.instance.get_real(&[Self::vr(name)], &mut out).unwrap_or_else(|e| panic!("getting {name}: {e}"));
        out[0]
    }

    pub fn get_int(&mut self, name: &str) -> i32 {
        let mut out = [0];
        self.instance.get_integer(&[Self::vr(name)], &mut out).unwrap_or_else(|e| panic!("getting {name}: {e}"));
        out[0]
    }

    pub fn get_bool(&mut self, name: &str) -> bool {
        let mut out = [0];
        self.instance.get_boolean(&[Self::vr(name)], &mut out).unwrap_or_else(|e| panic!("getting {name}: {e}"));
        out[0] != 0
    }

    /// One communication step of `h`.
    pub fn step(&mut self, h: f64) {
        self.step_logged(h, &mut NoLog);
    }

    /// One communication step of `h` that is expected to fail: its message.
    pub fn step_err(&mut self, h: f64) -> String {
        let t = self.instance.time();
        match self.instance.do_step(t, h, &mut NoLog) {
            Err(e) => e.to_string(),
            Ok(()) => panic!("{}: the step at t = {t} was expected to fail", B::IDENTIFIER),
        }
    }

    /// One communication step of `h`, the block's messages going to `log`.
    pub fn step_logged(&mut self, h: f64, log: &mut dyn Log) {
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

    /// The block's tables, as loaded at initialization.
    pub fn tables(&self) -> &B::Tables {
        self.instance.tables().expect("initialized")
    }
}

fn reals_as_values<'a>(reals: &[(&'a str, f64)]) -> Vec<(&'a str, Value<'static>)> {
    reals.iter().map(|&(n, x)| (n, Value::Real(x))).collect()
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

/// This process's scratch folder.
fn scratch_dir() -> PathBuf {
    std::env::temp_dir().join(format!("impact-fmu-tests-{}", std::process::id()))
}

/// A folder holding block `B`'s declared resources, as its FMU's
/// `resources/` would; written the first time it is asked for.
pub fn resources_dir<B: Block>() -> PathBuf {
    static WRITTEN: Mutex<Option<HashSet<&'static str>>> = Mutex::new(None);
    let dir = scratch_dir().join(B::IDENTIFIER).join("resources");
    let mut written = WRITTEN.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if written.get_or_insert_with(HashSet::new).insert(B::IDENTIFIER) {
        write_resources(&dir, B::RESOURCES).unwrap();
    }
    dir
}

/// Writes `resources` into the folder `dir`, made if missing.
pub fn write_resources(dir: &Path, resources: &[Resource]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for resource in resources {
        std::fs::write(dir.join(resource.file_name), resource.contents)?;
    }
    Ok(())
}

/// A scratch folder laid out as an unpacked FMU's, with a block's declared
/// resources in its `resources/`, removed when dropped. Each one is a folder
/// of its own, so callers on parallel threads never share (or remove) one.
pub struct ScratchFmu {
    root: PathBuf,
}

impl ScratchFmu {
    pub fn new(identifier: &str, resources: &[Resource]) -> std::io::Result<Self> {
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let root = std::env::temp_dir().join(format!("impact-fmu-{}-{n}-{identifier}", std::process::id()));
        write_resources(&root.join("resources"), resources)?;
        Ok(ScratchFmu { root })
    }

    /// The unpacked FMU's folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Its `resources/` folder.
    pub fn resources(&self) -> PathBuf {
        self.root.join("resources")
    }
}

impl Drop for ScratchFmu {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

/// Writes `contents` to a file named `name` in this process's scratch
/// folder and returns its absolute path.
pub fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = scratch_dir();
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
