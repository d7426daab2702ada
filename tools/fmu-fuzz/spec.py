#!/usr/bin/env python3
"""Unpacks FMUs and writes, for each, the plain-text spec file that the C
driver `fmufuzz` reads (it has no XML parser of its own), then groups the
FMUs by library: FMUs whose binaries are byte-identical copies of one cdylib
belong to one library and are fuzzed through one dlopen.

    spec.py OUT_DIR FMU...      -> OUT_DIR/<Identifier>.spec, OUT_DIR/libraries.txt

libraries.txt has one line per library: `<name> <spec> <spec> ...`. The name
comes from `fmu-pack list` when that answers (GUID -> library), else from
the first identifier of the group.

Spec format (one record per line, fields separated by one space, the
variable name last so nothing needs quoting):

    fmu <identifier>
    guid <guid>
    so <absolute path of binaries/linux64/<identifier>.so>
    resdir <absolute path of resources/>
    resources <file: URI of resources/>
    step <default step size>
    stop <default stop time>
    var <vr> <R|I|B|S> <causality> <variability> <min|-> <max|-> <start> <name>

causality: p parameter, c calculatedParameter, i input, o output, l local,
x independent; variability: k constant, f fixed, t tunable, d discrete,
c continuous. A Real start is written with repr() (exact round trip), a
String start as hex of its UTF-8 bytes ('-' when empty).
"""

from __future__ import annotations

import hashlib
import pathlib
import subprocess
import sys
import zipfile

CAUSALITY = {
    "parameter": "p",
    "calculatedParameter": "c",
    "input": "i",
    "output": "o",
    "local": "l",
    "independent": "x",
}
VARIABILITY = {"constant": "k", "fixed": "f", "tunable": "t", "discrete": "d", "continuous": "c"}
TYPE = {"Real": "R", "Integer": "I", "Boolean": "B", "String": "S"}
ROOT = pathlib.Path(__file__).resolve().parents[2]


def default_variability(causality: str, type_: str) -> str:
    """FMI 2.0 section 2.2.7: the default variability is continuous for Reals;
    the runtime makes parameters fixed unless declared tunable."""
    if causality in ("parameter", "calculatedParameter"):
        return "fixed"
    return "continuous" if type_ == "Real" else "discrete"


def number(x) -> str:
    return "-" if x is None else repr(float(x))


def start_text(v) -> str:
    if v.type == "String":
        s = (v.start or "").encode()
        return s.hex() if s else "-"
    if v.type == "Boolean":
        return "1" if str(v.start).lower() in ("true", "1") else "0"
    if v.type == "Integer":
        return str(int(v.start)) if v.start is not None else "0"
    return repr(float(v.start)) if v.start is not None else "nan"


def write_spec(fmu: pathlib.Path, out: pathlib.Path) -> tuple[str, str, str, pathlib.Path]:
    from fmpy import extract, read_model_description

    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    unzip = out / "unpacked" / ident
    if unzip.exists():
        import shutil

        shutil.rmtree(unzip)
    extract(str(fmu), unzipdir=str(unzip))
    so = (unzip / "binaries" / "linux64" / f"{ident}.so").resolve()
    resdir = (unzip / "resources").resolve()
    resdir.mkdir(exist_ok=True)
    de = md.defaultExperiment
    step = float(de.stepSize) if de and de.stepSize else 1e-2
    stop = float(de.stopTime) if de and de.stopTime else 1.0
    lines = [
        f"fmu {ident}",
        f"guid {md.guid}",
        f"so {so}",
        f"resdir {resdir}",
        f"resources {resdir.as_uri()}",
        f"step {step!r}",
        f"stop {stop!r}",
        # Model Exchange: whether the FMU offers it, the lengths of its state
        # and event indicator vectors (FMI 2.0 section 3.1: nx is the number
        # of ModelStructure/Derivatives, ni numberOfEventIndicators).
        f"me {int(md.modelExchange is not None)}",
        f"nx {len(md.derivatives)}",
        f"ni {md.numberOfEventIndicators or 0}",
    ]
    for v in md.modelVariables:
        variability = v.variability or default_variability(v.causality, v.type)
        lo = getattr(v, "min", None) if v.type in ("Real", "Integer") else None
        hi = getattr(v, "max", None) if v.type in ("Real", "Integer") else None
        lines.append(
            f"var {v.valueReference} {TYPE[v.type]} {CAUSALITY[v.causality]} {VARIABILITY[variability]} "
            f"{number(lo)} {number(hi)} {start_text(v)} {v.name}"
        )
    spec = out / f"{ident}.spec"
    spec.write_text("\n".join(lines) + "\n")
    digest = hashlib.sha256(so.read_bytes()).hexdigest()
    return ident, md.guid, digest, spec


def library_names() -> dict[str, str]:
    """GUID -> library, from the packaging tool's own table (best effort)."""
    try:
        out = subprocess.run(
            ["cargo", "run", "--quiet", "--release", "-p", "fmu-pack", "--", "list"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=600,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return {}
    names = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 3 and parts[2].startswith("{"):
            names[parts[2]] = parts[1]
    return names


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = pathlib.Path(argv[0]).resolve()
    out.mkdir(parents=True, exist_ok=True)
    groups: dict[str, list[tuple[str, str, pathlib.Path]]] = {}
    for path in sorted(argv[1:]):
        fmu = pathlib.Path(path)
        if not zipfile.is_zipfile(fmu):
            print(f"spec.py: {fmu} is not an FMU archive", file=sys.stderr)
            return 1
        ident, guid, digest, spec = write_spec(fmu, out)
        groups.setdefault(digest, []).append((ident, guid, spec))
    names = library_names()
    with open(out / "libraries.txt", "w") as f:
        for members in sorted(groups.values(), key=lambda m: m[0][0]):
            label = names.get(members[0][1]) or f"lib-{members[0][0]}"
            f.write(label + " " + " ".join(str(s) for _, _, s in members) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
