"""The reference result of every block's FMU for its default experiment, as
the Modelica Association's Reference-FMUs ship `<Model>_ref.csv`.

    .venv/bin/python tests/reference/generate.py              # every FMU in dist/
    .venv/bin/python tests/reference/generate.py Battery Windage  # only these

rewrites tests/reference/<Identifier>.csv from dist/<Identifier>.fmu, and
tests/fmi/test_reference_results.py runs the same simulation and compares it
with the file, so a changed behaviour shows as a CSV diff in review.

The rule, one for every FMU:

- fmpy's `simulate_fmu` as a Co-Simulation master, with the model
  description's DefaultExperiment: startTime, stopTime, and stepSize as the
  communication step; no inputs set, every start value the declared one;
- the columns: "time" and every output (Real, Integer and Boolean), in value
  reference order;
- the rows: the start time, every k-th communication point after it with
  k = max(1, round(N / 100)) and N = (stop - start) / stepSize (the number of
  steps), and the stop time: 101 rows for most FMUs, at most 102. It is
  an output interval of max(stepSize, (stop - start) / 100) taken from the run
  at the default step (a coarser communication step would change the result);
- a Real as Python's repr (the shortest text that reads back to the same
  double), an Integer as an integer, a Boolean as 0 or 1.

The system containers (dist/<name>.fmu of tools/systems/<name>.json,
DemoVehicle) are left out, as the generic tests leave them out: its default
experiment is the whole mission, minutes of fmpy's container, and
tests/system/test_demo_masters.py checks that run against three other masters.

Only fmpy is needed: the script runs on its own, outside pytest.
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys

from fmpy import read_model_description, simulate_fmu

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent.parent
DIST = ROOT / "dist"
SYSTEMS = ROOT / "tools" / "systems"

ROWS_TARGET = 100


def block_fmus(dist: pathlib.Path = DIST) -> list[pathlib.Path]:
    """The blocks' FMUs in dist/, without the system containers (the rule of
    tests/helpers.py's fmu_paths)."""
    return sorted(p for p in dist.glob("*.fmu") if not (SYSTEMS / f"{p.stem}.json").exists())


def outputs(md) -> list:
    """The outputs a reference result records, in value reference order."""
    return sorted((v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Integer", "Boolean")),
                  key=lambda v: v.valueReference)


def simulate(filename: str | pathlib.Path, md=None) -> tuple[list[str], list[list]]:
    """The default experiment of one FMU (a .fmu or its extracted directory):
    the header and the rows the rule keeps, each value a float, int or bool."""
    md = md or read_model_description(str(filename))
    de = md.defaultExperiment
    start, stop, step = float(de.startTime), float(de.stopTime), float(de.stepSize)
    names = [v.name for v in outputs(md)]
    result = simulate_fmu(str(filename), fmi_type="CoSimulation", start_time=start, stop_time=stop,
                          output_interval=step, output=names, model_description=md)
    every = max(1, round((stop - start) / step / ROWS_TARGET))
    last = len(result) - 1
    keep = [i for i in range(len(result)) if i % every == 0 or i == last]
    header = ["time", *names]
    rows = [[result[n][i].item() for n in header] for i in keep]
    return header, rows


def text(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))


def write(path: pathlib.Path, header: list[str], rows: list[list]):
    with path.open("w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for row in rows:
            w.writerow([text(x) for x in row])


def read(path: pathlib.Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="") as f:
        lines = list(csv.reader(f))
    return lines[0], lines[1:]


# The comparison. The reference is written by the same binary, so on the
# machine that wrote it the run is bit-identical. Across x86-64 machines the
# Rust code is the same instructions (baseline x86-64, no FMA contraction), but
# exp, sin, pow, atan2 and the like come from the system's libm, and glibc
# picks an FMA/AVX2 variant of them by CPU at load time, and its versions
# differ: a last-bit difference there, carried through up to 5000 integrator
# steps of a damped model, stays many orders of magnitude below 1e-9. So a
# Real is compared with a relative tolerance of 1e-9 and an absolute one of
# 1e-12 times the column's largest magnitude (at least 1), which leaves
# room for that and still shows any change of the model's behaviour; an
# Integer or a Boolean (a gear, a flag) must be equal.
RTOL = 1e-9
ATOL = 1e-12


def differences(md, header: list[str], rows: list[list], reference: tuple[list[str], list[list[str]]]) -> list[str]:
    """What differs between a run (simulate's header and rows) and a reference
    read from its file, each as a line naming the row and the column; none if
    they agree within the tolerance."""
    ref_header, ref_rows = reference
    if header != ref_header:
        return [f"columns differ: {header} != reference {ref_header}"]
    if len(rows) != len(ref_rows):
        return [f"{len(rows)} rows != reference {len(ref_rows)}"]
    types = {v.name: v.type for v in md.modelVariables}
    found = []
    for j, name in enumerate(header):
        kind = "Real" if name == "time" else types[name]
        if kind == "Real":
            expected = [float(r[j]) for r in ref_rows]
            scale = max([1.0, *(abs(x) for x in expected)])
            for i, (a, b) in enumerate(zip((row[j] for row in rows), expected)):
                if not (math.isfinite(a) and abs(a - b) <= RTOL * abs(b) + ATOL * scale):
                    found.append(f"row {i} (t = {ref_rows[i][0]}) {name}: {a!r} != reference {b!r}")
        else:
            for i, (a, b) in enumerate(zip((row[j] for row in rows), (r[j] for r in ref_rows))):
                if text(a) != b:
                    found.append(f"row {i} (t = {ref_rows[i][0]}) {name}: {text(a)} != reference {b}")
    return found


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("identifiers", nargs="*", help="only these FMUs (default: every block in dist/)")
    parser.add_argument("--dist", type=pathlib.Path, default=DIST)
    args = parser.parse_args(argv)
    paths = block_fmus(args.dist)
    if not paths:
        sys.exit(f"no FMU in {args.dist} (run `make fmus`)")
    if args.identifiers:
        known = {p.stem: p for p in paths}
        unknown = [i for i in args.identifiers if i not in known]
        if unknown:
            sys.exit(f"not in {args.dist}: {', '.join(unknown)}")
        paths = [known[i] for i in args.identifiers]
    for path in paths:
        header, rows = simulate(path)
        write(HERE / f"{path.stem}.csv", header, rows)
        print(f"{path.stem}.csv: {len(rows)} rows, {len(header) - 1} outputs")


if __name__ == "__main__":
    main()
