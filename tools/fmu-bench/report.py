"""Turns the JSON lines of the benchmark's columns into the table that
`make bench` prints and writes to docs/benchmarks.md, with the machine it
ran on and the step-cost targets, pass or fail per row.

usage: report.py --results DIR --out docs/benchmarks.md
(DIR holds c_abi.jsonl, rust.jsonl, fmpy.jsonl and the callgrind files
written by run.sh; see run.sh.)
"""

from __future__ import annotations

import argparse
import collections
import datetime
import json
import pathlib
import platform
import re
import statistics
import subprocess
import sys

FIXTURE = "PassThroughC"
FLOOR = "BenchPassThrough"
# The cheapest shipped block (a gear ratio): its step is nearly all fixed
# cost, so it is compared with the C fixture too: the fixed cost a shipped
# FMU pays, not only the floor.
CHEAPEST_BLOCK = "SpeedReducer"
TARGET = 1.5


def sh(*cmd: str) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        return ""


def machine() -> dict:
    info = {}
    for line in sh("lscpu").splitlines():
        key, _, value = line.partition(":")
        info[key.strip()] = value.strip()
    try:
        import fmpy

        fmpy_version = fmpy.__version__
    except ImportError:
        fmpy_version = "?"
    return {
        "cpu": f"{info.get('Model name', '?')} (family {info.get('CPU family', '?')}, model {info.get('Model', '?')})",
        "cores": f"{info.get('CPU(s)', '?')} CPUs: {info.get('Socket(s)', '?')} socket, "
        f"{info.get('Core(s) per socket', '?')} cores per socket, {info.get('Thread(s) per core', '?')} thread per core",
        "virtualization": info.get("Hypervisor vendor", "none"),
        "kernel": platform.release(),
        "rustc": sh("rustc", "-V"),
        "gcc": sh("gcc", "-dumpfullversion"),
        "python": platform.python_version(),
        "fmpy": fmpy_version,
        "commit": sh("git", "rev-parse", "--short", "HEAD"),
    }


def load(path: pathlib.Path) -> dict:
    """(identifier, column) -> merged record (samples of every round pooled)."""
    merged: dict = {}
    if not path.is_file():
        return merged
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        r = json.loads(line)
        key = (r["identifier"], r["column"])
        m = merged.setdefault(key, {"samples": [], "error": None, "allocations": 0, "counted_steps": 0})
        if r.get("error"):
            m["error"] = r["error"]
            continue
        m["samples"] += r["ns_per_step"]
        for k in ("steps_per_rep", "runs_per_rep", "sub_steps"):
            if r.get(k) is not None:
                m[k] = r[k]
        m["log_messages"] = m.get("log_messages", 0) + r.get("log_messages", 0)
        m["allocations"] += r.get("allocations", 0)
        m["counted_steps"] += r.get("counted_steps", 0)
    return merged


def median(m) -> float | None:
    return statistics.median(m["samples"]) if m and m["samples"] and not m["error"] else None


def cell(m, scale: float = 1.0, digits: int = 1) -> str:
    """median (min-max) of the samples, or the error."""
    if m is None:
        return "-"
    if m["error"]:
        return "error: " + m["error"][:80]
    s = [x * scale for x in m["samples"]]
    if not s:
        return "-"
    return f"{statistics.median(s):.{digits}f} ({min(s):.{digits}f}-{max(s):.{digits}f})"


def ratio_cell(a, b) -> tuple[str, bool | None]:
    if a is None or b is None or b <= 0:
        return "-", None
    r = a / b
    # Three decimals where two would round across the target.
    digits = 3 if abs(r - TARGET) < 0.005 else 2
    return f"{r:.{digits}f}x", r <= TARGET


def minimum(m) -> float | None:
    return min(m["samples"]) if m and m["samples"] and not m["error"] else None


def ratio_of_minima(a, b) -> str:
    """The same ratio from the fastest repetition of each column: the least
    disturbed by other load on the machine."""
    x, y = minimum(a), minimum(b)
    return f"{x / y:.2f}x" if x is not None and y else "-"


