//! The direct Rust columns of the benchmark, for every plan line whose
//! identifier is a Rust block: "runtime, no C ABI" (`fmu_bench::model_run_on`)
//! and "physics only" (`fmu_bench::physics`), and for a block with states
//! the Model Exchange right-hand side (`fmu_bench::derivatives_run`). Repetitions of every block
//! and column are interleaved. One JSON line per FMU and column on stdout.
//!
//! usage: bench-direct --plan FILE [--target-ms MS] [--reps N]

#![forbid(unsafe_code)]

use std::process::ExitCode;

use fmu_bench::{Job, Plan, derivatives_run, find_block, json_line, model_run, physics, run_interleaved, sub_steps};

const USAGE: &str = "usage: bench-direct --plan FILE [--target-ms MS] [--reps N]";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut plan_file, mut target_ms, mut reps) = (None, 25.0, 7usize);
    for pair in args.chunks(2) {
        match (pair[0].as_str(), pair.get(1).map(|v| v.as_str())) {
            ("--plan", Some(v)) => plan_file = Some(v.to_string()),
            ("--target-ms", Some(v)) if v.parse::<f64>().is_ok_and(|x| x > 0.0) => target_ms = v.parse().unwrap(),
            ("--reps", Some(v)) if v.parse::<usize>().is_ok_and(|n| n > 0) => reps = v.parse().unwrap(),
            _ => {
                eprintln!("{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let Some(plan_file) = plan_file else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let text = match std::fs::read_to_string(&plan_file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("bench-direct: {plan_file}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut plans = Vec::new();
    for line in text.lines().filter(|l| !l.is_empty() && !l.starts_with('#')) {
        match Plan::parse_line(line) {
            Ok(p) => plans.push(p),
            Err(e) => {
                eprintln!("bench-direct: {plan_file}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let mut jobs = Vec::new();
    for plan in &plans {
        // The C fixture, or an FMU of no Rust library: not a direct row.
        let Some(entry) = find_block(&plan.identifier) else { continue };
        let info = match (entry.describe)() {
            Ok(i) => i,
            Err(e) => {
                jobs.push(Job::failed(plan, "rust_model", None, e));
                continue;
            }
        };
        let subs = Some(sub_steps(&info, plan.step));
        if info.guid != plan.guid {
            let e = format!(
                "the FMU's GUID {} is not the declaration's {} (dist/ is stale: run make fmus)",
                plan.guid, info.guid
            );
            jobs.push(Job::failed(plan, "rust_model", subs, e));
            continue;
        }
        let states = info.states.len();
        if states > 0 {
            let run = Box::new(move |n| derivatives_run(&entry, plan, states, n));
            jobs.push(Job::new(plan, "me_derivatives", None, run));
        }
        match physics::find(&plan.identifier) {
            Some(p) => {
                jobs.push(Job::new(plan, "rust_model", subs, Box::new(move |n| (p.runtime)(plan, n))));
                jobs.push(Job::new(plan, "physics", subs, Box::new(move |n| (p.run)(plan, n))));
            }
            None => {
                jobs.push(Job::new(plan, "rust_model", subs, Box::new(move |n| model_run(&entry, plan, n))));
                jobs.push(Job::failed(
                    plan,
                    "physics",
                    subs,
                    "no physics entry (build.rs writes one for every entry of a library's BLOCKS)".into(),
                ));
            }
        }
    }
    run_interleaved(&mut jobs, target_ms, reps);
    for job in &jobs {
        println!("{}", json_line(&job.identifier, job.column, &job.result(), job.sub_steps));
    }
    ExitCode::SUCCESS
}
