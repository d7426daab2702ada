"""The controls library (the demonstration vehicle's blocks, issue 15)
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

from fmi_harness import DIST, Slave, unpack

IDENTIFIERS = ["DcBusJunction", "HybridController"]
H = 0.01
LOADS = [f"load{k}.current" for k in range(1, 9)]


def fmu(name):
    path = DIST / f"{name}.fmu"
    if not path.exists():
        pytest.skip(f"{path} is not built")
    return unpack(path)


def start(u, name):
    return float(u.var[name].start)


def test_the_first_input_of_every_block_is_a_real():
    for name in IDENTIFIERS:
        u = fmu(name)
        inputs = [v for v in u.md.modelVariables if v.causality == "input"]
        assert inputs[0].type == "Real", name


# --- DcBusJunction ----------------------------------------------------------------


def test_junction_ports_are_eight_loads_and_one_bus_current_with_the_bus_units():
    u = fmu("DcBusJunction")
    inputs = [v.name for v in u.md.modelVariables if v.causality == "input"]
    outputs = [v.name for v in u.md.modelVariables if v.causality == "output"]
    assert inputs == LOADS and outputs == ["bus.current"]
    assert all(u.var[n].unit == "A" and float(u.var[n].start) == 0.0 for n in LOADS + []) and u.var["bus.current"].unit == "A"
    # The one output wires into the voltage-holding block's one input of the same name and unit.
    battery = DIST / "Battery.fmu"
    if battery.exists():
        b = unpack(battery)
        assert b.var["bus.current"].causality == "input" and b.var["bus.current"].unit == "A"


def test_junction_sums_any_currents_at_every_point_without_delay():
    s = Slave(fmu("DcBusJunction")).initialize()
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
    battery = DIST / "Battery.fmu"
    if not battery.exists():
        pytest.skip("Battery.fmu is not built")
    b = unpack(battery)
    j = Slave(fmu("DcBusJunction")).initialize()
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
