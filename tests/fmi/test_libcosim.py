"""Every FMU also runs under libcosim (libcosimpy from PyPI), a second FMI
master with its own FMU loader, and agrees with fmpy step for step."""

import math

import pytest

from helpers import Slave, default_step, drive_inputs

libcosim = pytest.importorskip("libcosimpy.CosimExecution")
from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

STEPS = 50
# Same FMU, same inputs, same step: the arithmetic is identical; only the
# communication time differs in its last bits (libcosim counts integer ns).
RELATIVE_TOLERANCE = 1e-12


def run_libcosim(unpacked, inputs: dict, h: float, steps: int):
    execution = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))
    slave = CosimLocalSlave(fmu_path=str(unpacked.path), instance_name="slave")
    index = execution.add_local_slave(local_slave=slave)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    for name, value in inputs.items():
        v = unpacked.var[name]
        if v.type == "Real":
            execution.real_initial_value(index, v.valueReference, float(value))
        elif v.type == "Boolean":
            execution.boolean_initial_value(index, v.valueReference, bool(value))
    assert execution.step(step_count=steps)
    vrs = [v.valueReference for v in unpacked.variables("output")]
    return observer.last_real_values(slave_index=index, variable_references=vrs)


def run_fmpy(unpacked, inputs: dict, h: float, steps: int):
    s = Slave(unpacked).initialize(start_values=inputs)
    s.step(h, steps)
    out = s.outputs()
    s.free()
    return out


def test_runs_under_libcosim_and_agrees_with_fmpy(unpacked):
    h = default_step(unpacked)
    inputs = drive_inputs(unpacked)
    cosim = run_libcosim(unpacked, inputs, h, STEPS)
    reference = run_fmpy(unpacked, inputs, h, STEPS)
    assert len(cosim) == len(reference)
    for name, a, b in zip([v.name for v in unpacked.variables("output")], cosim, reference):
        assert math.isfinite(a), name
        assert a == pytest.approx(b, rel=RELATIVE_TOLERANCE, abs=1e-12), name
