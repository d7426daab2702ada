"""The demonstration vehicle in four masters, all from the one
description tools/systems/DemoVehicle.json packaged by `fmu-pack system`
(`make fmus`):

- fmpy simulating dist/DemoVehicle.fmu, the whole vehicle as one FMU
  (fmpy's FMU container around our blocks);
- libcosim and ecos loading dist/DemoVehicle.ssp (SSP 1.0);
- the Rust master, `fmu-master system` (tools/fmu-fuzz/master).

Each runs the whole mission (the description's stopTime) at h = 10 ms,
and the mission outcome (distance driven, fuel used, minimum battery SOC)
agrees within 1 % (in practice to 1e-4, see tools/systems/README.md
for the coupling each master uses and why they differ at O(h)). Also: the
SSP is valid against the SSP 1.0 schema (fmpy's XSDs), the container passes
fmpy's validation and fmutool's check and takes its parameters down to the
blocks, libcosim loads the container too, and `fmu-pack system` refuses a
bad description naming the component, the variable and the value.

Cost on 2 cores: about 2 minutes, most of it libcosim and the container."""

from __future__ import annotations

import json
import pathlib
import subprocess

import pytest

from helpers import DIST, ROOT, ecospy, fmutool, require_built, unpack  # rust_master is a fixture of tests/conftest.py

DESCRIPTION_FILE = ROOT / "tools" / "systems" / "DemoVehicle.json"
DESCRIPTION = json.loads(DESCRIPTION_FILE.read_text())
CONTAINER = DIST / "DemoVehicle.fmu"
SSP = DIST / "DemoVehicle.ssp"
H = 0.01
STOP = DESCRIPTION["experiment"]["stopTime"]
SAMPLE = 1.0  # s between the samples the minimum SOC is taken from (the Rust master: every step)
OUTCOME_TOLERANCE = 0.01
OUTPUT = {o["name"]: tuple(o["from"]) for o in DESCRIPTION["outputs"]}
FMU_OF = {c["name"]: c["fmu"] for c in DESCRIPTION["components"]}
MASTERS = ["fmpy-container", "libcosim-ssp", "ecos-ssp", "rust-master"]


def needs_system():
    require_built(CONTAINER.name, SSP.name)


def value_reference(output: str) -> int:
    component, variable = OUTPUT[output]
    return unpack(DIST / f"{FMU_OF[component]}.fmu").vr[variable]


def outcome(distance: list[float], fuel: list[float], soc: list[float], shots: float, finished: float) -> dict:
    return {"distance": distance[-1], "fuel": fuel[0] - fuel[-1], "soc_min": min(soc), "shots": shots,
            "finished": bool(finished)}


# --------------------------------------------------------------------- the four runs


def start_of(component: str, variable: str) -> float:
    """A start value of the system: the description's, else the block's own."""
    c = next(c for c in DESCRIPTION["components"] if c["name"] == component)
    return float(c.get("parameters", {}).get(variable, unpack(DIST / f"{c['fmu']}.fmu").var[variable].start))


def run_fmpy_container() -> dict:
    from fmpy import simulate_fmu

    # The container steps its blocks every 10 ms inside; fmpy's communication
    # step only sets how often the outputs are read.
    r = simulate_fmu(str(CONTAINER), stop_time=STOP, output_interval=SAMPLE,
                     output=["vehicle.distance", "fuel.mass", "battery.soc", "shotsFired", "mission.finished"])
    return outcome(r["vehicle.distance"], r["fuel.mass"], r["battery.soc"], r["shotsFired"][-1],
                   r["mission.finished"][-1])


def run_libcosim() -> dict:
    pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(ssp_path=str(SSP), step_size=int(round(H * 1e9)))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    index = {(i.name.decode() if isinstance(i.name, bytes) else i.name): i.index for i in execution.slave_infos()}

    def read(kind, name):
        get = getattr(observer, f"last_{kind}_values")
        return get(slave_index=index[OUTPUT[name][0]], variable_references=[value_reference(name)])[0]

    # The observer has no values before the first step: the run starts from the description's starts.
    distance, fuel, soc = [0.0], [start_of("engine", "fuelMassInitial")], [start_of("battery", "socInitial")]
    chunk = int(round(SAMPLE / H))
    for k in range(int(round(STOP / SAMPLE))):
        assert execution.step(step_count=chunk), f"libcosim stopped at t = {k * SAMPLE} s"
        distance.append(read("real", "vehicle.distance"))
        fuel.append(read("real", "fuel.mass"))
        soc.append(read("real", "battery.soc"))
    return outcome(distance, fuel, soc, read("integer", "shotsFired"), read("boolean", "mission.finished"))


