"""Helpers that drive the FMUs in dist/ through fmpy as the master.

Every FMU is extracted once per test session; `Slave` wraps fmpy's FMU2Slave
with a logger that keeps every message, so tests can check what an FMU said.
"""

from __future__ import annotations

import ctypes
import itertools
import math
import pathlib
import shutil
import tempfile
import weakref
from dataclasses import dataclass, field

from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CoSimulation,
)
from fmpy.logging import addLoggerProxy

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
SYSTEMS = ROOT / "tools" / "systems"


def fmu_paths() -> list[pathlib.Path]:
    """The blocks' FMUs in dist/. A system packaged by `fmu-pack system`
    (dist/<name>.fmu beside tools/systems/<name>.json) is left out: its
    binary is fmpy's FMU container, not our runtime, which is what the
    generic tests (FMU states, the state table, fuzzing) are about;
    tests/test_demo_masters.py tests it."""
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


def unpack(path: pathlib.Path) -> Unpacked:
    if path not in _cache:
        md = read_model_description(str(path))
        directory = extract(str(path), unzipdir=str(pathlib.Path(_tmp) / path.stem))
        u = Unpacked(path, directory, md)
        u.vr = {v.name: v.valueReference for v in md.modelVariables}
        u.var = {v.name: v for v in md.modelVariables}
        _cache[path] = u
    return _cache[path]


class Log:
    """Collects the FMU's logger messages: (instance, status, category, text)."""

    def __init__(self):
        self.messages: list[tuple[str, int, str, str]] = []

    def __call__(self, env, instance, status, category, message):
        text = message.decode("utf-8", "replace") if message else ""
        self.messages.append(
            (instance.decode() if instance else None, status, category.decode() if category else None, text)
        )

    def text(self) -> str:
        return "\n".join(m[3] for m in self.messages)

    def clear(self):
        self.messages.clear()


# fmpy's native logger proxy (it formats the variadic message in C) keeps one
# Python callback for the whole process, the last one registered: so every
# Slave's callbacks go through one dispatcher, and each message is filed in
# the Log whose key the instance hands back as its componentEnvironment.
_logs: "weakref.WeakValueDictionary[int, Log]" = weakref.WeakValueDictionary()
_log_keys = itertools.count(1)


def _dispatch(env, instance, status, category, message):
    log = _logs.get(env or 0)
    if log is not None:
        log(env, instance, status, category, message)


_dispatcher = fmi2CallbackLoggerTYPE(_dispatch)


def callbacks_with(log: Log) -> fmi2CallbackFunctions:
    cb = fmi2CallbackFunctions()
    key = next(_log_keys)
    _logs[key] = log
    cb.componentEnvironment = key
    cb.logger = _dispatcher
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(ctypes.cdll.LoadLibrary(None).calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(ctypes.cdll.LoadLibrary(None).free)
    # fmpy's native proxy formats the variadic message before calling Python.
    addLoggerProxy(ctypes.byref(cb))
    cb._log = log  # keep the Python callable alive with the struct
    return cb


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
