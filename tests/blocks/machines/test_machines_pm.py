"""The steady-state PM machine, its four stator-flux-orientation controllers
and the Controlled Converter through fmpy: each controller's commands go
through ControlledConverter into PmsmDq, wired as a master would (one FMU
instance each, values passed by name), and the machine's answer is checked
against the command and against closed forms written here independently of
the Rust code.

Sources: Krause, Wasynczuk, Sudhoff, "Analysis of Electric Machinery and
Drive Systems", 2nd ed. (2002), sections 3.3 and 7.2 (steady-state PM
machine in the rotor frame: vqs = rs iqs + we (Ld ids + lm),
vds = rs ids - we Lq iqs, Te = 3/2 (P/2)(lm iqs + (Ld - Lq) ids iqs),
P = 3/2 (vqs iqs + vds ids)); the Modelica Standard Library's
SM_PermanentMagnet example (nominal point); space-vector PWM's linear range
V_dc / sqrt(3) (Mohan, Undeland, Robbins, "Power Electronics", 2003)."""

import math
import random

import pytest

from helpers import DIST, Slave, chains, unpack

RPM = math.pi / 30
CONTROLLERS = ["PmSfoTorque", "PmSfoTorqueFw", "PmSfoDcCurrent", "PmSfoDcCurrentFw"]
IDENTIFIERS = ["PmsmDq", "ControlledConverter", *CONTROLLERS]


@pytest.fixture(scope="module")
def fmus():
    return {name: unpack(DIST / f"{name}.fmu") for name in IDENTIFIERS}


@pytest.fixture
def chain(fmus):
    """Controller -> ControlledConverter -> PmsmDq, each a fresh instance."""
    yield from chains(fmus, "PmsmDq")


def test_every_identifier_is_in_dist():
    assert [n for n in IDENTIFIERS if not (DIST / f"{n}.fmu").exists()] == []


def test_machine_and_controllers_share_the_constants_and_defaults(fmus):
    names = ["poles", "statorResistance", "inductanceD", "inductanceQ", "magnetFlux"]
    machine = fmus["PmsmDq"].var
    for c in CONTROLLERS:
        for n in names:
            assert fmus[c].var[n].start == machine[n].start, (c, n)
            assert fmus[c].var[n].unit == machine[n].unit, (c, n)
    for c in ["PmSfoDcCurrent", "PmSfoDcCurrentFw"]:
        assert fmus[c].var["converterEfficiency"].start == fmus["ControlledConverter"].var["efficiency"].start
    for c in ["PmSfoTorqueFw", "PmSfoDcCurrentFw"]:
        assert fmus[c].var["modulationMax"].start == fmus["ControlledConverter"].var["modulationMax"].start


def test_pmsm_dq_meets_the_closed_form_and_balances_power_with_random_constants(fmus):
    rng = random.Random(7)
    for _ in range(40):
        p = {"poles": 2 * rng.randint(1, 6), "statorResistance": rng.uniform(0.005, 0.2),
             "inductanceD": rng.uniform(1e-4, 5e-3), "inductanceQ": rng.uniform(1e-4, 5e-3),
             "magnetFlux": rng.uniform(0.02, 0.5)}
        vq, vd, w = rng.uniform(-200, 400), rng.uniform(-200, 200), rng.uniform(-200, 700)
        m = Slave(fmus["PmsmDq"]).initialize({**p, "vqs": vq, "vds": vd, "shaft.speed": w})
        iq, id_ = m.get("iqs"), m.get("ids")
        we = p["poles"] / 2 * w
        rs, ld, lq, lm = p["statorResistance"], p["inductanceD"], p["inductanceQ"], p["magnetFlux"]
        assert rs * iq + we * (ld * id_ + lm) == pytest.approx(vq, rel=1e-9, abs=1e-9)
        assert rs * id_ - we * lq * iq == pytest.approx(vd, rel=1e-9, abs=1e-9)
        te = 1.5 * p["poles"] / 2 * (lm * iq + (ld - lq) * id_ * iq)
        assert m.get("shaft.torque") == pytest.approx(te, rel=1e-9, abs=1e-9)
        assert m.get("power.electric") == pytest.approx(1.5 * (vq * iq + vd * id_), rel=1e-12, abs=1e-9)
        balance = m.get("shaft.torque") * w + m.get("power.loss")
        assert m.get("power.electric") == pytest.approx(balance, rel=1e-9, abs=1e-9)
        m.free()