def run_ecos() -> dict:
    eco = ecospy()
    sim = eco.EcosSimulation(ssp_path=str(SSP), step_size=H)
    try:
        # ecos applies the SSD's inline ParameterSet when init is given its name.
        assert sim.init(parameter_set=DESCRIPTION["name"])

        def real(name):
            return sim.get_real("::".join(OUTPUT[name]))

        distance, fuel, soc = [real("vehicle.distance")], [real("fuel.mass")], [real("battery.soc")]
        chunk = int(round(SAMPLE / H))
        for _ in range(int(round(STOP / SAMPLE))):
            sim.step(chunk)
            distance.append(real("vehicle.distance"))
            fuel.append(real("fuel.mass"))
            soc.append(real("battery.soc"))
        return outcome(distance, fuel, soc, sim.get_integer("::".join(OUTPUT["shotsFired"])),
                       sim.get_bool("::".join(OUTPUT["mission.finished"])))
    finally:
        sim.terminate()
        sim.free()


def run_rust(exe) -> dict:
    proc = subprocess.run([str(exe), "system", str(DESCRIPTION_FILE), "--fmus", str(DIST), "--step", repr(H)],
                          capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr
    run = json.loads(proc.stdout)
    assert run["time"] == pytest.approx(STOP, rel=1e-9) and run["coupling"] == "jacobi"
    o = run["outputs"]
    return {"distance": o["vehicle.distance"]["final"], "fuel": o["fuel.mass"]["max"] - o["fuel.mass"]["final"],
            "soc_min": o["battery.soc"]["min"], "shots": o["shotsFired"]["final"],
            "finished": o["mission.finished"]["final"] == 1.0}


def planned_shots() -> int:
    """Weapon events of the mission file times the shots of the weapon's sequence."""
    resources = ROOT / "crates" / "missions" / "resources"
    parameters = {c["name"]: c.get("parameters", {}) for c in DESCRIPTION["components"]}
    mission = json.loads((resources / parameters["mission"]["missionFile"]).read_text())
    shots = json.loads((resources / parameters["weapon"]["shotFile"]).read_text())
    return sum(bool(leg.get("weapon")) for leg in mission["legs"]) * len(shots["offset"])


@pytest.fixture(scope="module")
def outcomes(request):
    """Each master's outcome, run once on first use."""
    needs_system()
    done = {}
    runs = {"fmpy-container": run_fmpy_container, "libcosim-ssp": run_libcosim, "ecos-ssp": run_ecos,
            "rust-master": lambda: run_rust(request.getfixturevalue("rust_master"))}

    def of(master):
        if master not in done:
            done[master] = runs[master]()
            print(master, done[master])
        return done[master]

    return of


@pytest.mark.parametrize("master", MASTERS)
def test_each_master_drives_the_whole_mission(master, outcomes):
    o = outcomes(master)
    assert o["finished"], o
    assert o["distance"] > 0 and o["fuel"] > 0 and 0 < o["soc_min"] < start_of("battery", "socInitial"), o


def test_the_four_masters_agree_on_the_mission_outcome(outcomes):
    runs = {m: outcomes(m) for m in MASTERS}
    reference = runs["rust-master"]
    for key in ("distance", "fuel", "soc_min"):
        print(key, {m: f"{o[key] / reference[key] - 1:+.1e}" for m, o in runs.items()})
    for master, o in runs.items():
        for key in ("distance", "fuel", "soc_min"):
            assert o[key] == pytest.approx(reference[key], rel=OUTCOME_TOLERANCE), (master, key, o, reference)
        # Every weapon event of the mission fires its whole shot sequence in every master.
        assert o["shots"] == planned_shots(), (master, o)


# --------------------------------------------------------------------- the archives


def test_the_ssp_is_valid_ssp_1_0_with_every_component_and_connection():
    needs_system()
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(SSP), validate=True)  # against SystemStructureDescription.xsd (raises if invalid)
    elements = {e.name: e for e in ssd.system.elements}
    assert sorted(elements) == sorted(FMU_OF)
    for name, fmu in FMU_OF.items():
        assert elements[name].source == f"resources/{fmu}.fmu"
    wired = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert wired == {(*k["from"], *k["to"]) for k in DESCRIPTION["connections"]}
    # The inline parameter values are the description's, typed by the blocks.
    for component in ("battery", "mission"):
        bound = {p.name: (p.type, p.value) for b in elements[component].parameterBindings
                 for ps in b.parameterValues for p in ps.parameters}
        expected = next(c for c in DESCRIPTION["components"] if c["name"] == component)["parameters"]
        assert sorted(bound) == sorted(expected)
        for name, value in expected.items():
            ty = unpack(DIST / f"{FMU_OF[component]}.fmu").var[name].type
            parse = {"Real": float, "Integer": int, "Boolean": lambda t: t == "true", "String": str}[ty]
            assert bound[name][0] == ty and parse(bound[name][1]) == value, (name, bound[name], value)


