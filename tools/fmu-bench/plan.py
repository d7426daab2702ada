"""Writes the benchmark plan of every FMU given: one tab-separated line each
(the format is described in tools/fmu-bench/src/plan.rs), read from the
FMU's own modelDescription.xml as a master would, after extracting the FMU
into a folder of its own.

Every Real input is driven at the midpoint of its declared [min, max], or at
1.0 when a bound is missing (the rule of tests/fmi/test_fmi_conformance.py); the
experiment is the FMU's DefaultExperiment.

usage: plan.py --unzip DIR --out PLAN FMU...
"""

from __future__ import annotations

import argparse
import pathlib
import sys

from fmpy import extract, read_model_description


def input_value(v) -> float:
    lo, hi = v.min, v.max
    if lo is not None and hi is not None:
        return 0.5 * (float(lo) + float(hi))
    return 1.0


def listed(items) -> str:
    return ",".join(items) if items else "-"


def plan_line(fmu: pathlib.Path, unzip_root: pathlib.Path) -> str:
    md = read_model_description(str(fmu))
    identifier = md.coSimulation.modelIdentifier
    directory = pathlib.Path(extract(str(fmu), unzipdir=str(unzip_root / fmu.stem)))
    so = directory / "binaries" / "linux64" / f"{identifier}.so"
    de = md.defaultExperiment
    start = float(de.startTime) if de and de.startTime is not None else 0.0
    stop = float(de.stopTime) if de and de.stopTime is not None else start + 1.0
    step = float(de.stepSize) if de and de.stepSize is not None else 1e-2
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    fields = [
        identifier,
        str(so),
        str(directory),
        md.guid,
        repr(start),
        repr(stop),
        repr(step),
        listed([str(v.valueReference) for v in inputs]),
        listed([repr(input_value(v)) for v in inputs]),
        listed([str(v.valueReference) for v in outputs]),
    ]
    if any("\t" in f or "\n" in f for f in fields):
        raise SystemExit(f"plan.py: {fmu}: a path or name holds a tab or newline")
    return "\t".join(fields)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--unzip", required=True, type=pathlib.Path)
    parser.add_argument("--out", required=True, type=pathlib.Path)
    parser.add_argument("fmus", nargs="*", type=pathlib.Path)
    args = parser.parse_args()
    lines = [plan_line(f, args.unzip) for f in sorted(args.fmus)]
    args.out.write_text("".join(line + "\n" for line in lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
