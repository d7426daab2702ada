"""Three-phase power electronics and the dynamic bus controller
through fmpy: DiodeRectifier3Ph, PwmInverter, LineCommutatedInverter
(IMPACT summary section 7) and DynamicBusController (IMPACT summary section 3), against
limits, levels, balances and closed forms written here independently of
the Rust code.

Sources of the expected values: the instantaneous three-phase power
va ia + vb ib + vc ic (Krause, Wasynczuk, Sudhoff 2002, section 3.3); the
ideal six-pulse diode bridge (the highest phase's top diode and the
lowest phase's bottom diode conduct, dc voltage max - min); sine PWM's
averaged pole voltage limited to +-Vdc/2; the 180-degree six-step wave,
line-to-neutral levels +-Vdc/3, +-2Vdc/3 and fundamental 2 Vdc / pi
(its Fourier coefficient); a lossy two-port with the efficiency in the
direction of flow (IMPACT summary section 7); a first-order lag's step response
T(t) = Tref + (T0 - Tref) exp(-t / tau); the torque limit
min(torqueMax, powerMax / |w|)."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from helpers import DIST, Slave, unpack

IDENTIFIERS = ["DiodeRectifier3Ph", "PwmInverter", "LineCommutatedInverter", "DynamicBusController"]
SHIFT = 2.0 * math.pi / 3.0
BALANCE = 1e-9  # relative tolerance of the power balance


@pytest.fixture(scope="module")
def fmus():
    return {name: unpack(DIST / f"{name}.fmu") for name in IDENTIFIERS}


def warnings(s):
    return [m for m in s.log.messages if m[2] == "logStatusWarning"]


def p3(va, vb, vc, ia, ib, ic):
    return va * ia + vb * ib + vc * ic


def test_every_identifier_is_in_dist():
    assert [n for n in IDENTIFIERS if not (DIST / f"{n}.fmu").exists()] == []


REQUIRED = {
    "DiodeRectifier3Ph": {"input": ["va", "vb", "vc", "dc.current"], "output": ["dc.voltage", "ia", "ib", "ic"],
                          "parameter": []},
    "PwmInverter": {"input": ["va.reference", "vb.reference", "vc.reference", "ia", "ib", "ic", "bus.voltage"],
                    "output": ["va", "vb", "vc", "bus.current"], "parameter": ["efficiency"]},
    "LineCommutatedInverter": {"input": ["bus.voltage", "frequency", "ia", "ib", "ic"],
                               "output": ["va", "vb", "vc", "angle", "fundamental", "bus.current"], "parameter": []},
    "DynamicBusController": {"input": ["torque.command", "shaft.speed", "bus.voltage"],
                             "output": ["shaft.torque", "bus.current", "power.loss"],
                             "parameter": ["timeConstant", "torqueMax", "powerMax", "efficiency"]},
}


@pytest.mark.parametrize("name", IDENTIFIERS)
def test_every_required_port_and_parameter_is_declared(fmus, name):
    u = fmus[name]
    for causality, names in REQUIRED[name].items():
        for n in names:
            assert u.var[n].causality == causality and u.var[n].type == "Real", n
    # Every required input in its order, and the first a Real (the generic tests set it).
    assert [v.name for v in u.md.modelVariables if v.causality == "input"] == REQUIRED[name]["input"]
    assert u.variables("input")[0].name == REQUIRED[name]["input"][0]
    if name == "PwmInverter":
        assert u.var["saturated"].causality == "output" and u.var["saturated"].type == "Boolean"


# --- DiodeRectifier3Ph ----------------------------------------------------------------


def test_rectifier_gives_max_minus_min_and_routes_the_current_highest_to_lowest_at_every_step(fmus, slaves):
    s = slaves(fmus["DiodeRectifier3Ph"])
    v, h = 325.0, 1e-4
    for n in range(400):
        th = 2 * math.pi * 50.0 * n * h + 0.1
        # A balanced set with a little unbalance and a wandering DC current.
        va, vb, vc = v * math.cos(th), 0.9 * v * math.cos(th - SHIFT), 1.1 * v * math.cos(th + SHIFT)
        i_dc = 80.0 + 40.0 * math.sin(0.05 * n)
        s.set({"va": va, "vb": vb, "vc": vc, "dc.current": i_dc})
        s.step(h)
        volts = [va, vb, vc]
        assert s.get("dc.voltage") == max(volts) - min(volts)
        currents = [s.get("ia"), s.get("ib"), s.get("ic")]
        hi, lo = volts.index(max(volts)), volts.index(min(volts))
        assert currents[hi] == i_dc and currents[lo] == -i_dc
        assert currents[3 - hi - lo] == 0.0
        # AC power in = DC power out, exactly but for rounding.
        p_dc = s.get("dc.voltage") * i_dc
        assert abs(p3(*volts, *currents) - p_dc) <= 1e-12 * max(map(abs, volts)) * i_dc, n
        assert not s.get("blocked")


def test_rectifier_average_is_3_sqrt3_over_pi_of_the_peak(fmus, slaves):
    s = slaves(fmus["DiodeRectifier3Ph"], {"dc.current": 10.0})
    v, n = 100.0, 1200
    total = 0.0
    for k in range(n):
        th = 2 * math.pi * (k + 0.5) / n
        s.set({"va": v * math.cos(th), "vb": v * math.cos(th - SHIFT), "vc": v * math.cos(th + SHIFT)})
        s.step(1e-4)
        total += s.get("dc.voltage")
    assert total / n == pytest.approx(3 * math.sqrt(3) / math.pi * v, rel=1e-5)


def test_rectifier_blocks_a_current_flowing_back_and_says_so_once(fmus, slaves):
    s = slaves(fmus["DiodeRectifier3Ph"], {"va": 300.0, "vb": -100.0, "vc": -200.0, "dc.current": -5.0})
    s.step(0.01, 3)
    assert s.get("blocked")
    assert [s.get(n) for n in ("ia", "ib", "ic")] == [0.0, 0.0, 0.0]
    assert s.get("dc.voltage") == 500.0
    assert len(warnings(s)) == 1 and "would flow back through the diodes" in warnings(s)[0][3]


# --- PwmInverter ----------------------------------------------------------------------


def test_pwm_limits_each_phase_to_half_the_bus_and_balances_at_every_step(fmus, slaves):
    eta = 0.96
    s = slaves(fmus["PwmInverter"], {"efficiency": eta})
    h = 1e-4
    saturated_steps = 0
    for n in range(600):
        th = 2 * math.pi * 60.0 * n * h
        vdc = 600.0 * (1 + 0.1 * math.sin(0.01 * n))
        amp = 380.0 * (0.5 + 0.5 * math.sin(0.004 * n)) + 1.0  # through the limit and back
        refs = [amp * math.cos(th), amp * math.cos(th - SHIFT), amp * math.cos(th + SHIFT)]
        currents = [200.0 * math.cos(th - 0.5), 200.0 * math.cos(th - SHIFT - 0.5), 200.0 * math.cos(th + SHIFT - 0.5)]
        s.set({"va.reference": refs[0], "vb.reference": refs[1], "vc.reference": refs[2],
               "ia": currents[0], "ib": currents[1], "ic": currents[2], "bus.voltage": vdc})
        s.step(h)
        limit = vdc / 2
        applied = [s.get("va"), s.get("vb"), s.get("vc")]
        assert applied == [min(max(r, -limit), limit) for r in refs], n
        assert s.get("saturated") == any(abs(r) > limit for r in refs)
        saturated_steps += s.get("saturated")
        p_ac = p3(*applied, *currents)
        assert p_ac > 0  # a motoring load (power factor cos 0.5)
        assert s.get("power.ac") == pytest.approx(p_ac, rel=1e-12)
        i_bus = s.get("bus.current")
        assert i_bus == pytest.approx(p_ac / (eta * vdc), rel=BALANCE)
        # bus in = AC out + loss
        assert abs(vdc * i_bus - p_ac - s.get("power.loss")) <= BALANCE * p_ac
        assert s.get("power.loss") == pytest.approx((1 / eta - 1) * p_ac, rel=BALANCE)
    assert 0 < saturated_steps < 600
    assert warnings(s) == []


def test_pwm_has_no_rectifier_mode_zero_dc_current_and_one_warning(fmus, slaves):
    s = slaves(fmus["PwmInverter"])
    h = 1e-4
    for n in range(200):
        th = 2 * math.pi * 60.0 * n * h
        phi = 2.6 if n < 150 else 0.3  # the load feeds power back, then motors again
        s.set({"va.reference": 250 * math.cos(th), "vb.reference": 250 * math.cos(th - SHIFT),
               "vc.reference": 250 * math.cos(th + SHIFT), "ia": 100 * math.cos(th - phi),
               "ib": 100 * math.cos(th - SHIFT - phi), "ic": 100 * math.cos(th + SHIFT - phi)})
        s.step(h)
        if n < 150:
            assert s.get("power.ac") < 0 and s.get("feedback.blocked")
            assert s.get("bus.current") == 0.0 and s.get("power.loss") == 0.0
        else:
            assert not s.get("feedback.blocked") and s.get("bus.current") > 0
    w = warnings(s)
    assert len(w) == 1, w
    assert "PwmInverter: the load would feed" in w[0][3] and "no rectifier mode" in w[0][3]


@pytest.mark.parametrize("name", ["PwmInverter", "LineCommutatedInverter", "DynamicBusController"])
@pytest.mark.parametrize("vdc", [0.0, -50.0])
def test_a_dead_bus_is_an_error_through_the_logger_naming_the_value(fmus, slaves, name, vdc):
    s = slaves(fmus[name])
    s.step(0.01)
    s.set({"bus.voltage": vdc})
    outputs = s.outputs()
    assert all(math.isfinite(x) for x in outputs), "never NaN, even before the step refuses"
    with pytest.raises(FMICallException):
        s.step(0.01)
    text = s.log.text()
    assert f'fmi2DoStep: "bus.voltage" = {vdc:g}: ' in text and "above 0 V" in text, text
    assert s.log.messages[-1][2] == "logStatusError"


# --- LineCommutatedInverter -----------------------------------------------------------

LEVELS_A = [2 / 3, 1 / 3, -1 / 3, -2 / 3, -1 / 3, 1 / 3]  # sector k centred on k pi / 3


def expected_sector(turns):
    """The sixth of the period the angle is in; None within 1e-9 of a switching instant."""
    x = 6 * (turns % 1.0) + 0.5
    if abs(x - round(x)) < 1e-9:
        return None
    return int(math.floor(x)) % 6


def test_lci_six_step_levels_switch_where_the_angle_crosses_each_sixth(fmus, slaves):
    vdc, f, h = 600.0, 47.3, 1.3e-4
    s = slaves(fmus["LineCommutatedInverter"], {"bus.voltage": vdc, "frequency": f})
    seen = set()
    for n in range(1, 2001):
        s.step(h)
        t = n * h
        turns = f * t
        assert s.get("angle") == pytest.approx(2 * math.pi * (turns % 1.0), abs=1e-9)
        assert 0.0 <= s.get("angle") < 2 * math.pi
        k = expected_sector(turns)
        if k is None:
            continue
        seen.add(k)
        got = [s.get("va"), s.get("vb"), s.get("vc")]
        # Exactly the levels: b lags a by two sixths, c leads by two.
        assert got == [LEVELS_A[k] * vdc, LEVELS_A[(k + 4) % 6] * vdc, LEVELS_A[(k + 2) % 6] * vdc], (n, k)
        assert sorted(got) in ([-vdc / 3, -vdc / 3, 2 * vdc / 3], [-2 * vdc / 3, vdc / 3, vdc / 3])
        assert s.get("fundamental") == 2 * vdc / math.pi
    assert seen == set(range(6))


def test_lci_switches_on_the_communication_point_where_a_sixth_falls(fmus, slaves):
    # 50 Hz in steps of 1/1200 s: a quarter of a sixth per step; the sixths centred on k pi/3 are crossed at
    # theta = pi/6 + k pi/3, on the 2nd, 6th, 10th ... communication point.
    s = slaves(fmus["LineCommutatedInverter"], {"frequency": 50.0})
    h = 1 / 1200
    va = [s.get("va")]
    for _ in range(48):
        s.step(h)
        va.append(s.get("va"))
    switched = [n for n in range(1, len(va)) if va[n] != va[n - 1]]
    assert switched == list(range(2, 48, 4))
    assert va[0] == va[1] == 400.0 and va[2] == 200.0 and va[6] == -200.0 and va[10] == -400.0


def test_lci_fundamental_is_2_vdc_over_pi(fmus, slaves):
    # The first Fourier coefficient of the sampled va over one period (midpoints of 720 samples of the wave).
    vdc, f, n = 540.0, 50.0, 720
    s = slaves(fmus["LineCommutatedInverter"], {"bus.voltage": vdc, "frequency": f})
    h = 1 / (f * n)
    s.step(h / 2)
    b1 = 0.0
    for k in range(n):
        b1 += s.get("va") * math.cos(s.get("angle"))
        s.step(h)
    b1 *= 2 / n
    assert b1 == pytest.approx(2 * vdc / math.pi, rel=1e-5)
    assert s.get("fundamental") == pytest.approx(2 * vdc / math.pi, rel=1e-15)


def test_lci_draws_the_load_power_through_the_efficiency_both_ways_at_every_step(fmus, slaves):
    u = fmus["LineCommutatedInverter"]
    eta = float(u.var["efficiency"].start)
    s = slaves(u, {"frequency": 60.0})
    h = 1e-4
    for n in range(400):
        th = 2 * math.pi * 60.0 * n * h
        phi = 0.4 if n < 200 else 2.8  # motoring, then the load feeding back (the bus is fed)
        vdc = 600.0 + 30.0 * math.sin(0.02 * n)
        currents = [150 * math.cos(th - phi), 150 * math.cos(th - SHIFT - phi), 150 * math.cos(th + SHIFT - phi)]
        s.set({"bus.voltage": vdc, "ia": currents[0], "ib": currents[1], "ic": currents[2]})
        s.step(h)
        p_ac = p3(s.get("va"), s.get("vb"), s.get("vc"), *currents)
        i_bus = s.get("bus.current")
        expected = p_ac / (eta * vdc) if p_ac > 0 else eta * p_ac / vdc
        assert i_bus == pytest.approx(expected, rel=BALANCE, abs=1e-12)
        assert abs(vdc * i_bus - p_ac - s.get("power.loss")) <= BALANCE * max(abs(p_ac), 1.0)
        assert s.get("power.loss") >= 0


def test_a_six_step_set_rectified_gives_back_the_bus_voltage(fmus, slaves):
    lci = slaves(fmus["LineCommutatedInverter"], {"bus.voltage": 650.0, "frequency": 83.0}, "lci")
    rect = slaves(fmus["DiodeRectifier3Ph"], {"dc.current": 20.0}, "rectifier")
    for _ in range(300):
        lci.step(1e-4)
        rect.set({"va": lci.get("va"), "vb": lci.get("vb"), "vc": lci.get("vc")})
        rect.step(1e-4)
        # max - min of the six-step levels is 2/3 + 1/3 of the bus in every sixth.
        assert rect.get("dc.voltage") == pytest.approx(650.0, rel=1e-15)


def test_lci_negative_frequency_is_an_error_naming_it(fmus, slaves):
    s = slaves(fmus["LineCommutatedInverter"], {"frequency": -5.0})
    with pytest.raises(FMICallException):
        s.step(0.01)
    assert 'fmi2DoStep: "frequency" = -5: must be >= 0' in s.log.text(), s.log.text()


# --- DynamicBusController -------------------------------------------------------------


def torque_limit(torque_max, power_max, w):
    return min(torque_max, power_max / abs(w)) if w != 0 else torque_max


def test_controller_lag_follows_its_closed_form_and_the_bus_current_its_balance(fmus, slaves):
    u = fmus["DynamicBusController"]
    tau, eta = 4e-3, 0.9
    s = slaves(u, {"timeConstant": tau, "efficiency": eta, "integrator.maxStep": tau / 200,
                   "torque.command": 250.0, "shaft.speed": 200.0})
    h = 5e-4
    t0, torque0, reference = 0.0, 0.0, 250.0
    for n in range(1, 161):
        if n == 81:
            # A new command (regenerating): the lag restarts from where it is.
            s.set({"torque.command": -180.0})
            t0, torque0, reference = (n - 1) * h, s.get("shaft.torque"), -180.0
        s.step(h)
        t = n * h
        expected = reference + (torque0 - reference) * math.exp(-(t - t0) / tau)
        torque = s.get("shaft.torque")
        assert torque == pytest.approx(expected, abs=1e-9 * 250.0), n
        p = torque * 200.0
        expected_current = p / (eta * 600.0) if p > 0 else eta * p / 600.0
        assert s.get("bus.current") == pytest.approx(expected_current, rel=BALANCE)
        assert abs(600.0 * s.get("bus.current") - p - s.get("power.loss")) <= BALANCE * abs(p)
        assert s.get("power.loss") >= 0


@pytest.mark.parametrize("speed", [0.0, 150.0, 314.0, 500.0, -900.0])
def test_controller_limits_are_torque_max_and_power_max_exactly(fmus, slaves, speed):
    u = fmus["DynamicBusController"]
    torque_max, power_max = float(u.var["torqueMax"].start), float(u.var["powerMax"].start)
    s = slaves(u, {"torque.command": 5000.0, "shaft.speed": speed})
    limit = torque_limit(torque_max, power_max, speed)
    for _ in range(100):
        s.step(0.01)
        assert abs(s.get("shaft.torque")) <= limit
        assert abs(s.get("shaft.torque") * speed) <= power_max * (1 + 1e-15)
    assert s.get("shaft.torque") == pytest.approx(limit, rel=1e-14)
    assert s.get("torque.limited")
    s.set({"torque.command": -5000.0})
    s.step(0.01, 100)
    assert s.get("shaft.torque") == pytest.approx(-limit, rel=1e-14)


def test_controller_defaults_are_the_notional_traction_motor(fmus):
    u = fmus["DynamicBusController"]
    start = {n: float(u.var[n].start) for n in ("torqueMax", "powerMax", "bus.voltage")}
    # 150 kW at the 3000 rpm base speed of crates/machines/src/pm.rs, on the 600 V bus.
    assert start["powerMax"] == 150e3 and start["bus.voltage"] == 600.0
    assert start["torqueMax"] == pytest.approx(150e3 / (3000 * 2 * math.pi / 60), rel=1e-12)


def test_controller_a_rising_speed_brings_the_torque_down_to_the_power_limit_at_once(fmus, slaves):
    s = slaves(fmus["DynamicBusController"], {"torque.command": 1000.0, "shaft.speed": 100.0})
    s.step(0.01, 20)
    s.set({"shaft.speed": 600.0})
    s.step(0.01)
    assert s.get("shaft.torque") == 150e3 / 600.0
    assert s.get("shaft.torque") * 600.0 == pytest.approx(150e3, rel=1e-15)


@pytest.mark.parametrize("values, message", [
    ({"timeConstant": 0.0}, 'parameter "timeConstant" = 0 is invalid'),
    ({"torqueMax": 0.0}, 'parameter "torqueMax" = 0 is invalid'),
    ({"powerMax": 0.0}, 'parameter "powerMax" = 0 is invalid'),
    ({"efficiency": 0.0}, 'parameter "efficiency" = 0 is invalid'),
    ({"integrator.maxStep": 0.02}, 'parameter "integrator.maxStep" = 0.02 is invalid: too large for the lag'),
])
def test_controller_bad_parameters_are_refused_naming_them(fmus, values, message):
    s = Slave(fmus["DynamicBusController"])
    with pytest.raises(FMICallException):
        s.initialize(values)
    assert message in s.log.text(), s.log.text()
    s.free()


@pytest.mark.parametrize("name", ["PwmInverter", "LineCommutatedInverter"])
def test_inverter_bad_efficiency_is_refused_naming_it(fmus, name):
    s = Slave(fmus[name])
    with pytest.raises(FMICallException):
        s.initialize({"efficiency": 0.0})
    assert 'parameter "efficiency" = 0 is invalid' in s.log.text(), s.log.text()
    s.free()
