"""The controls library (the demonstration vehicle's blocks)
through fmpy: DcBusJunction's sum against Kirchhoff's current law with a
Battery behind it (the bus bookkeeping the vehicle relies on), and the
HybridController's driver, energy manager and PFN charging laws, closed
around the real vehicle, engine and PFN FMUs where those exist in dist/.

Sources of the expected values: Kirchhoff's current law (Alexander and
Sadiku, Fundamentals of Electric Circuits, section 2.4); the PI controller
u = K (e + (1/Ti) int e dt) and its conditional-integration anti-windup
(K. J. Astrom and T. Hagglund, Advanced PID Control, ISA 2006, sections
3.5 and 13.2); a linear capacitor q = C v, W = C v^2 / 2."""

import math

import pytest

from helpers import Slave, fmu_named, start

IDENTIFIERS = ["DcBusJunction", "HybridController"]
H = 0.01
LOADS = [f"load{k}.current" for k in range(1, 9)]


def test_the_first_input_of_every_block_is_a_real():
    for name in IDENTIFIERS:
        u = fmu_named(name)
        inputs = [v for v in u.md.modelVariables if v.causality == "input"]
        assert inputs[0].type == "Real", name


# --- DcBusJunction ----------------------------------------------------------------


def test_junction_ports_are_eight_loads_and_one_bus_current_with_the_bus_units():
    u = fmu_named("DcBusJunction")
    inputs = [v.name for v in u.md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in u.md.modelVariables if v.causality == "output"]
    assert inputs == LOADS and outputs == ["bus.current"]
    assert all(u.var[n].unit == "A" and float(u.var[n].start) == 0.0 for n in LOADS + []) and u.var["bus.current"].unit == "A"
    # The one output wires into the voltage-holding block's one input of the same name and unit.
    b = fmu_named("Battery")
    assert b.var["bus.current"].causality == "input" and b.var["bus.current"].unit == "A"


def test_junction_sums_any_currents_at_every_point_without_delay():
    s = Slave(fmu_named("DcBusJunction")).initialize()
    assert s.get("bus.current") == 0.0
    for k in range(200):
        currents = [250.0 * math.sin(0.37 * k + j) - 40.0 * j for j in range(8)]
        s.set(dict(zip(LOADS, currents)))
        total = math.fsum(currents)
        # Before the step (direct feedthrough) and after it.
        assert s.get("bus.current") == pytest.approx(total, rel=1e-15, abs=1e-12)
        s.step(H)
        assert s.get("bus.current") == pytest.approx(total, rel=1e-15, abs=1e-12)
    s.free()


def test_a_battery_behind_a_junction_supplies_exactly_what_the_loads_draw():
    b = fmu_named("Battery")
    j = Slave(fmu_named("DcBusJunction")).initialize()
    bat = Slave(b).initialize()
    drawn_charge = 0.0
    for k in range(500):
        # Three loads: two motors drawing, a generator feeding the bus.
        loads = {"load1.current": 120.0 + 30.0 * math.sin(0.1 * k), "load2.current": 110.0,
                 "load3.current": -200.0 * (k > 250)}
        j.set(loads)
        i = j.get("bus.current")
        assert i == pytest.approx(sum(loads.values()), rel=1e-15)
        bat.set({"bus.current": i})
        drawn_charge += i * H
        j.step(H)
        bat.step(H)
    capacity = start(b, "capacity") * int(b.var["cellsParallel"].start)
    soc0 = start(b, "socInitial")
    # Coulomb counting in the battery: the SOC fell by exactly the charge the loads drew.
    assert bat.get("soc") == pytest.approx(soc0 - drawn_charge / capacity, rel=1e-9)
    j.free()
    bat.free()


# --- HybridController ---------------------------------------------------------------

# (controller port, FMU it connects to, that FMU's port): the wiring of the
# demonstration vehicle, tools/systems/DemoVehicle.json.
CONTROLLER_INPUTS = [
    ("speed.reference", "MissionMobility", "speed.reference"),
    ("vehicle.speed", "TrackedVehicleTurning", "speed"),
    ("battery.soc", "Battery", "soc"),
    ("bus.voltage", "Battery", "bus.voltage"),
    ("engine.shaft.speed", "EngineSpeedOut", "shaft.speed"),
    ("pfn.soc", "PulseFormingNetwork", "soc"),
    ("weapon.trigger", "MissionMobility", "weapon.trigger"),
]
CONTROLLER_OUTPUTS = [
    ("motorLeft.torque.command", "PmsmScalable", "torque.command"),
    ("motorRight.torque.command", "PmsmScalable", "torque.command"),
    ("brake.command", "TrackedVehicleTurning", "brake.command"),
    ("engine.on", "EngineSpeedOut", "on"),
    ("engine.throttle", "EngineSpeedOut", "throttle"),
    ("generator.torque.command", "PmsmScalable", "torque.command"),
    ("pfn.charge.current", "PulseFormingNetwork", "charge.current"),
]


