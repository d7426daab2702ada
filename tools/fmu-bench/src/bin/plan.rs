//! Prints the plan line of the benchmark's floor (`BenchPassThrough`) or of
//! the C fixture (the same pass-through in C: same value references, inputs
//! and experiment, its own GUID) for the C harness and the direct bench.
//!
//! usage: bench-plan floor|c-fixture BINARY.so FMU_DIR

#![forbid(unsafe_code)]

use std::path::Path;
use std::process::ExitCode;

use fmu_bench::{C_FIXTURE_GUID, C_FIXTURE_IDENTIFIER, Plan};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [which, so, dir] = args.as_slice() else {
        eprintln!("usage: bench-plan floor|c-fixture BINARY.so FMU_DIR");
        return ExitCode::from(2);
    };
    let info = match fmu_runtime::describe::<bench_floor::BenchPassThrough>() {
        Ok(info) => info,
        Err(e) => {
            eprintln!("bench-plan: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut plan = Plan::from_info(&info, Path::new(so), Path::new(dir));
    match which.as_str() {
        "floor" => {}
        "c-fixture" => {
            plan.identifier = C_FIXTURE_IDENTIFIER.into();
            plan.guid = C_FIXTURE_GUID.into();
        }
        other => {
            eprintln!("bench-plan: \"{other}\" is neither floor nor c-fixture");
            return ExitCode::from(2);
        }
    }
    println!("{}", plan.to_line());
    ExitCode::SUCCESS
}
