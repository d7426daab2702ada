"""The steady-state induction machine and its four controllers (rotor flux
orientation and global maximum torque per ampere, each commanded by torque
or by DC current) through fmpy: each controller's commands go through
ControlledConverter into InductionDq, wired as a master would (one FMU
instance each, values passed by name, omegaE from the controller to the
machine), and the machine's answer is checked against the command and
against closed forms written here independently of the Rust code.

Sources: Krause, Wasynczuk, Sudhoff, "Analysis of Electric Machinery and
Drive Systems" (the symmetrical induction machine in the synchronously
rotating frame, steady state: vqs = rs iqs + we lds, vds = rs ids - we lqs,
0 = rr iqr + (we - wr) ldr, 0 = rr idr - (we - wr) lqr; in phasors
F = fq - j fd: Vs = (rs + j we Ls) Is + j we Lm Ir,
0 = j ws Lm Is + (rr + j ws Lr) Ir; Te = 3/2 (P/2) Lm (iqs idr - ids iqr);
P = 3/2 (vqs iqs + vds ids)); rotor field orientation (lqr = 0) and the
greatest torque per ampere at the slip frequency rr / Lr (linear
magnetics; Wasynczuk, Sudhoff et al., IEEE Trans. Energy Conversion 13(2),
1998); the Modelica Standard Library's AIM_SquirrelCage (example
IM_SquirrelCage, nominal point)."""

import cmath
import math
import random

import pytest

from helpers import DIST, Slave, chains, start, unpack

RPM = math.pi / 30
TORQUE = ["ImRfoTorque", "ImGmtaTorque"]
DC_CURRENT = ["ImRfoDcCurrent", "ImGmtaDcCurrent"]
CONTROLLERS = TORQUE + DC_CURRENT
IDENTIFIERS = ["InductionDq", "ControlledConverter", *CONTROLLERS]
CONSTANTS = ["poles", "statorResistance", "rotorResistance", "statorLeakageInductance", "rotorLeakageInductance",
             "magnetizingInductance"]
COMMANDS = ["vqs.command", "vds.command", "omegaE", "iqs.command", "ids.command"]
V_LIMIT = 0.95 * 600 / math.sqrt(3)


@pytest.fixture(scope="module")
def fmus():
    return {name: unpack(DIST / f"{name}.fmu") for name in IDENTIFIERS}


@pytest.fixture
def chain(fmus):
    """Controller -> ControlledConverter -> InductionDq, each a fresh instance."""
    yield from chains(fmus, "InductionDq")


def phasors(p, vq, vd, we, w):
    """The machine's steady state in phasors, independently of the Rust LU."""
    lm = p["magnetizingInductance"]
    ls, lr = p["statorLeakageInductance"] + lm, p["rotorLeakageInductance"] + lm
    ws = we - p["poles"] / 2 * w
    rotor = complex(p["rotorResistance"], ws * lr)
    i_s = complex(vq, -vd) / (complex(p["statorResistance"], we * ls) + we * ws * lm * lm / rotor)
    i_r = -1j * ws * lm * i_s / rotor
    return i_s, i_r


def test_every_identifier_is_in_dist():
    assert [n for n in IDENTIFIERS if not (DIST / f"{n}.fmu").exists()] == []


def test_machine_and_controllers_share_the_constants_and_defaults(fmus):
    machine = fmus["InductionDq"].var
    for c in CONTROLLERS:
        for n in CONSTANTS:
            assert fmus[c].var[n].start == machine[n].start, (c, n)
            assert fmus[c].var[n].unit == machine[n].unit, (c, n)
        assert fmus[c].md.modelVariables[0].type == "Real"
    for c in DC_CURRENT:
        assert fmus[c].var["converterEfficiency"].start == fmus["ControlledConverter"].var["efficiency"].start
    assert fmus["ImRfoTorque"].var["rotorFlux"].start == fmus["ImRfoDcCurrent"].var["rotorFlux"].start


def test_induction_dq_meets_the_closed_form_and_balances_power_with_random_constants(fmus):
    rng = random.Random(11)
    for _ in range(60):
        lm = rng.uniform(5e-4, 2e-2)
        p = {"poles": 2 * rng.randint(1, 6), "statorResistance": rng.uniform(0.002, 0.3),
             "rotorResistance": rng.uniform(0.002, 0.3), "statorLeakageInductance": lm * rng.uniform(0.01, 0.1),
             "rotorLeakageInductance": lm * rng.uniform(0.01, 0.1), "magnetizingInductance": lm}
        we = rng.uniform(-400, 1000)
        w = we / (p["poles"] / 2) * rng.uniform(0.8, 1.2)
        vq, vd = rng.uniform(-200, 400), rng.uniform(-200, 200)
        m = Slave(fmus["InductionDq"]).initialize({**p, "vqs": vq, "vds": vd, "omegaE": we, "shaft.speed": w})
        i_s, i_r = phasors(p, vq, vd, we, w)
        scale = max(abs(i_s), abs(i_r))
        for name, expected in [("iqs", i_s.real), ("ids", -i_s.imag), ("iqr", i_r.real), ("idr", -i_r.imag)]:
            assert m.get(name) == pytest.approx(expected, abs=1e-9 * scale), name
        iqs, ids, iqr, idr = (m.get(n) for n in ["iqs", "ids", "iqr", "idr"])
        te = 1.5 * p["poles"] / 2 * lm * (iqs * idr - ids * iqr)
        assert m.get("shaft.torque") == pytest.approx(te, rel=1e-12, abs=1e-12)
        assert m.get("slip") == pytest.approx((we - p["poles"] / 2 * w) / we, rel=1e-12, abs=1e-15)
        pe = m.get("power.electric")
        assert pe == pytest.approx(1.5 * (vq * iqs + vd * ids), rel=1e-12)
        loss = 1.5 * p["statorResistance"] * (iqs ** 2 + ids ** 2) + 1.5 * p["rotorResistance"] * (iqr ** 2 + idr ** 2)
        assert m.get("power.loss") == pytest.approx(loss, rel=1e-12)
        assert pe == pytest.approx(m.get("shaft.torque") * w + m.get("power.loss"), rel=1e-9)
        m.free()


