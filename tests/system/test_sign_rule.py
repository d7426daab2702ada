"""One sign rule for every shaft port (docs/conventions.md): a torque on a
port is the torque applied to the receiving block's shaft, positive in the
direction of positive speed. So a generator loading an engine and a
bearing braking a flywheel are wired output to input with no sign change,
and the physics comes out right.

Sources: Newton's second law for rotation (J dw/dt = sum of the torques on
the shaft); the flywheel's exact solution for a torque held over a
communication step, J dw/dt = T - c w: w(t+h) = w e^(-c h / J) +
(T / c)(1 - e^(-c h / J))."""

import math

import pytest

from helpers import DIST, Slave, unpack

RPM = math.pi / 30


@pytest.fixture(scope="module")
def fmus():
    names = ["EngineSpeedOut", "PmsmScalable", "Flywheel", "RollerBearing", "Windage"]
    missing = [n for n in names if not (DIST / f"{n}.fmu").exists()]
    assert missing == []
    return {n: unpack(DIST / f"{n}.fmu") for n in names}


def test_a_generator_loads_an_engine_with_no_sign_change(fmus):
    engine = Slave(fmus["EngineSpeedOut"], "engine").initialize({"throttle": 0.6, "throttleInitial": 0.6})
    generator = Slave(fmus["PmsmScalable"], "generator").initialize({"torque.command": -400.0})
    inertia = float(fmus["EngineSpeedOut"].var["inertia"].start)
    h = 0.01
    for _ in range(4000):
        # The connections, exactly as a master makes them: speed to the generator, its torque back.
        generator.set({"shaft.speed": engine.get("shaft.speed")})
        torque_on_engine = generator.get("shaft.torque")
        engine.set({"shaft.torque": torque_on_engine})
        engine.step(h)
        # Newton's second law on the engine's shaft, with the generator's torque as it came.
        balance = engine.get("torque") - engine.get("drag.torque") + torque_on_engine
        if engine.get("shaft.speed") > 0:
            assert inertia * engine.get("der(shaft.speed)") == pytest.approx(balance, rel=1e-12, abs=1e-9)
    # The generator brakes the engine to a steady speed, where the developed
    # torque carries the drag and the generator's 400 N.m...
    w = engine.get("shaft.speed")
    assert torque_on_engine == pytest.approx(-400.0, rel=1e-12)
    assert abs(engine.get("der(shaft.speed)")) < 1e-6
    assert engine.get("torque") - engine.get("drag.torque") == pytest.approx(400.0, rel=1e-6)
    # ... and the power flows engine -> generator -> bus: the bus current is negative (fed).
    generator.set({"shaft.speed": w})
    assert generator.get("power.electric") < 0 and generator.get("bus.current") < 0
    assert -generator.get("power.electric") < 400.0 * w  # the generator's losses
    # Unloaded, the same engine runs faster: the generator's torque did brake it.
    free = Slave(fmus["EngineSpeedOut"], "free").initialize({"throttle": 0.6, "throttleInitial": 0.6})
    free.step(h, 4000)
    assert free.get("shaft.speed") > w
    for s in (engine, generator, free):
        s.free()


def test_a_bearing_brakes_a_flywheel_with_no_sign_change(fmus):
    u = fmus["Flywheel"]
    inertia, c = float(u.var["inertia"].start), float(u.var["viscousDrag"].start)
    w0, h = 500.0, 0.01
    flywheel = Slave(u, "flywheel").initialize({"speedInitial": w0})
    bearing = Slave(fmus["RollerBearing"], "bearing").initialize()
    w_exact = w0
    for _ in range(500):
        bearing.set({"shaft.speed": flywheel.get("shaft.speed")})
        t_bearing = bearing.get("shaft.torque")
        assert t_bearing < 0  # a drag on a forward-turning shaft
        flywheel.set({"shaft.torque": t_bearing})
        flywheel.step(h)
        # The exact solution for the held bearing torque over the step.
        decay = math.exp(-c * h / inertia)
        w_exact = w_exact * decay + t_bearing / c * (1 - decay)
        assert flywheel.get("shaft.speed") == pytest.approx(w_exact, rel=1e-9)
    assert flywheel.get("shaft.speed") < w0
    flywheel.free()
    bearing.free()


def test_windage_and_bearing_torques_add_on_one_shaft(fmus):
    # Two drags on one shaft: their torques (both negative) simply add.
    windage = Slave(fmus["Windage"]).initialize({"shaft.speed": 800.0})
    bearing = Slave(fmus["RollerBearing"]).initialize({"shaft.speed": 800.0})
    total = windage.get("shaft.torque") + bearing.get("shaft.torque")
    assert total < 0
    assert -total * 800.0 == pytest.approx(windage.get("power.loss") + bearing.get("power.loss"), rel=1e-14)
    windage.free()
    bearing.free()
