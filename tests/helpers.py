"""Helpers that drive the FMUs in dist/ through fmpy as the master.

Every FMU is extracted once per test session; `Slave` wraps fmpy's FMU2Slave
with a logger that keeps every message, so tests can check what an FMU said.
"""

from __future__ import annotations

import ctypes
import math
import os
import pathlib
import shutil
import tempfile
from dataclasses import dataclass, field

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CoSimulation

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
SYSTEMS = ROOT / "tools" / "systems"
DEMO = ROOT / "tools" / "demo"
# What pytest.ini's `pythonpath` puts on the path, for a Python subprocess
# that imports these helpers (PYTHONPATH, not sys.path edits).
SUBPROCESS_PYTHONPATH = os.pathsep.join(str(p) for p in (ROOT / "tests", DEMO))
VENV_BIN = pathlib.Path(os.environ.get("VIRTUAL_ENV", ROOT / ".venv")) / "bin"

# The logger callbacks are the demo masters' too: one module, imported by one
# name, so one dispatcher for the process (tools/demo/fmi_callbacks.py, on the
# path through pytest.ini's `pythonpath`).
from fmi_callbacks import Log, callbacks_with  # noqa: E402, F401  (the tests import both from here)


def fmu_paths() -> list[pathlib.Path]:
    """The blocks' FMUs in dist/. A system packaged by `fmu-pack system`
    (dist/<name>.fmu beside tools/systems/<name>.json) is left out: its
    binary is fmpy's FMU container, not our runtime, which is what the
    generic tests (FMU states, the state table, fuzzing) are about;
    tests/system/test_demo_masters.py tests it."""
    return sorted(p for p in DIST.glob("*.fmu") if not (SYSTEMS / f"{p.stem}.json").exists())


def every_fmu_path() -> list[pathlib.Path]:
    """Every FMU in dist/, the blocks' and the systems' (what the wheel and
    the docs site ship)."""
    return sorted(DIST.glob("*.fmu"))


@dataclass
class Unpacked:
    """An extracted FMU and its model description."""

    path: pathlib.Path
    directory: str
    md: object
    vr: dict = field(default_factory=dict)
    var: dict = field(default_factory=dict)

    @property
    def identifier(self) -> str:
        return self.md.coSimulation.modelIdentifier

    def variables(self, causality: str, type_: str = "Real"):
        return [v for v in self.md.modelVariables if v.causality == causality and v.type == type_]


_cache: dict[pathlib.Path, Unpacked] = {}
_tmp = tempfile.mkdtemp(prefix="impact-fmu-tests-")


def require_built(*files: str):
    """Fails the test unless every file is in dist/ (an identifier stands for
    <identifier>.fmu): a missing FMU is a failure that says to build it,
    never a skip."""
    missing = [f for f in files if not (DIST / (f if "." in f else f"{f}.fmu")).exists()]
    if missing:
        pytest.fail(f"not built in {DIST}: {', '.join(missing)} (run `make fmus`)", pytrace=False)


def unpack(path: pathlib.Path) -> Unpacked:
    if not path.exists():
        pytest.fail(f"{path} is not built (run `make fmus`)", pytrace=False)
    if path not in _cache:
        md = read_model_description(str(path))
        directory = extract(str(path), unzipdir=str(pathlib.Path(_tmp) / path.stem))
        u = Unpacked(path, directory, md)
        u.vr = {v.name: v.valueReference for v in md.modelVariables}
        u.var = {v.name: v for v in md.modelVariables}
        _cache[path] = u
    return _cache[path]


def fmu_named(identifier: str) -> Unpacked:
    """dist/<identifier>.fmu, extracted (once per session)."""
    return unpack(DIST / f"{identifier}.fmu")


def start(u: Unpacked, name: str):
    """A variable's start value from the model description: an int for an
    Integer, a float otherwise."""
    v = u.var[name]
    return int(v.start) if v.type == "Integer" else float(v.start)