def test_the_msl_squirrel_cage_machine_at_its_nominal_point(fmus):
    # MSL AIM_SquirrelCage (example IM_SquirrelCage): 2 pole pairs, Rs 0.03,
    # Rr 0.04 Ohm, Xs = Xr = 3 Ohm at 50 Hz, sigma 0.0667 (Xm = Xs sqrt(1 -
    # sigma)), 100 V rms per phase, 50 Hz, 1440.45 rpm: 161.4 N.m, 100 A, pf 0.875.
    we = 2 * math.pi * 50
    sigma = 0.0667
    lm = 3 * math.sqrt(1 - sigma) / we
    leak = 3 * (1 - math.sqrt(1 - sigma)) / we
    m = Slave(fmus["InductionDq"]).initialize({
        "poles": 4, "statorResistance": 0.03, "rotorResistance": 0.04, "statorLeakageInductance": leak,
        "rotorLeakageInductance": leak, "magnetizingInductance": lm, "vqs": 100 * math.sqrt(2), "vds": 0.0,
        "omegaE": we, "shaft.speed": 1440.45 * RPM})
    m.step(0.01)
    assert round(m.get("shaft.torque"), 1) == 161.4
    i_rms = math.hypot(m.get("iqs"), m.get("ids")) / math.sqrt(2)
    assert round(i_rms, 1) == 100.0
    assert round(m.get("power.electric") / (3 * 100 * i_rms), 3) == 0.875
    m.free()


@pytest.mark.parametrize("controller", TORQUE)
@pytest.mark.parametrize("step", [None, 0.01])
def test_the_torque_controllers_give_the_commanded_torque(chain, controller, step):
    ch = chain(controller)
    for t, rpm in [(477.5, 2000), (-477.5, 2000), (250.0, 2900), (120.0, 500), (10.0, 0), (-200.0, -1500), (0.0, 1000)]:
        ch.run(rpm * RPM, step=step, **{"torque.command": t})
        assert not ch.k.get("saturated"), (t, rpm)
        assert ch.m.get("shaft.torque") == pytest.approx(t, rel=1e-9, abs=1e-9)
        assert ch.m.get("iqs") == pytest.approx(ch.c.get("iqs.command"), rel=1e-9, abs=1e-9)
        assert ch.m.get("ids") == pytest.approx(ch.c.get("ids.command"), rel=1e-9, abs=1e-9)
        assert ch.m.get("idr") == pytest.approx(0.0, abs=1e-9)


def test_rotor_flux_orientation_holds_the_rotor_flux_on_the_d_axis(chain, fmus):
    u = fmus["ImRfoTorque"]
    lm, llr = start(u, "magnetizingInductance"), start(u, "rotorLeakageInductance")
    for flux in [0.2, 0.45, 0.6]:
        ch = chain("ImRfoTorque", rotorFlux=flux)
        for t in [-300.0, 50.0, 400.0]:
            ch.run(1500 * RPM, **{"torque.command": t})
            assert (lm + llr) * ch.m.get("idr") + lm * ch.m.get("ids") == pytest.approx(flux, rel=1e-12)
            assert (lm + llr) * ch.m.get("iqr") + lm * ch.m.get("iqs") == pytest.approx(0.0, abs=1e-12)
            assert ch.m.get("shaft.torque") == pytest.approx(t, rel=1e-9)


def stator_current_at_slip(fmus, torque, ws, speed):
    """|is| InductionDq needs for `torque` at slip frequency `ws`: a trial
    stator current Is = 1 A in a frame at wr + ws (its voltages from the
    phasor equations), read back from the machine, scaled by sqrt(T / T1)."""
    u = fmus["InductionDq"]
    p = {n: start(u, n) for n in CONSTANTS}
    lm = p["magnetizingInductance"]
    ls, lr = p["statorLeakageInductance"] + lm, p["rotorLeakageInductance"] + lm
    we = p["poles"] / 2 * speed + ws
    i_r = -1j * ws * lm / complex(p["rotorResistance"], ws * lr)
    v = complex(p["statorResistance"], we * ls) + 1j * we * lm * i_r
    m = Slave(u).initialize({"vqs": v.real, "vds": -v.imag, "omegaE": we, "shaft.speed": speed})
    is1, t1 = math.hypot(m.get("iqs"), m.get("ids")), m.get("shaft.torque")
    m.free()
    return is1 * math.sqrt(torque / t1)


