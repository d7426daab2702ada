"""The missions library (IMPACT summary section 9) through fmpy: Terrain against an
independent bilinear interpolation of its map (the shipped one and a
replaced one), PulsedWeapon's shots step by step, MissionMobility's legs,
distance-based switching and weapon triggers, and bad files."""

import json
import math
import pathlib

import pytest
from fmpy.fmi1 import FMICallException

from helpers import Slave, fmu_named

IDENTIFIERS = ["Terrain", "PulsedWeapon", "MissionMobility"]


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
    u = fmu_named("Terrain")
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
    u = fmu_named("Terrain")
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
     'axis "x" is not strictly increasing'),
    ('{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 0]], "rollingResistance": [[0, 0, 1], [0, 0]]}',
     'row 0 of "rollingResistance" has 3 values for 2 points of "y"'),
    ('{"x": [0, 1], "y": [0, 1], "grade": [[0, 0], [0, 12]], "rollingResistance": [[0, 0], [0, 0]]}',
     '"grade[1][1]" = 12 rad is not a slope angle'),
])
def test_a_bad_terrain_file_is_an_error_naming_the_file_and_the_fault(tmp_path, text, expected):
    path = tmp_path / "bad_terrain.json"
    path.write_text(text)
    refused_at_init(fmu_named("Terrain"), {"terrainFile": str(path)}, str(path))
    refused_at_init(fmu_named("Terrain"), {"terrainFile": str(path)}, expected)


def test_a_missing_terrain_file_is_an_error_naming_it():
    refused_at_init(fmu_named("Terrain"), {"terrainFile": "no_such_terrain.json"}, "no_such_terrain.json\": cannot be read")


# --- PulsedWeapon -----------------------------------------------------------


def weapon_with(tmp_path, offsets, energies, name="shots.json"):
    path = tmp_path / name
    path.write_text(json.dumps({"offset": offsets, "energy": energies}))
    return Slave(fmu_named("PulsedWeapon")).initialize({"shotFile": str(path)})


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
    u = fmu_named("PulsedWeapon")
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
    refused_at_init(fmu_named("PulsedWeapon"), {"shotFile": str(path)}, f'table file "{path}": ')
    refused_at_init(fmu_named("PulsedWeapon"), {"shotFile": str(path)}, expected)


def test_a_missing_shot_file_is_an_error_naming_it():
    refused_at_init(fmu_named("PulsedWeapon"), {"shotFile": "/no/such/shots.json"}, "/no/such/shots.json\": cannot be read")


# --- MissionMobility --------------------------------------------------------


def mission_with(tmp_path, legs, name="mission.json", start=None):
    path = tmp_path / name
    path.write_text(json.dumps({"legs": legs}))
    values = {"missionFile": str(path)}
    values.update(start or {})
    return Slave(fmu_named("MissionMobility")).initialize(values)


def read_mission(s):
    return (s.time, s.get("speed.reference"), s.get("leg"), s.get("weapon.trigger"), s.get("finished"), s.get("mode"))


def test_mission_gives_the_reference_of_each_time_leg(tmp_path):
    legs = [
        {"name": "hold", "duration": 2.0, "speed": 4.0, "mode": 1},
        {"name": "ramp", "trace": {"time": [0, 1, 3], "speed": [0, 6, 2]}, "mode": 2},
        {"name": "cruise", "duration": 1.5, "speed": 9.5},
    ]
    s = mission_with(tmp_path, legs)
    rows = [read_mission(s)]
    h = 0.1
    for _ in range(80):
        s.step(h)
        rows.append(read_mission(s))

    def expected(t):
        if t < 2.0 - 1e-9:
            return 4.0, 1, 1
        if t < 5.0 - 1e-9:
            tau = t - 2.0
            return (6.0 * tau if tau <= 1 else 6.0 - 2.0 * (tau - 1.0)), 2, 2
        if t < 6.5 - 1e-9:
            return 9.5, 3, 0
        return 0.0, 3, 0

    for t, v, leg, trigger, finished, mode in rows:
        v_e, leg_e, mode_e = expected(t)
        assert (leg, mode) == (leg_e, mode_e), t
        assert v == pytest.approx(v_e, rel=1e-12, abs=1e-12), t
        assert not trigger
        assert finished == (t >= 6.5 - 1e-9), t
    s.free()


