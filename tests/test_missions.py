"""The missions library (seed section 9) through fmpy: Terrain against an
independent bilinear interpolation of its map (the shipped one and a
replaced one), PulsedWeapon's shots step by step, MissionMobility's legs,
distance-based switching and weapon triggers, and bad files."""

import json
import math
import pathlib

import pytest
from fmpy.fmi1 import FMICallException

from fmi_harness import DIST, Slave, unpack

IDENTIFIERS = ["Terrain", "PulsedWeapon", "MissionMobility"]


def fmu(name):
    path = DIST / f"{name}.fmu"
    if not path.exists():
        pytest.skip(f"{path} is not built")
    return unpack(path)


def resource(u, parameter):
    return json.loads(pathlib.Path(u.directory, "resources", u.var[parameter].start).read_text())


def segment(axis, u):
    """The cell of a strictly increasing axis holding u (clamped) and u's fraction of it."""
    if u <= axis[0]:
        return 0, 0.0
    if u >= axis[-1]:
        return len(axis) - 2, 1.0
    i = max(k for k in range(len(axis) - 1) if axis[k] <= u)
    return i, (u - axis[i]) / (axis[i + 1] - axis[i])


def bilinear(xs, ys, z, x, y):
    """Bilinear interpolation, clamped at the edges, written independently of the Rust one."""
    i, a = segment(xs, x)
    j, b = segment(ys, y)
    return ((1 - a) * (1 - b) * z[i][j] + a * (1 - b) * z[i + 1][j]
            + (1 - a) * b * z[i][j + 1] + a * b * z[i + 1][j + 1])


def refused_at_init(u, values, text):
    """Initialization with these values fails with an error that contains text."""
    s = Slave(u)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.set(values)
        s.fmu.exitInitializationMode()
    assert text in s.log.text(), s.log.text()
    assert s.log.messages[-1][2] == "logStatusError"
    s.fmu.freeInstance()


# --- Terrain ----------------------------------------------------------------

POSITIONS = [(0.0, 0.0), (2650.0, 0.0), (2733.3, 150.0), (3000.0, -77.0), (3310.0, 410.0), (4444.0, 1999.0),
             (-50.0, 0.0), (50000.0, -9000.0)]


def test_terrain_is_bilinear_in_the_shipped_map():
    u = fmu("Terrain")
    m = resource(u, "terrainFile")
    s = Slave(u).initialize()
    for x, y in POSITIONS:
        s.set({"position.x": x, "position.y": y})
        s.step(0.01)
        assert s.get("grade") == pytest.approx(bilinear(m["x"], m["y"], m["grade"], x, y), rel=1e-13, abs=1e-16)
        assert s.get("rollingResistance") == pytest.approx(
            bilinear(m["x"], m["y"], m["rollingResistance"], x, y), rel=1e-13)
    # The hill: uphill before its top at x = 3000 m, downhill after.
    s.set({"position.x": 2700.0, "position.y": 0.0})
    s.step(0.01)
    assert s.get("grade") > 0.04
    s.set({"position.x": 3300.0})
    s.step(0.01)
    assert s.get("grade") < -0.04
    s.free()


def test_terrain_reads_a_replaced_map(tmp_path):
    u = fmu("Terrain")
    m = {"x": [-100.0, 0.0, 250.0], "y": [0.0, 40.0, 100.0],
         "grade": [[0.01, 0.02, 0.03], [0.0, -0.05, 0.1], [0.2, 0.0, -0.2]],
         "rollingResistance": [[0.02, 0.03, 0.04], [0.05, 0.06, 0.07], [0.08, 0.09, 0.1]]}
    path = tmp_path / "my_terrain.json"
    path.write_text(json.dumps(m))
    s = Slave(u).initialize({"terrainFile": str(path)})
    for x, y in [(-60.0, 10.0), (100.0, 70.0), (249.0, 1.0), (0.0, 40.0), (300.0, 300.0), (-300.0, -5.0)]:
        s.set({"position.x": x, "position.y": y})
        s.step(0.01)
        assert s.get("grade") == pytest.approx(bilinear(m["x"], m["y"], m["grade"], x, y), rel=1e-14, abs=1e-17)
        assert s.get("rollingResistance") == pytest.approx(
            bilinear(m["x"], m["y"], m["rollingResistance"], x, y), rel=1e-14)
    s.free()


@pytest.mark.parametrize("text, expected", [
    ('{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 0]]}', "missing field `rollingResistance`"),
    ('{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0', "malformed JSON"),
    ('{"x": [0, 0], "y": [0, 1], "grade": [[0, 0], [0, 0]], "rollingResistance": [[0, 0], [0, 0]]}',
     "not strictly increasing"),
    ('{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 0]], "rollingResistance": [[0, 0, 1], [0, 0]]}',
     'row 0 of "rollingResistance.z" has 3 values for 2 points'),
    ('{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 12]], "rollingResistance": [[0, 0], [0, 0]]}',
     '"grade[1][1]" = 12 rad is not a slope angle'),
])
def test_a_bad_terrain_file_is_an_error_naming_the_file_and_the_fault(tmp_path, text, expected):
    path = tmp_path / "bad_terrain.json"
    path.write_text(text)
    refused_at_init(fmu("Terrain"), {"terrainFile": str(path)}, str(path))
    refused_at_init(fmu("Terrain"), {"terrainFile": str(path)}, expected)