def test_the_container_passes_fmpy_validation_and_fmutool_check():
    needs_system()
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(CONTAINER)) == []
    proc = subprocess.run([fmutool(), "-input", str(CONTAINER), "-check"], capture_output=True, text=True, timeout=300)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0 and "No semantic error against the FMI-2 standard" in log, log


def test_the_container_exposes_the_description_outputs_and_parameters_with_the_blocks_units():
    needs_system()
    u = unpack(CONTAINER)
    assert u.md.coSimulation.modelIdentifier == "container_fmu" and u.md.modelName == DESCRIPTION["name"]
    outputs = [v.name for v in u.md.modelVariables if v.causality == "output"]
    parameters = [v.name for v in u.md.modelVariables if v.causality == "parameter"]
    assert outputs == [o["name"] for o in DESCRIPTION["outputs"]]
    assert parameters == [p["name"] for p in DESCRIPTION["parameters"]]
    for o in DESCRIPTION["outputs"]:
        block = unpack(DIST / f"{FMU_OF[o['from'][0]]}.fmu").var[o["from"][1]]
        assert (u.var[o["name"]].type, u.var[o["name"]].unit) == (block.type, block.unit), o
    # A parameter starts at its first target's value in the description.
    assert u.var["mission.file"].start == start_of_text("mission", "missionFile")
    assert float(u.var["battery.socInitial"].start) == start_of("battery", "socInitial")


def start_of_text(component: str, variable: str) -> str:
    return next(c for c in DESCRIPTION["components"] if c["name"] == component)["parameters"][variable]


def test_a_container_parameter_reaches_every_target_block():
    """battery.socInitial set on the container is the SOC the battery starts
    at; engine.ratedPower, set once, reaches both its targets (the engine and
    the energy manager) or the engine would run against a mismatched limit."""
    needs_system()
    from fmpy import simulate_fmu

    r = simulate_fmu(str(CONTAINER), stop_time=1.0, output_interval=0.5,
                     start_values={"battery.socInitial": 0.65}, output=["battery.soc"])
    assert r["battery.soc"][0] == pytest.approx(0.65, abs=1e-3)
    u = unpack(CONTAINER)
    with open(pathlib.Path(u.directory) / "resources" / "container.json") as f:
        config = json.load(f)
    names = [c["name"] for c in config["components"]]
    rated = config["variables"][u.vr["engine.ratedPower"] - 1]  # the container's value reference 0 is the time
    assert sorted(names[m["component"]] for m in rated["mappings"]) == ["controller", "engine"]


def test_libcosim_loads_and_steps_the_container():
    needs_system()
    pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    u = unpack(CONTAINER)
    execution = CosimExecution.from_step_size(step_size=int(round(H * 1e9)))
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(CONTAINER), instance_name="vehicle"))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    assert execution.step(step_count=100)
    soc, voltage = observer.last_real_values(slave_index=index, variable_references=[u.vr["battery.soc"], u.vr["bus.voltage"]])
    # One second at a halt: the battery holds the bus near its open-circuit voltage (600 V nominal, +-15 %).
    assert 0.5 < soc <= start_of("battery", "socInitial") and 510.0 < voltage < 690.0, (soc, voltage)


# --------------------------------------------------------------------- fmu-pack system's checks


@pytest.mark.parametrize("edit,message", [
    (lambda d: d["connections"].append({"from": ["battery", "bus.voltage"], "to": ["battery", "bus.current"]}),
     'input battery.bus.current is already driven by junction.bus.current'),
    (lambda d: d["components"][0]["parameters"].update({"missionFile": 3}),
     'component "mission": parameter "missionFile" = 3: a String is expected'),
    (lambda d: d["connections"].append({"from": ["engine", "shaft.speed"], "to": ["battery", "temperature"]}),
     'Battery has no variable "temperature"'),
    (lambda d: d["outputs"].append({"name": "fuel.mass", "from": ["engine", "fuel.mass"]}),
     'output "fuel.mass" is declared twice'),
], ids=["input-twice", "wrong-type", "no-such-variable", "duplicate-output"])
def test_fmu_pack_system_refuses_a_bad_description_naming_the_culprit(tmp_path, edit, message):
    description = json.loads(DESCRIPTION_FILE.read_text())
    edit(description)
    bad = tmp_path / "Bad.json"
    bad.write_text(json.dumps(description))
    proc = subprocess.run(["cargo", "run", "--release", "-q", "-p", "fmu-pack", "--", "system", "--check", str(bad)],
                          cwd=ROOT, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert message in proc.stderr, proc.stderr
