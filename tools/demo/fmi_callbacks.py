"""The fmi2CallbackFunctions that every fmpy-driven instance here is given:
one Log per instance, each message filed in its own instance's Log.

Why a dispatcher: fmpy's native logger proxy (fmpy.logging.addLoggerProxy;
it formats the variadic message in C, which ctypes cannot pass to Python)
keeps ONE Python callback for the whole process, the last one registered:
with a logger per instance, every instance's messages would reach only the
last instance's logger. So every struct made here carries the same
dispatcher, and a key of its own as its componentEnvironment, which the FMU
passes back as the first argument of every logger call (FMI 2.0 standard,
section 2.1.5, fmi2CallbackFunctions); the dispatcher files the message in
the Log registered under that key. The dispatcher lives as long as the
module, so the proxy never calls a freed callback. Whoever registers another
logger with the proxy (fmpy's simulate_fmu, or FMU2Slave.instantiate without
callbacks) takes every instance's messages until the next callbacks_with.

The registry holds the Logs weakly: a Log kept by nobody but the registry
goes away with its owner, and a late message for it is dropped rather than
kept for ever. The struct itself keeps its Log alive, so a caller keeps the
struct for as long as the instance lives (the FMU may keep the pointer).

tests/helpers.py, tools/demo/vehicle_system.py and
tools/demo/pulsed_power_sequence.py import this module by the one name
`fmi_callbacks` (tools/demo on the path; for the tests, pytest.ini's pythonpath): one copy in the process, one
registry, one dispatcher.
"""

from __future__ import annotations

import ctypes
import itertools
import weakref

from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy


def _decoded(text: bytes | None) -> str | None:
    return text.decode("utf-8", "replace") if text else None


class Log:
    """One instance's logger messages: (instance, status, category, text),
    status the fmi2Status the FMU logged with (OK 0, Warning 1, Discard 2,
    Error 3, Fatal 4)."""

    def __init__(self):
        self.messages: list[tuple[str | None, int, str | None, str]] = []

    def __call__(self, env, instance, status, category, message):
        self.messages.append((_decoded(instance), status, _decoded(category), _decoded(message) or ""))

    def text(self) -> str:
        return "\n".join(m[3] for m in self.messages)

    def recent(self, count: int = 5) -> str:
        """The last `count` messages' texts, for an exception's message."""
        return "; ".join(m[3] for m in self.messages[-count:])

    def clear(self):
        self.messages.clear()


_logs: "weakref.WeakValueDictionary[int, Log]" = weakref.WeakValueDictionary()
_keys = itertools.count(1)  # 0 stays free: a NULL componentEnvironment arrives as None


def _dispatch(env, instance, status, category, message):
    log = _logs.get(env or 0)
    if log is not None:
        log(env, instance, status, category, message)


_dispatcher = fmi2CallbackLoggerTYPE(_dispatch)
_libc = ctypes.CDLL(None)
_calloc = fmi2CallbackAllocateMemoryTYPE(_libc.calloc)
_free = fmi2CallbackFreeMemoryTYPE(_libc.free)


def callbacks_with(log: Log) -> fmi2CallbackFunctions:
    """A callbacks struct whose messages go to `log` (libc's calloc and free
    for the FMU's memory)."""
    callbacks = fmi2CallbackFunctions()
    key = next(_keys)
    _logs[key] = log
    callbacks.componentEnvironment = key
    callbacks.logger = _dispatcher
    callbacks.allocateMemory = _calloc
    callbacks.freeMemory = _free
    # Puts fmpy's native formatting proxy in the struct's logger slot; it calls _dispatcher.
    addLoggerProxy(ctypes.byref(callbacks))
    callbacks._log = log  # the struct keeps its Log alive (the registry holds it weakly)
    return callbacks