def test_the_msl_permanent_magnet_machine_at_its_nominal_point(fmus):
    # MSL SM_PermanentMagnet: 2 pole pairs, Rs 0.03 Ohm, Xd = Xq = 0.4 Ohm at
    # 50 Hz, 112.3 V rms open circuit per phase at 1500 rpm; nominal
    # Id = -53.5 A, Iq = 84.6 A rms: 181.4 N.m, 100 V, pf 0.98, 28.5 kW.
    we = 2 * math.pi * 50
    l, lm = 0.4 / we, 112.3 * math.sqrt(2) / we
    iq, id_ = 84.6 * math.sqrt(2), -53.5 * math.sqrt(2)
    vq = 0.03 * iq + we * (l * id_ + lm)
    vd = 0.03 * id_ - we * l * iq
    m = Slave(fmus["PmsmDq"]).initialize({"poles": 4, "statorResistance": 0.03, "inductanceD": l,
                                          "inductanceQ": l, "magnetFlux": lm, "vqs": vq, "vds": vd,
                                          "shaft.speed": 1500 * RPM})
    assert m.get("iqs") == pytest.approx(iq, rel=1e-12)
    assert round(m.get("shaft.torque"), 1) == 181.4
    v_rms = math.hypot(vq, vd) / math.sqrt(2)
    assert round(v_rms) == 100
    pf = m.get("power.electric") / (3 * v_rms * math.hypot(iq, id_) / math.sqrt(2))
    assert round(pf, 2) == 0.98
    assert round(m.get("shaft.torque") * 1500 * RPM / 1e3, 1) == 28.5
    m.free()


@pytest.mark.parametrize("controller", ["PmSfoTorque", "PmSfoTorqueFw"])
def test_the_torque_controllers_give_the_commanded_torque(chain, controller):
    ch = chain(controller)
    for t, rpm in [(477.0, 2800), (-300.0, 2000), (120.0, 500), (10.0, 0)]:
        ch.run(rpm * RPM, **{"torque.command": t})
        assert not ch.k.get("saturated")
        assert ch.m.get("shaft.torque") == pytest.approx(t, rel=1e-9)
        assert ch.m.get("ids") == pytest.approx(0.0, abs=1e-9)


def test_flux_weakening_holds_the_voltage_limit_and_rated_power_to_top_speed(chain):
    ch = chain("PmSfoTorqueFw")
    v_limit = 0.95 * 600 / math.sqrt(3)
    for rpm in [3500, 5000, 7000, 9000]:
        w = rpm * RPM
        for t in [150e3 / w, -150e3 / w]:
            ch.run(w, **{"torque.command": t})
            assert ch.c.get("fluxWeakening") and not ch.c.get("torque.limited")
            assert not ch.k.get("saturated")
            assert math.hypot(ch.k.get("vqs"), ch.k.get("vds")) == pytest.approx(v_limit, rel=1e-9)
            assert ch.m.get("shaft.torque") == pytest.approx(t, rel=1e-9)
            assert ch.m.get("ids") < 0
    # Past what the limit allows: the largest torque, flagged, at the limit.
    ch.run(9000 * RPM, **{"torque.command": 800.0})
    assert ch.c.get("torque.limited")
    assert 150e3 / (9000 * RPM) < ch.m.get("shaft.torque") < 800.0
    # Without flux weakening the same command saturates the converter and falls short.
    plain = chain("PmSfoTorque")
    plain.run(6000 * RPM, **{"torque.command": 150e3 / (6000 * RPM)})
    assert plain.k.get("saturated")
    assert plain.m.get("shaft.torque") < 150e3 / (6000 * RPM)


@pytest.mark.parametrize("controller", ["PmSfoDcCurrent", "PmSfoDcCurrentFw"])
def test_the_dc_current_controllers_draw_the_commanded_current(chain, controller):
    ch = chain(controller)
    cases = [(150.0, 2000), (-120.0, 2500), (30.0, 300)]
    if controller.endswith("Fw"):
        cases += [(240.0, 6000), (-200.0, 8500)]
    for i, rpm in cases:
        ch.run(rpm * RPM, **{"busCurrent.command": i})
        assert not ch.c.get("current.limited")
        assert not ch.k.get("saturated")
        assert ch.k.get("bus.current") == pytest.approx(i, rel=1e-9)
        assert ch.m.get("shaft.torque") == pytest.approx(ch.c.get("torque.equivalent"), rel=1e-9)


def test_zero_bus_voltage_and_unreachable_commands_are_flagged_never_nan(chain):
    ch = chain("PmSfoDcCurrentFw")
    ch.run(3000 * RPM, bus_voltage=0.0, **{"busCurrent.command": 100.0})
    assert ch.c.get("current.limited")
    assert all(math.isfinite(ch.c.get(n)) for n in ["vqs.command", "vds.command", "torque.equivalent"])
    assert ch.k.get("bus.current") == 0.0
    ch2 = chain("PmSfoDcCurrent")
    ch2.run(1.0, **{"busCurrent.command": -800.0})
    assert ch2.c.get("current.limited")
    assert -800.0 < ch2.k.get("bus.current") < 0.0