def test_distance_legs_switch_where_the_vehicle_distance_says(tmp_path):
    legs = [
        {"name": "approach", "distance": 250.0, "speed": 10.0},
        {"name": "engage", "duration": 3.0, "speed": 0.0, "weapon": True},
        {"name": "bound", "distance": 120.0, "speed": 6.0, "weapon": True},
        {"name": "withdraw", "distance": 400.0, "speed": 12.0},
    ]
    s = mission_with(tmp_path, legs, start={"distance": 30.0})
    h = 0.5
    # A speed-following vehicle, x' = v_ref (explicit Euler: the master's own integration). At each
    # communication point t the master sets the distance x(t), then steps; a leg that the distance ends at t
    # begins at t and shows in the outputs at t + h.
    x = 30.0
    rows = []
    switches = []
    for k in range(200):
        t, v, leg_before = s.time, s.get("speed.reference"), s.get("leg")
        s.set({"distance": x})
        s.step(h)
        rows.append((s.time, x, s.get("leg"), s.get("weapon.trigger")))
        if s.get("leg") != leg_before:
            switches.append((t, x, s.get("leg")))
        x += v * h
    # Leg 1 ends at the first communication point where distance >= 250 m (the first leg starts at distance 0,
    # wherever the vehicle's odometer stood).
    t1, x1, leg = switches[0]
    assert leg == 2 and x1 >= 250.0 and x1 - 10.0 * h < 250.0
    # Leg 2 is a time leg: 3 s after the point at which it began.
    t2, x2, leg = switches[1]
    assert leg == 3 and t2 + h == pytest.approx(t1 + 3.0, abs=1e-9)
    # Leg 3 (after a time leg) begins at the distance of the communication point where leg 2 ended, and
    # ends 120 m further on.
    set_at = {round(t - h, 9): x for t, x, _, _ in rows}
    x_start3 = set_at[round(t2 + h, 9)]
    t3, x3, leg = switches[2]
    assert leg == 4 and x3 >= x_start3 + 120.0 and x3 - 6.0 * h < x_start3 + 120.0
    assert [r[2] for r in rows if r[0] == pytest.approx(t3 + h)] == [4]
    # One trigger step per weapon leg, at its first output time.
    trigger_times = [t for t, _, _, trig in rows if trig]
    assert trigger_times == [t1 + h, t2 + h]
    s.free()


def test_weapon_trigger_lasts_one_step_and_drives_pulsed_weapon(tmp_path):
    """MissionMobility wired to PulsedWeapon: one shot sequence per weapon leg."""
    legs = [{"duration": 1.0, "speed": 5.0}, {"duration": 2.0, "speed": 0.0, "weapon": True},
            {"duration": 1.0, "speed": 5.0}, {"duration": 2.0, "speed": 0.0, "weapon": True}]
    m = mission_with(tmp_path, legs)
    shots = tmp_path / "two_shots.json"
    shots.write_text(json.dumps({"offset": [0.0, 0.5], "energy": [1.0e6, 1.0e6]}))
    w = Slave(fmu_named("PulsedWeapon"), name="weapon").initialize({"shotFile": str(shots)})
    h = 0.1
    triggers, fires = [], []
    for k in range(70):
        trig = m.get("weapon.trigger")
        triggers.append(trig)
        w.set({"trigger": trig})
        m.step(h)
        w.step(h)
        fires.append(w.get("shot.fire"))
    assert [k for k, t in enumerate(triggers) if t] == [10, 40]
    assert [k for k, f in enumerate(fires) if f] == [10, 15, 40, 45]
    assert w.get("shotsFired") == 4
    m.free()
    w.free()