def test_controller_ports_wire_to_the_blocks_they_drive_without_glue():
    c = fmu_named("HybridController")
    for mine, block, theirs in CONTROLLER_INPUTS + CONTROLLER_OUTPUTS:
        u = fmu_named(block)
        a, b = c.var[mine], u.var[theirs]
        expected = "input" if (mine, block, theirs) in CONTROLLER_OUTPUTS else "output"
        assert b.causality == expected, (mine, block, theirs)
        assert a.causality == ("output" if expected == "input" else "input"), mine
        assert a.type == b.type and (a.unit or "") == (b.unit or ""), (mine, a.type, a.unit, theirs, b.type, b.unit)
    inputs = [v.name for v in c.md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in c.md.modelVariables if v.causality == "output"]
    assert inputs == [m for m, _, _ in CONTROLLER_INPUTS]
    assert [m for m, _, _ in CONTROLLER_OUTPUTS] == outputs[:7]
    # No continuous state: every state is advanced exactly per communication step.
    assert "integrator.maxStep" not in c.var and not c.md.derivatives


def test_controller_pi_step_response_through_fmpy_is_the_closed_form():
    c = fmu_named("HybridController")
    m, wn, zeta = start(c, "vehicle.mass"), start(c, "driver.naturalFrequency"), start(c, "driver.damping")
    k, ti = 2 * zeta * wn * m, 2 * zeta / wn
    e = 0.2
    s = Slave(c).initialize({"pfn.soc": 1.0, "battery.soc": 0.7, "vehicle.speed": 4.0, "speed.reference": 4.0 + e})
    for n in range(1, 301):
        s.step(H)
        assert s.get("force.command") == pytest.approx(k * e * (1 + n * H / ti), rel=1e-12)
    s.free()


class Drive:
    """The controller's driver closed around the real drive line: two
    PmsmScalable motors, two SpeedReducers and TrackedVehicleTurning, wired
    as in tools/systems/DemoVehicle.json, Gauss-Seidel at each communication point."""

    def __init__(self, controller_starts=None, vehicle_starts=None):
        self.c = Slave(fmu_named("HybridController"), "controller").initialize(
            {"pfn.soc": 1.0, "battery.soc": 0.7, **(controller_starts or {})})
        self.motors = [Slave(fmu_named("PmsmScalable"), f"motor{k}").initialize() for k in range(2)]
        self.reducers = [Slave(fmu_named("SpeedReducer"), f"reducer{k}").initialize() for k in range(2)]
        self.vehicle = Slave(fmu_named("TrackedVehicleTurning"), "vehicle").initialize(vehicle_starts or {})
        self.parts = [self.c, *self.motors, *self.reducers, self.vehicle]

    def step(self, reference, h=H):
        v = self.vehicle
        self.c.set({"speed.reference": reference, "vehicle.speed": v.get("speed")})
        v.set({"brake.command": self.c.get("brake.command")})
        for side, motor, reducer in zip(("left", "right"), self.motors, self.reducers):
            reducer.set({"load.speed": v.get(f"{side}.sprocketSpeed")})
            motor.set({"shaft.speed": reducer.get("drive.speed"),
                       "torque.command": self.c.get(f"motor{side.capitalize()}.torque.command")})
            reducer.set({"drive.torque": motor.get("shaft.torque")})
            v.set({f"{side}.torque": reducer.get("load.torque")})
        for p in self.parts:
            p.step(h)

    def free(self):
        for p in self.parts:
            p.free()


def test_the_driver_follows_a_speed_profile_through_the_real_drive_line():
    d = Drive()
    # Rest, then 8 m/s, 15 m/s, back to 5 m/s, then a halt: each change saturates the drive or the brake.
    profile = [(5.0, 0.0), (40.0, 8.0), (80.0, 15.0), (120.0, 5.0), (160.0, 0.0)]
    errors, t, previous = [], 0.0, 0.0
    beyond = []  # per leg: how far the speed went past the new reference
    for t_end, ref in profile:
        t_leg, extreme = t, None
        while t < t_end - 1e-9:
            d.step(ref)
            t += H
            v = d.vehicle.get("speed")
            if ref != previous:
                past = (v - ref) if ref > previous else (ref - v)
                extreme = past if extreme is None else max(extreme, past)
            if t - t_leg > 20.0:
                errors.append(ref - v)
        beyond.append(extreme)
        previous = ref
    rms = math.sqrt(sum(e * e for e in errors) / len(errors))
    print(f"rms speed error once settled: {rms:.2e} m/s; past the reference per leg (m/s): {beyond}")
    assert rms < 0.01, rms
    # Anti-windup: after the saturated accelerations and decelerations the
    # speed goes past the new reference by less than 2 % of 15 m/s.
    assert max(b for b in beyond if b is not None) < 0.3, beyond
    assert d.vehicle.get("speed") == 0.0 and d.c.get("halted") and d.c.get("brake.command") == 1.0
    d.free()