def simulate_cell(m) -> str:
    """µs per step of a whole simulate_fmu, and over how many steps the
    call's fixed costs (XML, loading, instantiation) are spread."""
    text = cell(m, 1e-3, 2)
    if m and not m["error"] and m.get("steps_per_rep"):
        text += f" over {m['steps_per_rep']:,} steps"
    return text


def alloc_cell(m) -> str:
    """Allocations in the counted steps, and any logger message the FMU sent."""
    if not m or m["error"]:
        return "-"
    text = f"{m['allocations']} in {m['counted_steps']:,}"
    if m.get("log_messages"):
        text += f"; {m['log_messages']} logger messages"
    return text


def verdict(ok: bool | None) -> str:
    return {True: "pass", False: "**FAIL**", None: "-"}[ok]


def callgrind(results: pathlib.Path) -> dict:
    """Instructions per step from the callgrind runs of run.sh, if any.

    run.sh collects only inside fmi2SetReal, fmi2DoStep and fmi2GetReal.
    Per binary: the inclusive instructions of each of the three divided by
    the steps the harness counted (the one fmi2SetReal of each run's
    initialization is in it too: a few in thousands), and every function
    called from them by exclusive instructions per step (aggregated over
    the source files callgrind splits an inlined function into)."""
    out = {}
    for name in (FIXTURE, FLOOR, CHEAPEST_BLOCK):
        incl, excl, run = (results / f"callgrind_{name}.{k}" for k in ("inclusive", "exclusive", "json"))
        if not (incl.is_file() and excl.is_file() and run.is_file()):
            continue
        r = json.loads(run.read_text().splitlines()[0])
        if r.get("error") or not r.get("counted_steps"):
            continue
        steps = r["counted_steps"]
        pattern = re.compile(r"^\s*([\d,]+) \(\s*[\d.]+%\)\s+(\S+?):(.+?)(?: \[(.+)\])?$")

        def rows(path):
            for line in path.read_text().splitlines():
                m = pattern.match(line)
                if m:
                    yield int(m.group(1).replace(",", "")), m.group(3).strip(), m.group(4) or ""

        calls = {}
        for ir, function, obj in rows(incl):
            for f in ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal"):
                if function == f and f not in calls:
                    calls[f] = ir / steps
        own = collections.Counter()
        for ir, function, obj in rows(excl):
            if function != "PROGRAM TOTALS":
                own[function] += ir
        top = [(f, ir / steps) for f, ir in own.most_common(12) if ir / steps >= 1.0]
        out[name] = {"calls": calls, "top": top, "steps": steps}
    return out


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--results", required=True, type=pathlib.Path)
    parser.add_argument("--out", required=True, type=pathlib.Path)
    parser.add_argument("--seconds", type=float, default=None, help="wall time of the whole run")
    args = parser.parse_args()
    res = args.results
    data = {**load(res / "c_abi.jsonl"), **load(res / "rust.jsonl"), **load(res / "fmpy.jsonl")}
    get = lambda i, c: data.get((i, c))
    fmus = sorted({i for (i, c) in data if c == "c_abi" and i not in (FIXTURE, FLOOR)})
    mach = machine()
    loadavg = (res / "loadavg").read_text().split() if (res / "loadavg").is_file() else []

    lines: list[str] = []
    w = lines.append
    w("# Benchmarks: the cost of a step")
    w("")
    w(f"Generated by `make bench` (`tools/fmu-bench/run.sh`) on "
      f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC at commit `{mach['commit']}`"
      + (f", in {args.seconds:.0f} s" if args.seconds else "") + ". Do not edit: run `make bench` again.")
    w("")
    w("## Machine")
    w("")
    w(f"- CPU: {mach['cpu']}; {mach['cores']}; hypervisor: {mach['virtualization']}")
    w(f"- Linux {mach['kernel']}; {mach['rustc']} (the FMUs in dist/: the workspace's fmu profile, fat LTO; "
      f"the floor and the Rust columns: its release profile); gcc {mach['gcc']} -O2; "
      f"Python {mach['python']}, fmpy {mach['fmpy']}")
    if loadavg:
        w(f"- load average before / after the run: {loadavg[0]} / {loadavg[-1]} (other processes on this machine "
          "share its 2 cores: the spread shows it)")
    w("")

    # ---- targets
    fixture, floor = get(FIXTURE, "c_abi"), get(FLOOR, "c_abi")
    floor_ratio, floor_ok = ratio_cell(median(floor), median(fixture))
    cheapest = get(CHEAPEST_BLOCK, "c_abi")
    cheapest_ratio, cheapest_ok = ratio_cell(median(cheapest), median(fixture))
    block_rows = []
    for i in fmus:
        r, ok = ratio_cell(median(get(i, "c_abi")), median(get(i, "physics")))
        block_rows.append((i, r, ok))
    judged = [ok for _, _, ok in block_rows if ok is not None]
    alloc_total = sum((get(i, "c_abi") or {}).get("allocations", 0) for i in fmus + [FLOOR])
    alloc_steps = sum((get(i, "c_abi") or {}).get("counted_steps", 0) for i in fmus + [FLOOR])
    alloc_errors = [i for i in fmus + [FLOOR] if (get(i, "c_abi") or {}).get("error")]
    w("## Targets")
    w("")
    w("| target | measured | result |")
    w("|---|---|---|")
    w(f"| the runtime's floor within {TARGET}x of the minimal C FMU (same harness, same run) | "
      f"{cell(floor)} ns vs {cell(fixture)} ns: {floor_ratio} | {verdict(floor_ok)} |")
    w(f"| {CHEAPEST_BLOCK}, a shipped FMU, within {TARGET}x of the minimal C FMU (same harness, same run) | "
      f"{cell(cheapest)} ns vs {cell(fixture)} ns: {cheapest_ratio} (minima {ratio_of_minima(cheapest, fixture)}) | "
      f"{verdict(cheapest_ok)} |")
    w(f"| no heap allocation on fmi2SetReal + fmi2DoStep + fmi2GetReal, logging off | "
      f"{alloc_total} allocations in {alloc_steps:,} steps of {len(fmus) + 1} Rust FMUs through the C ABI "
      f"(counting malloc in the harness); `cargo test -p fmu-bench --test no_allocation` for the safe side | "
      f"{verdict(alloc_total == 0 and not alloc_errors and alloc_steps > 0)} |")
    ratios = [median(get(i, "c_abi")) / median(get(i, "physics")) for i, _, ok in block_rows if ok is not None]
    worst = f"{max(ratios):.2f}x" if ratios else "-"
    unjudged = len(block_rows) - len(judged)
    if not judged:
        blocks_verdict = None
    elif not all(judged):
        blocks_verdict = False
    else:
        blocks_verdict = True if unjudged == 0 else None
    w(f"| each block's step within {TARGET}x of its direct Rust call (physics only) | "
      f"{sum(judged)} of {len(judged)} measured blocks within, worst {worst}"
      + (f"; {unjudged} without a figure (see the table)" if unjudged else "")
      + f" | {verdict(blocks_verdict)} |")
    w("")

    # ---- per-FMU table
    w("## Step cost of every FMU in dist/")
    w("")
    w("ns per communication step (DefaultExperiment step size, every Real input set and every Real output read), "
      "median (min-max) over all repetitions; fmpy in µs.")
    w("")
    w("| FMU | sub-steps per step | C ABI, ns | runtime without C ABI, ns | physics only, ns | "
      f"C ABI / physics, medians (target <= {TARGET}x) | same, minima | C ABI / runtime | "
      "allocations in the step loop | Model Exchange SetTime + GetDerivatives, ns | "
      "fmpy FMU2Slave loop, µs | fmpy simulate_fmu, µs per step |")
    w("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for i, r, ok in block_rows:
        c, rm, ph = get(i, "c_abi"), get(i, "rust_model"), get(i, "physics")
        sub = next((m.get("sub_steps") for m in (rm, ph) if m and m.get("sub_steps") is not None), "-")
        r2, _ = ratio_cell(median(c), median(rm))
        allocs = alloc_cell(c)
        w(f"| {i} | {sub} | {cell(c)} | {cell(rm)} | {cell(ph)} | {r} {verdict(ok)} | {ratio_of_minima(c, ph)} | "
          f"{r2} | {allocs} | {cell(get(i, 'me_derivatives'))} | "
          f"{cell(get(i, 'fmpy_slave'), 1e-3, 2)} | {simulate_cell(get(i, 'fmpy_simulate'))} |")
    w("")

    # ---- floor table
    w("## The floor")
    w("")
    w(f"`{FLOOR}` (tools/fmu-bench/floor) copies two Real inputs to two Real outputs through this runtime; "
      f"`{FIXTURE}` (tools/fmu-bench/c/passthrough_fmu.c) is the same pass-through written by hand in C with the "
      "same checks (component pointer and magic, state table, value references and causality, finite values "
      "checked before any is written, step continuity and stop time, every computed value finite after the "
      "step); `c/same_checks.c` makes the same refused "
      "calls on both before they are timed. Both run through the same harness, interleaved, in the same run.")
    w("")
    w("| binary | C ABI, ns per step | vs the C fixture, medians | same, minima | runtime without C ABI, ns | "
      "physics only, ns | allocations |")
    w("|---|---|---|---|---|---|---|")
    for i in (FIXTURE, FLOOR):
        c = get(i, "c_abi")
        r, ok = ratio_cell(median(c), median(fixture))
        allocs = alloc_cell(c)
        w(f"| {i} | {cell(c)} | {r}{'' if i == FIXTURE else ' ' + verdict(ok)} | {ratio_of_minima(c, fixture)} | "
          f"{cell(get(i, 'rust_model'))} | {cell(get(i, 'physics'))} | {allocs} |")
    w("")

    f_abi, f_phys = median(floor), median(get(FLOOR, "physics"))
    c_fix = median(fixture)
    if f_abi is not None and f_phys is not None:
        fixed = f_abi - f_phys
        threshold = fixed / (TARGET - 1)
        failing = [(i, median(get(i, "physics")), median(get(i, "c_abi"))) for i, _, ok in block_rows if ok is False]
        cheap = [f"{i} at {p:.0f} ns" for i, p, _ in failing if p < threshold]
        others = [f"{i} ({c - p:.0f} ns over {p:.0f} ns)" for i, p, c in failing if p >= threshold]
        fixture_note = ""
        if c_fix is not None:
            fixture_note = (f" The hand-written C fixture's whole step, its two copies included, costs {c_fix:.0f} ns: "
                            f"with that in place of {fixed:.0f} ns, no FMU of any make could meet the target for "
                            f"physics under {c_fix / (TARGET - 1):.0f} ns.")
        w(f"The FMI layer's fixed cost per step, the floor's C ABI minus its physics, is {fixed:.0f} ns. A block "
          f"whose physics costs p ns meets the {TARGET}x target only if p + {fixed:.0f} <= {TARGET} p, that is "
          f"p >= {threshold:.0f} ns.{fixture_note} Of the {len(failing)} blocks that fail it above, {len(cheap)} "
          "are cheaper than that" + (f" ({', '.join(cheap)})" if cheap else "")
          + (f"; the others pay more than the floor's overhead: {', '.join(others)}" if others else "")
          + ".")
        w("")

    cg = callgrind(res)
    if cg:
        w("### Where the floor's time goes")
        w("")
        w("Instructions per step counted by `valgrind --tool=callgrind` on the same harness (deterministic, "
          "unlike the timings; perf has no hardware counters on this virtual machine).")
        w("")
        w("| call | " + " | ".join(cg) + " |")
        w("|---|" + "---|" * len(cg))
        for f in ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal"):
            w(f"| {f} (inclusive) | " + " | ".join(f"{cg[n]['calls'].get(f, 0):.0f}" for n in cg) + " |")
        w("| total | " + " | ".join(f"{sum(cg[n]['calls'].values()):.0f}" for n in cg) + " |")
        w("")
        if FLOOR in cg:
            w(f"The Rust floor's own functions, exclusive instructions per step:")
            w("")
            w("| function | instructions per step |")
            w("|---|---|")
            for f, ir in cg[FLOOR]["top"]:
                w(f"| `{f}` | {ir:.0f} |")
            w("")

    w("## What each column measures")
    w("")
    w("- **C ABI**: `tools/fmu-bench/c/harness.c` (gcc -O2) dlopen()s `binaries/linux64/<Identifier>.so` of the "
      "extracted FMU, instantiates it with the GUID of its modelDescription.xml (logging off), and times "
      "`fmi2SetReal(all Real inputs)`, `fmi2DoStep(t, h)`, `fmi2GetReal(all Real outputs)` per step.")
    w("- **runtime without C ABI**: the same three calls from Rust, as the runtime's `ffi/` makes them behind its call "
      "table but without crossing the C boundary: `component::dispatch` (the state guard) into "
      "`Model::set_real`, `Model::do_step`, `Model::get_real` of the block's own `Instance<B>`, all static "
      "(`fmu_bench::model_run_on`). C ABI minus this is the cost of the runtime's `ffi/` itself (pointer and magic check, "
      "call table, catch_unwind, slices, status) and of the three calls being apart, which the Rust loop lets "
      "the compiler see through.")
    w("- **physics only**: the concrete block struct with the plan's inputs written into its fields once (they "
      "are the same at every step), then per step `discrete_update`, the runtime's RK4 over the step (same "
      "sub-steps and clamps), `derivatives` and `outputs` at the end, and `black_box` on the block; the outputs "
      "are read after the loop (`fmu_bench::physics`). This is the block's own work and nothing else: no value "
      "references, no copies in or out, no checks, no state machine, no dynamic dispatch. It is \"its direct "
      "Rust call\" of the target, taken at its cheapest.")
    w("- **Model Exchange SetTime + GetDerivatives** (blocks with states; `-` without): one right-hand side "
      "evaluation of a Model Exchange instance in Continuous-Time Mode as an integrator asks for it, "
      "`fmi2SetTime` (the outputs go stale, so the block is evaluated afresh) then `fmi2GetDerivatives`, from "
      "Rust through `component::dispatch` like the runtime column (`fmu_bench::derivatives_run`), ns per "
      "evaluation. One communication step of the C ABI column makes 4 such evaluations per RK4 sub-step.")
    w("- **fmpy**: `FMU2Slave` running the same loop from Python (µs per step), and one whole "
      "`simulate_fmu(validate=False)` of the DefaultExperiment on the extracted FMU divided by its steps "
      "(includes reading the XML, loading, instantiating and recording).")
    w("- **sub-steps per step**: internal RK4 steps of `integrator.maxStep` per communication step (0: no states).")
    w("- **allocations in the step loop**: malloc/calloc/realloc/aligned allocations made while the harness's "
      "timed loops ran, counted by the harness's own malloc (the FMU binary calls it), over every counted step.")
    w("")
    w("Every column drives the same plan: every Real input at the midpoint of its declared [min, max], or 1.0 "
      "without one (the rule of the generic tests), default parameters, the FMU's DefaultExperiment. A repetition "
      "is about 25 ms of steps, in runs of at most the DefaultExperiment, each on a fresh instance (only the step "
      "loop is timed); the repetitions of all FMUs and columns are interleaved, over several rounds. "
      "Benchmarks print figures; no test asserts a time.")
    w("")
    text = "\n".join(lines) + "\n"
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
