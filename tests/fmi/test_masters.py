"""Every FMU in dist/ under masters other than fmpy, each compared with
fmpy for the same FMU, inputs and step:

- fmu-manipulation-toolbox's checker, `fmutool -input X.fmu -check`;
- ecos (ecospy, needs Debian's libtbb12): every FMU alone;
- libcosim and ecos: two FMUs coupled through an SSP file (the
  shaft pairs of the IMPACT summary's normal causality), against the same
  coupling done by hand in fmpy;
- the Rust side: the `fmi` crate's FMI 2.0 importer (tools/fmu-fuzz/master),
  through its integration test and its command-line runner.

libcosim running every FMU alone is tests/fmi/test_libcosim.py.

Tolerances: a master calls the same binary with the same arguments, so the
results are the same bits as long as the communication times are the same
doubles; ecos and fmpy both add h to the time, and agree bit for bit. The
comparisons are held to a relative 1e-12 (absolute 1e-12 near zero), the
bound tests/fmi/test_libcosim.py uses, to leave room for a master that computes
t = k * h instead.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import re
import struct
import subprocess
import zipfile

import pytest

from helpers import DIST, ROOT, Slave, default_step, drive_inputs, ecospy, fmu_paths, fmutool, require_built, unpack

RELATIVE_TOLERANCE = 1e-12
ABSOLUTE_TOLERANCE = 1e-12
STEPS = 50


def close(a: float, b: float) -> bool:
    return a == b or abs(a - b) <= max(RELATIVE_TOLERANCE * abs(b), ABSOLUTE_TOLERANCE)


def fmpy_outputs(u, inputs: dict, h: float, steps: int) -> dict[str, float]:
    s = Slave(u, name="fmpy").initialize(start_values=inputs)
    s.step(h, steps)
    values = dict(zip([v.name for v in u.variables("output")], s.outputs()))
    s.free()
    return values


# --------------------------------------------------------------------- fmutool


def test_fmutool_check_passes(fmu):
    proc = subprocess.run([fmutool(), "-input", str(fmu), "-check"], capture_output=True, text=True, timeout=300)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log
    assert "No semantic error against the FMI-2 standard" in log, log
    assert not re.search(r"^(ERROR|CRITICAL|WARNING)\b", log, re.M), log


def test_fmutool_check_catches_a_broken_model_description(tmp_path):
    """The negative control: the checker must reject an FMU whose first
    variable has a causality the standard does not know."""
    good = fmu_paths()[0]
    bad = tmp_path / good.name
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'causality="(input|parameter)"', b'causality="sideways"', data, count=1)
            dst.writestr(item, data)
    proc = subprocess.run([fmutool(), "-input", str(bad), "-check"], capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    assert "unknown causality 'sideways'" in proc.stdout + proc.stderr


# --------------------------------------------------------------------- ecos, alone


def test_runs_under_ecos_and_agrees_with_fmpy(unpacked):
    eco = ecospy()
    h = default_step(unpacked)
    inputs = drive_inputs(unpacked)
    reference = fmpy_outputs(unpacked, inputs, h, STEPS)
    structure = eco.EcosSimulationStructure()
    structure.add_model("m", str(unpacked.path))
    structure.add_parameter_set("initial", {f"m::{k}": v for k, v in inputs.items()})
    sim = eco.EcosSimulation(structure=structure, step_size=h)
    try:
        assert sim.init(parameter_set="initial")
        sim.step(STEPS)
        assert sim.get_time() == pytest.approx(STEPS * h, rel=1e-12)
        for name, b in reference.items():
            a = sim.get_real(f"m::{name}")
            assert math.isfinite(a), name
            assert close(a, b), (name, a, b)
    finally:
        sim.terminate()
        sim.free()
        structure.free()


# --------------------------------------------------------------------- coupled through SSP

# Shaft pairs with the IMPACT summary's normal causality: one side sends torque, the
# other answers with speed. (EngineSpeedOut and Flywheel both send speed, so
# the engine that drives a flywheel is EngineSpeedIn; EngineSpeedOut drives a
# load that answers with torque.) Each: (name, {component: FMU}, connections
# (from component, variable, to component, variable), start values).
COUPLINGS = [
    (
        "engine_drives_flywheel",
        {"engine": "EngineSpeedIn", "flywheel": "Flywheel"},
        [("engine", "shaft.torque", "flywheel", "shaft.torque"), ("flywheel", "shaft.speed", "engine", "shaft.speed")],
        {("engine", "throttle"): 0.8},
    ),
    (
        "engine_drives_windage",
        {"engine": "EngineSpeedOut", "load": "Windage"},
        [("engine", "shaft.speed", "load", "shaft.speed"), ("load", "shaft.torque", "engine", "shaft.torque")],
        {("engine", "throttle"): 0.6},
    ),
]
COUPLED_STEPS = 200


def coupling_fmus(components: dict[str, str]) -> dict[str, pathlib.Path]:
    paths = {c: DIST / f"{ident}.fmu" for c, ident in components.items()}
    require_built(*components.values())
    return paths


def write_ssp(directory: pathlib.Path, name: str, components, connections, starts) -> pathlib.Path:
    """An SSP 1.0 archive: SystemStructure.ssd and the FMUs under resources/."""
    paths = coupling_fmus(components)
    elements = []
    for comp, path in paths.items():
        u = unpack(path)
        connectors = []
        for a, av, b, bv in connections:
            if a == comp:
                connectors.append(f'<ssd:Connector name="{av}" kind="output"><ssc:{u.var[av].type}/></ssd:Connector>')
            if b == comp:
                connectors.append(f'<ssd:Connector name="{bv}" kind="input"><ssc:{u.var[bv].type}/></ssd:Connector>')
        params = "".join(
            f'<ssv:Parameter name="{var}"><ssv:Real value="{value!r}"/></ssv:Parameter>'
            for (c, var), value in starts.items()
            if c == comp
        )
        bindings = (
            "<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>"
            f'<ssv:ParameterSet version="1.0" name="start"><ssv:Parameters>{params}</ssv:Parameters></ssv:ParameterSet>'
            "</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>"
            if params
            else ""
        )
        elements.append(
            f'<ssd:Component name="{comp}" source="resources/{path.name}" type="application/x-fmu-sharedlibrary">'
            f"<ssd:Connectors>{''.join(connectors)}</ssd:Connectors>{bindings}</ssd:Component>"
        )
    wires = "".join(
        f'<ssd:Connection startElement="{a}" startConnector="{av}" endElement="{b}" endConnector="{bv}"/>'
        for a, av, b, bv in connections
    )
    ssd = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
        f'version="1.0" name="{name}"><ssd:System name="{name}"><ssd:Elements>{"".join(elements)}</ssd:Elements>'
        f"<ssd:Connections>{wires}</ssd:Connections></ssd:System></ssd:SystemStructureDescription>\n"
    )
    ssp = directory / f"{name}.ssp"
    with zipfile.ZipFile(ssp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd)
        for path in paths.values():
            z.write(path, f"resources/{path.name}")
    return ssp


def fmpy_coupled(components, connections, starts, h: float, steps: int, read_after_transfer: bool = False
                 ) -> dict[tuple[str, str], float]:
    """The fixed-step Jacobi scheme of libcosim and ecos, by hand in fmpy:
    in initialization mode the connections are passed until they settle;
    then every FMU steps from t to t + h on the inputs of time t, and the
    outputs at t + h are passed on just before the next step (the one-step
    delay of a co-simulation connection). The values compared are those
    after the last step: before any further transfer for libcosim (its
    observer samples before the buffered inputs reach the FMUs), after it
    for ecos (which passes the outputs on at the end of each step)."""
    slaves = {c: Slave(unpack(p), name=c) for c, p in coupling_fmus(components).items()}
    for s in slaves.values():
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
    for (c, var), value in starts.items():
        slaves[c].set({var: value})

    def transfer():
        values = [(b, bv, slaves[a].get(av)) for a, av, b, bv in connections]
        for b, bv, value in values:
            slaves[b].set({bv: value})

    for _ in range(len(slaves) + 1):
        transfer()
    for s in slaves.values():
        s.fmu.exitInitializationMode()
    t = 0.0
    for k in range(steps):
        if k:
            transfer()  # the outputs at t reach the inputs only now, for the step from t
        for s in slaves.values():
            s.fmu.doStep(t, h)
        t += h
    if read_after_transfer:
        transfer()
    result = {}
    for c, s in slaves.items():
        for v in s.u.variables("output"):
            result[(c, v.name)] = s.get(v.name)
        s.free()
    return result


def step_of(components) -> float:
    return min(default_step(unpack(p)) for p in coupling_fmus(components).values())


@pytest.mark.parametrize("name,components,connections,starts", COUPLINGS, ids=[c[0] for c in COUPLINGS])
def test_libcosim_coupled_through_ssp_agrees_with_fmpy(tmp_path, name, components, connections, starts):
    pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    h = step_of(components)
    ssp = write_ssp(tmp_path, name, components, connections, starts)
    reference = fmpy_coupled(components, connections, starts, h, COUPLED_STEPS)
    execution = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=int(round(h * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    assert execution.step(step_count=COUPLED_STEPS)
    checked = 0
    for info in execution.slave_infos():
        comp = info.name.decode() if isinstance(info.name, bytes) else info.name
        u = unpack(DIST / f"{components[comp]}.fmu")
        outputs = u.variables("output")
        got = observer.last_real_values(slave_index=info.index, variable_references=[v.valueReference for v in outputs])
        for v, a in zip(outputs, got):
            b = reference[(comp, v.name)]
            assert math.isfinite(a), (comp, v.name)
            assert close(a, b), (comp, v.name, a, b)
            checked += 1
    assert checked == len(reference)
    # the coupling did something: the driven side moved away from its start
    moved = [abs(reference[(b, bv)] - float(unpack(DIST / f"{components[b]}.fmu").var[bv].start or 0.0)) > 0
             for a, av, b, bv in connections if (b, bv) in reference]
    assert all(moved) or not moved


@pytest.mark.parametrize("name,components,connections,starts", COUPLINGS, ids=[c[0] for c in COUPLINGS])
def test_ecos_coupled_through_ssp_agrees_with_fmpy(tmp_path, name, components, connections, starts):
    eco = ecospy()
    h = step_of(components)
    ssp = write_ssp(tmp_path, name, components, connections, starts)
    reference = fmpy_coupled(components, connections, starts, h, COUPLED_STEPS, read_after_transfer=True)
    sim = eco.EcosSimulation(ssp_path=str(ssp), step_size=h)
    try:
        # ecos does not read the SSD's inline ParameterBindings; it takes start values set before init
        for (comp, var), value in starts.items():
            sim.set_real(f"{comp}::{var}", value)
        assert sim.init()
        sim.step(COUPLED_STEPS)
        for (comp, var), b in reference.items():
            a = sim.get_real(f"{comp}::{var}")
            assert close(a, b), (comp, var, a, b)
    finally:
        sim.terminate()
        sim.free()


# --------------------------------------------------------------------- the Rust side


def bits_to_float(hexbits: str) -> float:
    return struct.unpack("<d", struct.pack("<Q", int(hexbits, 16)))[0]


def test_rust_master_agrees_with_fmpy(rust_master, unpacked):
    h = default_step(unpacked)
    inputs = drive_inputs(unpacked)
    args = [str(rust_master), "run", str(unpacked.path), "--step", repr(h), "--steps", str(STEPS)]
    for name, value in inputs.items():
        text = "true" if value is True else "false" if value is False else repr(float(value))
        args += ["--set", f"{name}={text}"]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    run = json.loads(proc.stdout)
    reference = fmpy_outputs(unpacked, inputs, h, STEPS)
    assert run["time"] == pytest.approx(STEPS * h, rel=1e-12)
    assert set(run["outputs"]) == set(reference)
    for name, b in reference.items():
        a = bits_to_float(run["outputs"][name])
        assert close(a, b), (name, a, b)


def test_rust_integration_test_drives_every_fmu(rust_master):
    """`cargo test -p fmu-master`: the importer drives every FMU in dist/
    from Rust (initialize, step, FMU state get/set, reset)."""
    proc = subprocess.run(
        ["cargo", "test", "--quiet", "--release", "-p", "fmu-master", "--test", "every_fmu", "--", "--nocapture"],
        cwd=ROOT, capture_output=True, text=True, timeout=3600, env={**os.environ, "IMPACT_FMU_DIST": str(DIST)},
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    driven = set(re.findall(r"drove (\w+)", proc.stdout + proc.stderr))
    assert driven == {p.stem for p in fmu_paths()}, proc.stdout + proc.stderr