def test_the_pfn_is_charged_ahead_of_the_weapon_event_and_between_its_shots():
    c = Slave(fmu_named("HybridController"), "controller").initialize({"battery.soc": 0.7})
    pfn = Slave(fmu_named("PulseFormingNetwork"), "pfn").initialize()
    weapon = Slave(fmu_named("PulsedWeapon"), "weapon").initialize()
    shots, t = [], 0.0
    trigger_at = 10.0
    peak_bus_w, peak_soc = 0.0, 0.0
    while t < 60.0 - 1e-9:
        trigger = abs(t - trigger_at) < H / 2
        weapon.set({"trigger": trigger})
        c.set({"pfn.soc": pfn.get("soc"), "weapon.trigger": trigger})
        pfn.set({"charge.current": c.get("pfn.charge.current"), "fire": weapon.get("shot.fire")})
        peak_bus_w = max(peak_bus_w, pfn.get("bus.current") * pfn.get("bus.voltage"))
        for p in (weapon, c, pfn):
            p.step(H)
        t += H
        peak_soc = max(peak_soc, pfn.get("soc"))
        if pfn.get("shot.energy") > 0:
            shots.append((round(t, 6), pfn.get("shot.energy")))
    print("shots (t, J):", shots, f"peak bus power {peak_bus_w:.0f} W, peak soc {peak_soc:.5f}")
    assert len(shots) == 5
    # Every shot of the 8 s sequence finds the PFN charged to pfn.socStop at least.
    assert all(e >= 0.995 * 2.0e6 for _, e in shots), shots
    assert peak_soc <= 1.0 and not pfn.get("overcharged")
    assert peak_bus_w <= 400.0e3 * 1.02
    for p in (c, pfn, weapon):
        p.free()


def test_the_energy_manager_cranks_the_engine_and_holds_it_on_its_speed_line():
    e_u, g_u = fmu_named("EngineSpeedOut"), fmu_named("PmsmScalable")
    c = Slave(fmu_named("HybridController"), "controller").initialize({"pfn.soc": 1.0, "battery.soc": 0.55})
    engine = Slave(e_u, "engine").initialize({"speedInitial": 0.0})
    w_rated = start(e_u, "ratedSpeed")
    generator = Slave(g_u, "generator").initialize(
        {"ratedTorque": start(e_u, "ratedPower") / w_rated, "ratedSpeed": w_rated, "maxSpeed": 3 * w_rated})
    t, log = 0.0, []
    while t < 20.0 - 1e-9:
        c.set({"engine.shaft.speed": engine.get("shaft.speed")})
        engine.set({"on": c.get("engine.on"), "throttle": c.get("engine.throttle")})
        generator.set({"shaft.speed": engine.get("shaft.speed"), "torque.command": c.get("generator.torque.command")})
        engine.set({"shaft.torque": generator.get("shaft.torque")})
        log.append((t, engine.get("shaft.speed"), c.get("engine.speed.command"), c.get("engine.power.command"),
                    -generator.get("shaft.torque") * engine.get("shaft.speed")))
        for p in (c, engine, generator):
            p.step(H)
        t += H
    # Cranked from rest: the generator motors it first.
    assert any(row[4] < 0 for row in log[:50])
    _, w, w_cmd, p_cmd, p_shaft = log[-1]
    print(f"after 20 s: speed {w:.2f} rad/s (command {w_cmd:.2f}), power {p_shaft:.0f} W (command {p_cmd:.0f})")
    # soc 0.55 is below the band: the demand (0) plus the full charging power, 60 kW.
    assert p_cmd == pytest.approx(60.0e3, rel=1e-12)
    assert w == pytest.approx(w_cmd, rel=2e-3)
    assert p_shaft == pytest.approx(p_cmd, rel=0.01)
    for p in (c, engine, generator):
        p.free()


def test_controller_bad_parameters_are_refused_naming_them():
    c = fmu_named("HybridController")
    for values, text in [({"soc.low": 0.9}, '"soc.low"'), ({"pfn.taperTime": 0.0}, '"pfn.taperTime"'),
                         ({"driver.naturalFrequency": 0.0}, '"driver.naturalFrequency"')]:
        s = Slave(c)
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.set(values)
        with pytest.raises(Exception):
            s.fmu.exitInitializationMode()
        assert text in s.log.text(), s.log.text()
        s.fmu.freeInstance()
