"""FMI 2.0 behaviour that every FMU in dist/ must show, driven through fmpy."""

import ctypes
import math

import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated
from fmpy.validation import validate_fmu

from helpers import DIST, Slave, default_step, drive_inputs, finite, fmu_paths


def test_dist_holds_the_engine_fmus():
    names = {p.stem for p in fmu_paths()}
    assert {"EngineSpeedIn", "EngineSpeedOut"} <= names, f"dist/ holds {sorted(names)}"


def test_passes_fmpy_validation(fmu):
    assert validate_fmu(str(fmu)) == []


def test_zip_layout_names_the_binary_after_the_identifier(unpacked):
    import zipfile

    names = zipfile.ZipFile(unpacked.path).namelist()
    ident = unpacked.identifier
    assert ident == unpacked.path.stem == unpacked.md.modelName
    assert f"binaries/linux64/{ident}.so" in names
    assert "modelDescription.xml" in names
    assert "documentation/index.html" in names
    assert any(n.startswith("resources/") for n in names)


def test_simulates_out_of_the_box_with_finite_outputs(unpacked):
    result = simulate_fmu(str(unpacked.path), fmi_type="CoSimulation")
    outputs = [v.name for v in unpacked.variables("output")]
    for name in outputs:
        assert finite(result[name]), name


def test_types_platform_and_version(unpacked):
    s = Slave(unpacked, instantiate=False)
    assert s.fmu.getTypesPlatform() == "default"
    assert s.fmu.getVersion() == "2.0"


def test_a_wrong_guid_is_refused_with_a_message(unpacked):
    s = Slave(unpacked, instantiate=False)
    assert s.raw_instantiate(guid="{00000000-0000-0000-0000-000000000000}") is None
    assert "GUID {00000000-0000-0000-0000-000000000000} matches no block" in s.log.text()
    assert all(m[0] == "raw" for m in s.log.messages), "messages carry the instance name"


def test_an_unknown_fmu_type_is_refused_with_a_message(unpacked):
    s = Slave(unpacked, instantiate=False)
    assert s.raw_instantiate(kind=7) is None
    assert "fmuType 7 requested; this FMU implements fmi2ModelExchange (0) and fmi2CoSimulation (1)" in s.log.text()


def test_a_missing_resource_location_is_refused(unpacked):
    s = Slave(unpacked, instantiate=False)
    assert s.raw_instantiate(resources="file:///no/such/resources") is None
    assert 'fmuResourceLocation "file:///no/such/resources" cannot be read' in s.log.text()
    s.log.clear()
    assert s.raw_instantiate(resources=ctypes.c_char_p(None)) is None
    assert 'argument "fmuResourceLocation" is NULL' in s.log.text()


def test_a_call_out_of_order_is_an_error_then_only_reset_helps(unpacked):
    s = Slave(unpacked)
    with pytest.raises(FMICallException, match="status 3"):
        s.fmu.doStep(0.0, 0.1)
    assert "fmi2DoStep: illegal call in state Instantiated" in s.log.text()
    # In the error state a setter is refused too ...
    some_input = unpacked.variables("input")[0]
    with pytest.raises(FMICallException):
        s.fmu.setReal([some_input.valueReference], [0.5])
    assert "fmi2SetReal: illegal call in state Error" in s.log.text()
    # ... and reset brings the instance back to a usable one.
    s.fmu.reset()
    s.initialize().step(default_step(unpacked), 3)
    assert finite(s.outputs())
    s.free()


def test_unknown_value_reference_is_an_error_naming_it(unpacked):
    s = Slave(unpacked).initialize()
    with pytest.raises(FMICallException):
        s.fmu.getReal([999999])
    assert "fmi2GetReal: unknown value reference 999999" in s.log.text()
    s.free()


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_inputs_are_refused_naming_the_variable(unpacked, bad):
    s = Slave(unpacked).initialize()
    v = unpacked.variables("input")[0]
    before = s.fmu.getReal([v.valueReference])[0]
    with pytest.raises(FMICallException):
        s.fmu.setReal([v.valueReference], [bad])
    assert f'fmi2SetReal: variable "{v.name}" set to {"NaN" if math.isnan(bad) else bad}' in s.log.text()
    assert s.fmu.getReal([v.valueReference])[0] == before, "a refused set changed the value"
    s.free()


def test_bad_step_sizes_and_communication_points_are_errors(unpacked):
    h = default_step(unpacked)
    for t, step, text in [
        (0.0, 0.0, "communicationStepSize 0 is not > 0"),
        (0.0, -h, "is not > 0"),
        (5.0, h, "currentCommunicationPoint 5 is not the end of the previous step 0"),
    ]:
        s = Slave(unpacked).initialize()
        with pytest.raises(FMICallException):
            s.fmu.doStep(t, step)
        assert text in s.log.text(), s.log.text()
        s.free()


def test_a_step_past_the_stop_time_is_an_error(unpacked):
    s = Slave(unpacked).initialize(stop_time=1.0)
    with pytest.raises(FMICallException):
        s.fmu.doStep(0.0, 2.0)
    assert "passes the stop time 1" in s.log.text()
    s.free()


