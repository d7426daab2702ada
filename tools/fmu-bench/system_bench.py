"""The system bench: wall time of the demonstration vehicle's
whole mission (tools/systems/DemoVehicle.json, its experiment's stopTime)
at h = 10 ms and 1 ms in each master, as a factor of real time, and the
share of it spent inside our FMUs' fmi2DoStep.

- Rust master: `fmu-master system` (its stepping loop's own wall time), and
  once more with `--profile`, which times every fmi2DoStep: the time inside
  the FMUs. The other masters call the same FMUs the same number of times
  on the same trajectory (they agree to 1e-4, tests/system/test_demo_masters.py),
  so that time is theirs too, and the rest of their wall time is the
  master's (transfers, observers, its own loop).
- ecos and libcosim: the SSP, stepped to the end in one call.
- fmpy: the container FMU (packed again with the step as its internal
  step), `simulate_fmu` reading the outputs every 10 s.

Writes docs/system_benchmarks.md and prints the table. Run by
tools/fmu-bench/run.sh (make bench) after make fmus; about 2 minutes at
10 ms and 20 at 1 ms on 2 cores (BENCH_SYSTEM_STEPS="0.01" for the first only).

usage: system_bench.py [--out docs/system_benchmarks.md] [--steps 0.01,0.001] [--stop T]
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
DESCRIPTION = ROOT / "tools" / "systems" / "DemoVehicle.json"
DIST = ROOT / "dist"
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "release"
GOAL = 1000.0  # times faster than real time at h = 10 ms in the fastest master


def rust(h: float, stop: float, profile: bool) -> dict:
    args = [str(TARGET / "fmu-master"), "system", str(DESCRIPTION), "--fmus", str(DIST), "--step", repr(h),
            "--stop", repr(stop)] + (["--profile"] if profile else [])
    run = json.loads(subprocess.run(args, capture_output=True, text=True, check=True).stdout)
    inside = sum(run["doStepSeconds"].values()) if profile else None
    return {"wall": run["wallSeconds"], "inside": inside, "per_component": run["doStepSeconds"]}


def ecos(h: float, stop: float) -> float:
    import ecospy as eco

    sim = eco.EcosSimulation(ssp_path=str(DIST / "DemoVehicle.ssp"), step_size=h)
    try:
        assert sim.init(parameter_set="DemoVehicle")
        started = time.perf_counter()
        sim.step(int(round(stop / h)))
        return time.perf_counter() - started
    finally:
        sim.terminate()
        sim.free()


def libcosim(h: float, stop: float) -> float:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(ssp_path=str(DIST / "DemoVehicle.ssp"), step_size=int(round(h * 1e9)))
    started = time.perf_counter()
    assert execution.step(step_count=int(round(stop / h)))
    return time.perf_counter() - started


def container(h: float, stop: float, work: pathlib.Path) -> float:
    from fmpy import simulate_fmu

    fmu = DIST / "DemoVehicle.fmu"
    if h != json.loads(DESCRIPTION.read_text())["experiment"]["stepSize"]:
        subprocess.run([str(TARGET / "fmu-pack"), "system", "--step", repr(h), "--out", str(work), str(DESCRIPTION)],
                       cwd=ROOT, check=True, capture_output=True)
        fmu = work / "DemoVehicle.fmu"
    started = time.perf_counter()
    simulate_fmu(str(fmu), stop_time=stop, output_interval=10.0, output=["vehicle.distance"])
    return time.perf_counter() - started


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "system_benchmarks.md"))
    parser.add_argument("--steps", default=os.environ.get("BENCH_SYSTEM_STEPS", "0.01,0.001"))
    parser.add_argument("--stop", type=float, default=json.loads(DESCRIPTION.read_text())["experiment"]["stopTime"])
    args = parser.parse_args()
    steps = [float(h) for h in args.steps.split(",")]
    work = pathlib.Path(tempfile.mkdtemp(prefix="system-bench-"))
    rows, profiles = [], {}
    for h in steps:
        print(f"system bench: h = {h * 1e3:g} ms, {args.stop:g} s of mission", file=sys.stderr)
        profile = rust(h, args.stop, profile=True)
        profiles[h] = profile
        walls = {"Rust master (JSON)": rust(h, args.stop, profile=False)["wall"], "ecos (SSP)": ecos(h, args.stop),
                 "libcosim (SSP)": libcosim(h, args.stop), "fmpy (container FMU)": container(h, args.stop, work)}
        for master, wall in walls.items():
            rows.append((h, master, wall, args.stop / wall, min(1.0, profile["inside"] / wall)))
            print(f"  {master:22s} {wall:8.2f} s  {args.stop / wall:8.0f}x real time", file=sys.stderr)

    fastest = max((r for r in rows if r[0] == 0.01), key=lambda r: r[3], default=None)
    lines = [
        "# System benchmark: the demonstration vehicle in four masters",
        "",
        f"Generated by `tools/fmu-bench/system_bench.py` (`make bench`) on {datetime.date.today()}, commit "
        f"`{subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True, cwd=ROOT).stdout.strip()}`, "
        f"{os.cpu_count()} CPUs ({platform.processor() or platform.machine()}), load average "
        f"{os.getloadavg()[0]:.1f} at the end (the machine is shared: figures vary by tens of percent).",
        "",
        f"The whole mission of tools/systems/DemoVehicle.json ({args.stop:g} s simulated, 18 FMUs, 48 connections), "
        "fixed step h. *Inside FMUs*: the time spent in the 18 fmi2DoStep calls of every step, measured in the Rust "
        "master with `--profile` (the same FMUs, steps and trajectory in every master), as a share of each master's "
        "wall time; the rest is the master's own (transfers through get/set, observers, its loop).",
        "",
        "| h | master | wall time (s) | x real time | inside our FMUs |",
        "|---|---|---|---|---|",
    ]
    for h, master, wall, factor, share in rows:
        lines.append(f"| {h * 1e3:g} ms | {master} | {wall:.2f} | {factor:,.0f} | {share:.0%} |")
    if fastest:
        met = "met" if fastest[3] >= GOAL else "not met"
        lines += ["", f"Goal at h = 10 ms: at least {GOAL:,.0f}x real time in the fastest master: **{met}** "
                  f"({fastest[1]}, {fastest[3]:,.0f}x)."]
    for h, profile in profiles.items():
        per = sorted(profile["per_component"].items(), key=lambda kv: -kv[1])
        n = int(round(args.stop / h))
        lines += ["", f"Where the FMU time goes at h = {h * 1e3:g} ms (Rust master, {n:,} steps; microseconds per step):",
                  "", "| component | us/step |", "|---|---|"]
        lines += [f"| {name} | {seconds / n * 1e6:.2f} |" for name, seconds in per]
        top = per[:3]
        lines += ["", f"What limits it at h = {h * 1e3:g} ms: the FMUs' own steps take {profile['inside']:.2f} s of the "
                  f"Rust master's {profile['wall']:.2f} s; {', '.join(name for name, _ in top)} take "
                  f"{sum(s for _, s in top) / profile['inside']:.0%} of that."]
    lines.append("")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