def test_gmta_takes_the_least_stator_current_over_a_scan_of_slip(chain, fmus):
    u = fmus["ImGmtaTorque"]
    lr = start(u, "magnetizingInductance") + start(u, "rotorLeakageInductance")
    optimum = start(u, "rotorResistance") / lr
    ch = chain("ImGmtaTorque")
    for t, rpm in [(477.5, 1500), (60.0, 4000)]:
        ch.run(rpm * RPM, **{"torque.command": t})
        gmta = ch.stator_current()
        assert ch.m.get("shaft.torque") == pytest.approx(t, rel=1e-9)
        scan = [stator_current_at_slip(fmus, t, optimum * 10 ** (-1.5 + 3 * k / 60), rpm * RPM) for k in range(61)]
        assert min(scan) >= gmta * (1 - 1e-12)
        assert min(scan) == pytest.approx(gmta, rel=1e-9)  # k = 30 is the optimum itself
        assert scan[0] > 2 * gmta and scan[-1] > 2 * gmta


def test_gmta_never_takes_more_stator_current_than_rfo_at_the_same_torque(chain):
    for flux in [0.15, 0.45, 0.8]:
        rfo = chain("ImRfoTorque", rotorFlux=flux)
        gmta = chain("ImGmtaTorque")
        for t in [-400.0, 5.0, 100.0, 300.0, 477.5]:
            rfo.run(1000 * RPM, **{"torque.command": t})
            gmta.run(1000 * RPM, **{"torque.command": t})
            assert rfo.m.get("shaft.torque") == pytest.approx(gmta.m.get("shaft.torque"), rel=1e-9)
            assert gmta.stator_current() <= rfo.stator_current() * (1 + 1e-12), (flux, t)


@pytest.mark.parametrize("controller", DC_CURRENT)
@pytest.mark.parametrize("step", [None, 0.01])
def test_the_dc_current_controllers_draw_the_commanded_current(chain, controller, step):
    ch = chain(controller)
    for i, rpm in [(120.0, 1500), (-100.0, 1500), (30.0, 300), (5.0, 0), (120.0, -1500), (-60.0, -1500)]:
        ch.run(rpm * RPM, step=step, **{"busCurrent.command": i})
        assert not ch.c.get("current.limited"), (i, rpm)
        assert not ch.k.get("saturated"), (i, rpm)
        assert ch.k.get("bus.current") == pytest.approx(i, rel=1e-9)
        assert ch.m.get("shaft.torque") == pytest.approx(ch.c.get("torque.equivalent"), rel=1e-9)


@pytest.mark.parametrize("controller", DC_CURRENT)
def test_a_dead_bus_and_unreachable_commands_are_flagged_never_nan(chain, controller):
    ch = chain(controller)
    ch.run(3000 * RPM, bus_voltage=0.0, **{"busCurrent.command": 100.0})
    assert ch.c.get("current.limited")
    assert all(math.isfinite(ch.c.get(n)) for n in [*COMMANDS, "torque.equivalent"])
    assert ch.k.get("bus.current") == 0.0
    # Far more current back than the machine can give at 1 rad/s: the nearest it can, flagged.
    ch.run(1.0, **{"busCurrent.command": -500.0})
    assert ch.c.get("current.limited")
    assert -500.0 < ch.k.get("bus.current")
    assert all(math.isfinite(ch.c.get(n)) for n in [*COMMANDS, "torque.equivalent"])


def test_beyond_the_voltage_limit_the_converter_saturates_and_the_torque_falls_short(chain):
    ch = chain("ImRfoTorque")
    ch.run(9000 * RPM, **{"torque.command": 477.5})
    assert ch.k.get("saturated")
    assert math.hypot(ch.k.get("vqs"), ch.k.get("vds")) == pytest.approx(V_LIMIT, rel=1e-12)
    assert math.isfinite(ch.m.get("shaft.torque")) and ch.m.get("shaft.torque") < 477.5


@pytest.mark.parametrize("identifier", ["InductionDq", *CONTROLLERS])
@pytest.mark.parametrize("name,value", [("poles", 0), ("poles", 3), ("statorResistance", 0.0),
                                        ("rotorResistance", 0.0), ("statorLeakageInductance", 0.0),
                                        ("rotorLeakageInductance", 0.0), ("magnetizingInductance", 0.0)])
def test_bad_constants_are_refused_naming_the_parameter(fmus, identifier, name, value):
    s = Slave(fmus[identifier])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    with pytest.raises(Exception):
        s.set({name: value})
        s.fmu.exitInitializationMode()
    assert f'"{name}"' in s.log.text(), s.log.text()
    s.fmu.freeInstance()