def test_fixed_parameters_cannot_be_set_after_initialization(unpacked):
    fixed = [v for v in unpacked.variables("parameter") if v.variability == "fixed"]
    if not fixed:
        pytest.skip("no fixed Real parameter")
    s = Slave(unpacked).initialize()
    with pytest.raises(FMICallException):
        s.fmu.setReal([fixed[0].valueReference], [float(fixed[0].start)])
    assert f'variable "{fixed[0].name}" (parameter) cannot be set in state StepComplete' in s.log.text()
    s.free()


def test_unsupported_functions_say_why(unpacked):
    s = Slave(unpacked).initialize()
    status = s.fmu.dll.fmi2CancelStep(s.fmu.component)
    assert status == 3
    assert "fmi2CancelStep: not supported" in s.log.text()
    s.free()


def test_status_queries_answer_as_the_standard_says(unpacked):
    h = default_step(unpacked)
    s = Slave(unpacked).initialize().step(h, 4)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(4 * h, abs=1e-12)
    assert s.fmu.getBooleanStatus(fmi2Terminated) == 0
    s.free()


def run_outputs(s: Slave, h: float, n: int) -> list[list[float]]:
    rows = []
    for _ in range(n):
        s.step(h)
        rows.append(s.outputs())
    return rows


def test_get_and_set_fmu_state_reproduce_outputs_exactly(unpacked):
    h = default_step(unpacked)
    s = Slave(unpacked).initialize()
    s.set(drive_inputs(unpacked))
    s.step(h, 5)
    state = s.fmu.getFMUstate()
    t_saved = s.time
    first = run_outputs(s, h, 10)
    s.fmu.setFMUstate(state)
    s.time = t_saved
    again = run_outputs(s, h, 10)
    assert first == again
    s.fmu.freeFMUstate(state)
    s.free()


def test_a_serialized_state_restores_in_a_fresh_instance(unpacked):
    h = default_step(unpacked)
    s = Slave(unpacked, name="a").initialize()
    s.set(drive_inputs(unpacked))
    s.step(h, 5)
    state = s.fmu.getFMUstate()
    blob = bytes(s.fmu.serializeFMUstate(state))
    s.fmu.freeFMUstate(state)
    t_saved = s.time
    first = run_outputs(s, h, 10)
    s.free()

    fresh = Slave(unpacked, name="b")
    restored = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(restored)
    fresh.fmu.freeFMUstate(restored)
    fresh.time = t_saved
    assert run_outputs(fresh, h, 10) == first
    fresh.free()


def test_a_corrupt_serialized_state_is_refused(unpacked):
    s = Slave(unpacked).initialize()
    with pytest.raises(FMICallException):
        s.fmu.deSerializeFMUstate(b"not a state at all")
    assert "not a serialized IMPACT-FMU state" in s.log.text()
    s.free()


def test_reset_reproduces_the_first_run(unpacked):
    h = default_step(unpacked)
    s = Slave(unpacked).initialize()
    s.set(drive_inputs(unpacked))
    first = run_outputs(s, h, 10)
    s.fmu.reset()
    s.initialize()
    s.set(drive_inputs(unpacked))
    assert run_outputs(s, h, 10) == first
    s.free()


def test_two_interleaved_instances_equal_a_lone_one(unpacked):
    h = default_step(unpacked)
    lone = Slave(unpacked, name="lone").initialize()
    lone.set(drive_inputs(unpacked))
    expected = run_outputs(lone, h, 10)
    lone.free()

    a = Slave(unpacked, name="a").initialize()
    b = Slave(unpacked, name="b").initialize()
    a.set(drive_inputs(unpacked))
    rows_a, rows_b = [], []
    for _ in range(10):
        a.step(h)
        b.step(h)
        rows_a.append(a.outputs())
        rows_b.append(b.outputs())
    assert rows_a == expected
    a.free()
    b.free()


def test_the_documentation_names_every_variable(unpacked):
    html = (DIST.parent / "dist").joinpath(unpacked.path.name)
    import zipfile

    doc = zipfile.ZipFile(html).read("documentation/index.html").decode()
    for v in unpacked.md.modelVariables:
        assert v.name in doc, v.name


def test_debug_logging_categories_are_honoured(unpacked):
    s = Slave(unpacked).initialize()
    # An unknown category is a warning that names it and the known ones.
    names = (ctypes.c_char_p * 1)(b"noSuchCategory")
    assert s.fmu.fmi2SetDebugLogging(s.fmu.component, 1, 1, names) == 1  # fmi2Warning
    assert 'unknown log category "noSuchCategory"' in s.log.text()
    assert "logStatusError" in s.log.text()
    # Switched off, an error is still returned but no longer logged ...
    s.fmu.setDebugLogging(False, ["logStatusError"])
    s.log.clear()
    with pytest.raises(FMICallException):
        s.fmu.getReal([999999])
    assert s.log.messages == []
    s.free()


def test_error_messages_carry_instance_name_and_category(unpacked):
    s = Slave(unpacked, name="engine #7").initialize()
    with pytest.raises(FMICallException):
        s.fmu.doStep(0.0, -1.0)
    instance, status, category, text = s.log.messages[-1]
    assert (instance, status, category) == ("engine #7", 3, "logStatusError")
    assert text.startswith("fmi2DoStep: ")
    s.free()