def test_a_missing_terrain_file_is_an_error_naming_it():
    refused_at_init(fmu("Terrain"), {"terrainFile": "no_such_terrain.json"}, "no_such_terrain.json\": cannot be read")


# --- PulsedWeapon -----------------------------------------------------------


def weapon_with(tmp_path, offsets, energies, name="shots.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"offset": offsets, "energy": energies}))
    return Slave(fmu("PulsedWeapon")).initialize({"shotFile": str(path)})


def run_weapon(s, h, n, triggers=()):
    """n steps of h with the trigger true on the steps listed; (energy, fire, shotsFired, active) after each."""
    rows = []
    for k in range(n):
        s.set({"trigger": k in triggers})
        s.step(h)
        rows.append((s.get("shot.energy"), s.get("shot.fire"), s.get("shotsFired"), s.get("active")))
    return rows


def test_weapon_shots_fire_on_the_right_steps_for_one_step_each(tmp_path):
    offsets, energies = [0.0, 0.25, 0.6, 1.05], [1.0e6, 1.5e6, 2.0e6, 2.5e6]
    s = weapon_with(tmp_path, offsets, energies)
    h, t_trigger_step = 0.05, 10
    rows = run_weapon(s, h, 60, triggers={t_trigger_step})
    t_trigger = t_trigger_step * h
    # Shot k fires in the step [t, t + h) holding t_trigger + offset[k].
    expected_steps = [t_trigger_step + math.floor(o / h + 1e-9) for o in offsets]
    fired = [k for k, r in enumerate(rows) if r[1]]
    assert fired == expected_steps, (fired, expected_steps, t_trigger)
    for k, r in enumerate(rows):
        if k in fired:
            assert r[0] == energies[fired.index(k)]
        else:
            assert r[0] == 0.0 and not r[1]
    assert [r[2] for r in rows][-1] == 4
    # active from the trigger's step through the last shot's step.
    assert [k for k, r in enumerate(rows) if r[3]] == list(range(t_trigger_step, expected_steps[-1] + 1))
    s.free()


def test_weapon_restarts_its_sequence_on_a_new_trigger(tmp_path):
    s = weapon_with(tmp_path, [0.0, 0.5, 1.0], [1.0, 2.0, 3.0])
    h = 0.1
    # Trigger at step 0; shots at steps 0 and 5; re-trigger at step 7 (before shot 2 at step 10).
    rows = run_weapon(s, h, 25, triggers={0, 7})
    fired = [(k, r[0]) for k, r in enumerate(rows) if r[1]]
    assert fired == [(0, 1.0), (5, 2.0), (7, 1.0), (12, 2.0), (17, 3.0)]
    assert rows[-1][2] == 5 and not rows[-1][3]
    s.free()


def test_weapon_fires_its_shipped_burst_from_a_mission_trigger():
    u = fmu("PulsedWeapon")
    shots = resource(u, "shotFile")
    s = Slave(u).initialize()
    h = 0.1
    rows = run_weapon(s, h, 400, triggers={3})
    fired = [k for k, r in enumerate(rows) if r[1]]
    assert fired == [3 + round(o / h) for o in shots["offset"]]
    assert sum(r[0] for r in rows) == pytest.approx(sum(shots["energy"]), rel=1e-15)
    s.free()


@pytest.mark.parametrize("text, expected", [
    ('{"offset": [], "energy": []}', '"offset" holds no shot'),
    ('{"offset": [0, 1], "energy": [5]}', '"energy" has 1 values for 2 shots'),
    ('{"offset": [0, 2, 1], "energy": [5, 5, 5]}', '"offset" is not strictly increasing'),
    ('{"offset": [0, 1], "energy": [5, -5]}', '"energy[1]" = -5 J'),
    ('{"offset": [0, 1], "energy": [5, 5]', "malformed JSON"),
    ('{"offsets": [0, 1], "energy": [5, 5]}', "missing field `offset`"),
])
def test_a_bad_shot_file_is_an_error_naming_the_file_and_the_fault(tmp_path, text, expected):
    path = tmp_path / "bad_shots.json"
    path.write_text(text)
    refused_at_init(fmu("PulsedWeapon"), {"shotFile": str(path)}, f'table file "{path}": ')
    refused_at_init(fmu("PulsedWeapon"), {"shotFile": str(path)}, expected)


def test_a_missing_shot_file_is_an_error_naming_it():
    refused_at_init(fmu("PulsedWeapon"), {"shotFile": "/no/such/shots.json"}, "/no/such/shots.json\": cannot be read")
