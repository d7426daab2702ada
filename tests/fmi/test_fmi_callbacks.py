"""The logger callbacks every fmpy master here shares (tools/demo/fmi_callbacks.py):
fmpy's native logger proxy keeps one Python callback for the whole process, so
each instance's messages reach its own Log only through the componentEnvironment
key its callbacks carry. With several instances alive at once, each refusing a
bad value, every message is filed in its own instance's log, naming the
variable and the value, through the test harness, the pulsed-power demo's Fmu
(whose own per-instance logger used to hear only the last instance made) and
the system master's components (which used to file by instance name, so two of
one name shared a list); and a Log that nobody keeps leaves the registry."""

import gc
import math

import pytest
from fmpy.fmi1 import FMICallException

from helpers import DIST, require_built, unpack

# tools/demo's modules, on the path through pytest.ini's `pythonpath`.
import fmi_callbacks  # noqa: E402
import pulsed_power_sequence  # noqa: E402
import vehicle_system  # noqa: E402

# (identifier, instance name, a value its input bus.current refuses, how the message writes it)
BAD_INPUTS = [("FilterCapacitor", "link", math.nan, "NaN"), ("Battery", "battery", math.inf, "inf")]


def refusal(value_text: str) -> str:
    return f'fmi2SetReal: variable "bus.current" set to {value_text}'


def needs(identifiers):
    require_built(*identifiers)


def test_two_harness_slaves_each_keep_their_own_refusal(slaves):
    needs([i for i, *_ in BAD_INPUTS])
    made = [(slaves(unpack(DIST / f"{i}.fmu"), name=name), value, text) for i, name, value, text in BAD_INPUTS]
    for s, value, _ in made:
        with pytest.raises(FMICallException):
            s.fmu.setReal([s.u.vr["bus.current"]], [value])
    for (s, _, text), (_, name, _, _) in zip(made, BAD_INPUTS):
        assert refusal(text) in s.log.text(), s.log.messages
        assert {m[0] for m in s.log.messages} == {name}, "only this instance's messages"
    assert made[0][0].log.messages[-1][2] == "logStatusError"


def test_two_demo_fmus_each_keep_their_own_refusal():
    needs([i for i, *_ in BAD_INPUTS])
    made = [(pulsed_power_sequence.Fmu(i, name), value, text) for i, name, value, text in BAD_INPUTS]
    try:
        for fmu, value, _ in made:
            with pytest.raises(FMICallException):
                fmu.set("bus.current", value)
        for (fmu, _, text), (_, name, _, _) in zip(made, BAD_INPUTS):
            assert refusal(text) in fmu.log.text(), fmu.log.messages
            assert {m[0] for m in fmu.log.messages} == {name}
    finally:
        for fmu, _, _ in made:
            fmu.slave.freeInstance()


def test_two_system_components_of_one_name_keep_their_own_logs():
    needs(["Battery"])
    first, second = vehicle_system._Component("battery", "Battery"), vehicle_system._Component("battery", "Battery")
    try:
        for c in (first, second):
            c.slave.setupExperiment(startTime=0.0)
            c.slave.enterInitializationMode()
        with pytest.raises(RuntimeError) as error:
            first.set_start("bus.current", math.nan)
        # The component's name and the FMU's own message, naming the variable and the value.
        assert str(error.value).startswith("battery: setting bus.current = nan failed: ")
        assert refusal("NaN") in str(error.value)
        assert refusal("NaN") in first.log.text() and second.log.messages == []
    finally:
        for c in (first, second):
            c.slave.freeInstance()


def test_a_log_nobody_keeps_leaves_the_registry():
    log = fmi_callbacks.Log()
    callbacks = fmi_callbacks.callbacks_with(log)
    key = callbacks.componentEnvironment
    assert fmi_callbacks._logs[key] is log
    assert fmi_callbacks.callbacks_with(fmi_callbacks.Log()).componentEnvironment != key, "one key per struct"
    del log, callbacks
    gc.collect()
    assert key not in fmi_callbacks._logs