@pytest.mark.parametrize("mission, csv, duration, miles", [
    ("mission_epa_udds.json", "epa_udds.csv", 1369, 7.45),
    ("mission_epa_hwfet.json", "epa_hwfet.csv", 765, 10.26),
])
def test_the_epa_cycle_missions_follow_their_csv_at_every_sample(mission, csv, duration, miles):
    u = fmu_named("MissionMobility")
    rows = [line.split(",") for line in pathlib.Path(u.directory, "resources", csv).read_text().splitlines()
            if line and not line.startswith("#") and not line.startswith("time")]
    trace = [(float(t), float(v)) for t, v in rows]
    assert len(trace) == duration + 1 and trace[-1][0] == duration
    # EPA's published length of the cycle (1 s samples).
    assert sum(v for _, v in trace) / 1609.344 == pytest.approx(miles, abs=0.005)
    s = Slave(u).initialize({"missionFile": mission})
    assert s.get("speed.reference") == trace[0][1]
    for t, v in trace[1:-1]:
        s.step(1.0)
        assert s.time == t
        assert s.get("speed.reference") == pytest.approx(v, rel=1e-15, abs=0), t
        assert s.get("leg") == 1 and not s.get("finished")
    s.step(1.0)
    assert s.get("finished") and s.get("speed.reference") == 0.0
    s.free()


def test_the_notional_combat_mission_runs_about_an_hour_with_three_weapon_events():
    u = fmu_named("MissionMobility")
    m = resource(u, "missionFile")
    assert sum(1 for leg in m["legs"] if leg.get("weapon")) == 3
    s = Slave(u).initialize()
    h, x, triggers = 1.0, 0.0, 0
    while not s.get("finished") and s.time < 7200:
        x += s.get("speed.reference") * h
        s.set({"distance": x})
        s.step(h)
        triggers += s.get("weapon.trigger")
    assert triggers == 3
    assert 3300 < s.time < 4000, s.time
    s.free()


@pytest.mark.parametrize("mission, expected", [
    ({"legs": []}, '"legs" holds no leg'),
    ({"name": "no legs at all"}, "missing field `legs`"),
    ({"legs": [{"name": "a", "speed": 3.0}]}, 'legs[0] ("a"): a constant-speed leg needs a "duration"'),
    ({"legs": [{"duration": 5, "speed": 3.0, "trace": {"time": [0, 1], "speed": [1, 1]}}]}, "give exactly one of"),
    ({"legs": [{"duration": 5, "speed": 3.0}, {"distance": -5, "speed": 1.0}]}, '"distance" = -5 m'),
    ({"legs": [{"duration": 5, "speeed": 3.0}]}, "unknown field `speeed`"),
    ({"legs": [{"trace": {"time": [0, 1, 1], "speed": [1, 1, 1]}}]}, "not strictly increasing"),
])
def test_a_bad_mission_is_an_error_naming_the_file_and_the_fault(tmp_path, mission, expected):
    path = tmp_path / "bad_mission.json"
    path.write_text(json.dumps(mission))
    refused_at_init(fmu_named("MissionMobility"), {"missionFile": str(path)}, f'table file "{path}": ')
    refused_at_init(fmu_named("MissionMobility"), {"missionFile": str(path)}, expected)


def test_a_malformed_or_missing_mission_or_cycle_file_is_an_error_naming_it(tmp_path):
    u = fmu_named("MissionMobility")
    path = tmp_path / "truncated.json"
    path.write_text('{"legs": [{"duration": 5, "speed": 3.0}')
    refused_at_init(u, {"missionFile": str(path)}, f'table file "{path}": malformed JSON')
    refused_at_init(u, {"missionFile": "no_such_mission.json"}, 'no_such_mission.json": cannot be read')
    path = tmp_path / "uses_a_missing_cycle.json"
    path.write_text(json.dumps({"legs": [{"cycle": "missing_cycle.csv"}]}))
    refused_at_init(u, {"missionFile": str(path)}, f'cycle file "{tmp_path / "missing_cycle.csv"}" cannot be read')
    (tmp_path / "bad_cycle.csv").write_text("# a cycle\ntime,speed\n0,0\n1;2.5\n")
    path = tmp_path / "uses_a_bad_cycle.json"
    path.write_text(json.dumps({"legs": [{"cycle": "bad_cycle.csv"}]}))
    refused_at_init(u, {"missionFile": str(path)},
                    f'table file "{tmp_path / "bad_cycle.csv"}": line 4: expected two numbers "time,speed"')