class Slave:
    """One instance of an FMU, with its own logger."""

    def __init__(self, u: Unpacked, name: str = "instance", guid: str | None = None, instantiate: bool = True):
        self.u = u
        self.log = Log()
        self.callbacks = callbacks_with(self.log)
        self.fmu = FMU2Slave(
            guid=guid or u.md.guid,
            unzipDirectory=u.directory,
            modelIdentifier=u.identifier,
            instanceName=name,
        )
        self.time = 0.0
        if instantiate:
            self.fmu.instantiate(callbacks=self.callbacks)

    def raw_instantiate(self, kind=fmi2CoSimulation, guid=None, resources=None):
        """Calls fmi2Instantiate directly and returns the component (None if refused)."""
        location = resources if resources is not None else pathlib.Path(self.u.directory, "resources").as_uri()
        return self.fmu.fmi2Instantiate(
            b"raw",
            kind,
            (guid or self.u.md.guid).encode(),
            location.encode() if isinstance(location, str) else location,
            ctypes.byref(self.callbacks),
            0,
            0,
        )

    def initialize(self, start_values: dict | None = None, start_time: float = 0.0, stop_time=None):
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        if start_values:
            self.set(start_values)
        self.fmu.exitInitializationMode()
        self.time = start_time
        return self

    def set(self, values: dict):
        for name, value in values.items():
            v = self.u.var[name]
            vr = [v.valueReference]
            if v.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger(vr, [int(value)])
            elif v.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            else:
                self.fmu.setString(vr, [str(value)])

    def get(self, name: str):
        v = self.u.var[name]
        vr = [v.valueReference]
        if v.type == "Real":
            return self.fmu.getReal(vr)[0]
        if v.type == "Integer":
            return self.fmu.getInteger(vr)[0]
        if v.type == "Boolean":
            return self.fmu.getBoolean(vr)[0]
        return self.fmu.getString(vr)[0].decode()

    def outputs(self) -> list[float]:
        """Every Real output, in value-reference order."""
        vrs = [v.valueReference for v in self.u.variables("output")]
        return list(self.fmu.getReal(vrs)) if vrs else []

    def step(self, h: float, n: int = 1):
        for _ in range(n):
            self.fmu.doStep(self.time, h)
            self.time += h
        return self

    def free(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()


def default_step(u: Unpacked) -> float:
    de = u.md.defaultExperiment
    return float(de.stepSize) if de and de.stepSize else 1e-2


def drive_inputs(unpacked) -> dict:
    """Non-trivial inputs: every Real input at the middle of its range (or 1),
    every Boolean input true."""
    values = {}
    for v in unpacked.md.modelVariables:
        if v.causality != "input":
            continue
        if v.type == "Real":
            lo = float(v.min) if v.min is not None else None
            hi = float(v.max) if v.max is not None else None
            values[v.name] = 0.5 * (lo + hi) if lo is not None and hi is not None else 1.0
        elif v.type == "Boolean":
            values[v.name] = True
    return values


def finite(values) -> bool:
    return all(math.isfinite(x) for x in values)


def cleanup():
    shutil.rmtree(_tmp, ignore_errors=True)


def interp(xs, ys, x):
    """Clamped linear interpolation, written independently of the Rust one
    (the tests read the shipped tables with it)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = max(k for k in range(len(xs) - 1) if xs[k] <= x)
    w = (x - xs[i]) / (xs[i + 1] - xs[i])
    return (1 - w) * ys[i] + w * ys[i + 1]


# --------------------------------------------------------------------- other masters


def fmutool():
    exe = shutil.which("fmutool", path=str(VENV_BIN)) or shutil.which("fmutool")
    if not exe:
        pytest.skip("fmu-manipulation-toolbox is not installed (tests/requirements.txt)")
    return exe


def ecospy():
    try:
        import ecospy  # noqa: F401  (loads libecosc.so, which needs libtbb.so.12)
    except ImportError as e:
        pytest.skip(f"ecospy is not importable: {e}")
    except OSError as e:
        pytest.fail(f"ecospy is installed but cannot load its engine ({e}); install Debian's libtbb12")
    import ecospy as module

    return module


# --------------------------------------------------------------------- machine chains
# A machine controller's commands through ControlledConverter into its
# machine (PmsmDq or InductionDq), wired as a master wires them: one FMU
# instance each, values passed by name in causal order. Shared by the PM and
# induction machine tests.


class Chain:
    def __init__(self, controller, converter, machine):
        self.c, self.k, self.m = controller, converter, machine

    def run(self, speed, bus_voltage=600.0, step=None, **command):
        """One communication point: the command in, every block evaluated in
        causal order (and, with `step`, each block stepped after its inputs)."""
        def advance(s):
            if step:
                s.step(step)

        self.c.set({"shaft.speed": speed, **command})
        if "bus.voltage" in self.c.u.var:
            self.c.set({"bus.voltage": bus_voltage})
        advance(self.c)
        self.k.set({"vqs.command": self.c.get("vqs.command"), "vds.command": self.c.get("vds.command"),
                    "bus.voltage": bus_voltage})
        machine_inputs = {"vqs": self.k.get("vqs"), "vds": self.k.get("vds"), "shaft.speed": speed}
        # The induction machine takes the frame's frequency from its controller; the PM machine computes it.
        if self.m.u.var["omegaE"].causality == "input":
            machine_inputs["omegaE"] = self.c.get("omegaE")
        self.m.set(machine_inputs)
        advance(self.m)
        self.k.set({"iqs": self.m.get("iqs"), "ids": self.m.get("ids")})
        advance(self.k)
        return self

    def stator_current(self):
        return math.hypot(self.m.get("iqs"), self.m.get("ids"))


def chains(fmus, machine):
    """The body of a `chain` fixture: yields a factory of fresh chains
    (controller -> ControlledConverter -> `machine`) and frees them after."""
    slaves = []

    def make(controller, **start_values):
        c = Slave(fmus[controller], "controller").initialize(start_values)
        k = Slave(fmus["ControlledConverter"], "converter").initialize()
        m = Slave(fmus[machine], "machine").initialize()
        slaves.extend([c, k, m])
        return Chain(c, k, m)

    yield make
    for s in slaves:
        s.free()


def bilinear(table, x, y):
    """Clamped bilinear interpolation of a JSON map {x, y, z}, written
    independently of the Rust one (the engine and the efficiency maps)."""
    xs, ys, z = table["x"], table["y"], table["z"]
    x = min(max(x, xs[0]), xs[-1])
    y = min(max(y, ys[0]), ys[-1])
    i = max(k for k in range(len(xs) - 1) if xs[k] <= x)
    j = max(k for k in range(len(ys) - 1) if ys[k] <= y)
    wx = (x - xs[i]) / (xs[i + 1] - xs[i])
    wy = (y - ys[j]) / (ys[j + 1] - ys[j])
    return ((1 - wx) * ((1 - wy) * z[i][j] + wy * z[i][j + 1])
            + wx * ((1 - wy) * z[i + 1][j] + wy * z[i + 1][j + 1]))
