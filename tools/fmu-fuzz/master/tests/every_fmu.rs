//! The Rust-side master drives every FMU in dist/ (or $IMPACT_FMU_DIST):
//! its default experiment (at most 2000 steps) with finite outputs, an FMU
//! state taken and restored reproducing the next steps bit for bit, and a
//! reset run equal to a fresh one. With no FMU built it says so and passes
//! (`make test` runs it again through tests/fmi/test_masters.py once dist/ exists).

use std::path::PathBuf;

use fmi::traits::FmiStatus;
use fmu_master::{Fmu, Session};

fn dist() -> PathBuf {
    std::env::var_os("IMPACT_FMU_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../dist"))
}

fn rows(session: &mut Session, h: f64, n: usize) -> Vec<Vec<u64>> {
    (0..n)
        .map(|_| {
            session.step(h).expect("step");
            session.outputs().expect("outputs").iter().map(|y| y.to_bits()).collect()
        })
        .collect()
}

/// A system packaged by `fmu-pack system` (dist/<name>.fmu beside
/// tools/systems/<name>.json) is fmpy's FMU container around our blocks,
/// without FMU states: tests/system/test_demo_masters.py runs it, not this test.
fn is_system(fmu: &std::path::Path) -> bool {
    let systems = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../systems");
    fmu.file_stem().is_some_and(|stem| systems.join(stem).with_extension("json").exists())
}

#[test]
fn drives_every_fmu_in_dist() {
    let mut fmus: Vec<PathBuf> = std::fs::read_dir(dist())
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "fmu")).collect()
        })
        .unwrap_or_default();
    fmus.retain(|p| !is_system(p));
    fmus.sort();
    if fmus.is_empty() {
        println!("no FMU in {}: nothing to drive (make fmus builds them)", dist().display());
        return;
    }
    for path in &fmus {
        let fmu = Fmu::load(path).unwrap();
        let id = fmu.identifier();
        let (h, stop) = fmu.default_experiment();
        let steps = ((stop / h).round() as usize).clamp(1, 2000);

        // The default experiment, outputs finite after every step.
        let mut s = Session::start(&fmu, "rust-default", &[]).unwrap_or_else(|e| panic!("{id}: {e}"));
        for k in 0..steps {
            s.step(h).unwrap_or_else(|e| panic!("{id} step {k}: {e}"));
            let y = s.outputs().unwrap();
            assert!(y.iter().all(|v| v.is_finite()), "{id}: a non-finite output after step {k}: {y:?}");
        }

        // An FMU state restored gives the same next steps, bit for bit.
        let mut s = Session::start(&fmu, "rust-state", &[]).unwrap();
        rows(&mut s, h, 5);
        let state = s.instance.get_fmu_state().unwrap_or_else(|e| panic!("{id}: fmi2GetFMUstate {e:?}"));
        let t = s.time;
        let first = rows(&mut s, h, 10);
        s.instance.set_fmu_state(&state).ok().unwrap_or_else(|e| panic!("{id}: fmi2SetFMUstate {e:?}"));
        s.time = t;
        assert_eq!(rows(&mut s, h, 10), first, "{id}: the restored state continued differently");

        // A reset instance runs as a fresh one.
        let mut fresh = Session::start(&fmu, "rust-fresh", &[]).unwrap();
        let expected = rows(&mut fresh, h, 10);
        fresh.restart(&fmu, &[]).unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(rows(&mut fresh, h, 10), expected, "{id}: the reset instance ran differently");

        println!("drove {id}: {steps} steps of {h} s, {} Real outputs", fmu.real_outputs().len());
    }
}
