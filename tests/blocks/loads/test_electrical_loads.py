"""Electrical couplings and loads (IMPACT summary section 7) through fmpy:
DcDcConverter, AcAcConverter, DcDumpResistor, AcDumpResistor,
FilterCapacitor, against balances and closed forms written here
independently of the Rust code.

Sources of the expected values: conservation of energy across a lossy
two-port with the efficiency applied in the direction of flow (IMPACT summary
section 7); P = V I on a DC bus and P = sqrt(3) V_LL I_L at unity power
factor (Grainger and Stevenson, "Power System Analysis", 1994, section
2.9); the averaged chopper I = D V / R; Joule's law P = 3 I^2 R in a wye
load; the solution of C dv/dt = -i - v/R for a held current,
v(t) = -i R + (v0 + i R) exp(-t / (R C))."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from helpers import DIST, Slave, start, unpack

IDENTIFIERS = ["DcDcConverter", "AcAcConverter", "DcDumpResistor", "AcDumpResistor", "FilterCapacitor"]
SQRT3 = math.sqrt(3.0)
BALANCE = 1e-9  # relative tolerance of the power balances


@pytest.fixture(scope="module")
def fmus():
    return {name: unpack(DIST / f"{name}.fmu") for name in IDENTIFIERS}


def test_every_identifier_is_in_dist():
    assert [n for n in IDENTIFIERS if not (DIST / f"{n}.fmu").exists()] == []


@pytest.mark.parametrize("name", IDENTIFIERS)
def test_every_required_port_and_parameter_is_declared(fmus, name):
    required = {
        "DcDcConverter": {"input": ["power.command", "high.voltage", "low.voltage"],
                          "output": ["high.current", "low.current", "power.loss"], "parameter": ["efficiency"]},
        "AcAcConverter": {"input": ["power.command", "high.voltage", "low.voltage"],
                          "output": ["high.current", "low.current", "power.loss"], "parameter": ["efficiency"]},
        "DcDumpResistor": {"input": ["current.command", "bus.voltage"],
                           "output": ["bus.current", "dutyCycle", "power"], "parameter": ["resistance"]},
        "AcDumpResistor": {"input": ["current.command", "voltage"], "output": ["current", "power"],
                           "parameter": ["resistance"]},
        "FilterCapacitor": {"input": ["bus.current"], "output": ["bus.voltage"],
                            "parameter": ["capacitance", "resistance", "voltageInitial"]},
    }[name]
    u = fmus[name]
    for causality, names in required.items():
        for n in names:
            assert u.var[n].causality == causality and u.var[n].type == "Real", n
    # The first input is a Real (the generic tests set it).
    assert u.variables("input")[0].name == required["input"][0]


# --- The converters ---------------------------------------------------------------

CONVERTERS = [("DcDcConverter", 1.0), ("AcAcConverter", SQRT3)]


def expected_two_bus(p, eta, vh, vl, k):
    """(high.current, low.current, power.loss) for power.command p, P = k V I."""
    if p > 0:
        from_high, into_low = p, eta * p
    else:
        from_high, into_low = eta * p, p
    return from_high / (k * vh), -into_low / (k * vl), from_high - into_low


@pytest.mark.parametrize("name,k", CONVERTERS)
def test_converter_defaults_are_the_notional_buses(fmus, name, k):
    u = fmus[name]
    if name == "DcDcConverter":
        assert (start(u, "high.voltage"), start(u, "low.voltage")) == (600.0, 28.0)
    else:
        assert (start(u, "high.voltage"), start(u, "low.voltage")) == (400.0, 208.0)
    assert 0.0 < start(u, "efficiency") <= 1.0


@pytest.mark.parametrize("name,k", CONVERTERS)
def test_converters_balance_in_equals_out_plus_loss_at_every_step_in_both_directions(fmus, slaves, name, k):
    u = fmus[name]
    eta = 0.88
    s = slaves(u, {"efficiency": eta})
    h = 0.01
    for n in range(200):
        # A power command sweeping through both directions, bus voltages wandering.
        p = 40e3 * math.sin(0.07 * n) + (0.0 if n % 17 else 1e-3)
        vh = start(u, "high.voltage") * (1 + 0.1 * math.sin(0.13 * n))
        vl = start(u, "low.voltage") * (1 + 0.05 * math.cos(0.11 * n))
        s.set({"power.command": p, "high.voltage": vh, "low.voltage": vl})
        s.step(h)
        ih, il, loss = s.get("high.current"), s.get("low.current"), s.get("power.loss")
        # in = out + loss at the terminals
        assert abs(k * vh * ih + k * vl * il - loss) <= BALANCE * max(abs(p), 1e-300), n
        e_ih, e_il, e_loss = expected_two_bus(p, eta, vh, vl, k)
        assert ih == pytest.approx(e_ih, rel=BALANCE)
        assert il == pytest.approx(e_il, rel=BALANCE)
        assert loss == pytest.approx((1 - eta) * abs(p), rel=BALANCE) and loss >= 0
        # The sending bus draws (positive), the receiving bus is fed (negative).
        assert ih * p >= 0 and il * p <= 0
        assert not s.get("blocked")


@pytest.mark.parametrize("name,k", CONVERTERS)
def test_a_dead_bus_moves_no_power_says_so_once_and_never_gives_nan(fmus, slaves, name, k):
    u = fmus[name]
    s = slaves(u, {"power.command": 5000.0})
    s.set({"low.voltage": 0.0})
    s.step(0.01)
    assert s.get("blocked")
    assert [s.get(n) for n in ("high.current", "low.current", "power.loss")] == [0.0, 0.0, 0.0]
    s.step(0.01, 3)
    warnings = [m for m in s.log.messages if m[2] == "logStatusWarning"]
    assert len(warnings) == 1, s.log.messages
    assert f"{name}: power.command = 5000 W cannot move" in warnings[0][3]
    s.set({"low.voltage": start(u, "low.voltage")})
    s.step(0.01)
    assert not s.get("blocked")
    assert s.get("high.current") == pytest.approx(5000.0 / (k * start(u, "high.voltage")), rel=1e-15)


@pytest.mark.parametrize("name,k", CONVERTERS)
@pytest.mark.parametrize("eta", [0.0, -0.5, 1.0000001])
def test_an_efficiency_outside_0_1_is_refused_naming_it(fmus, name, k, eta):
    s = Slave(fmus[name])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    try:
        with pytest.raises(FMICallException):
            s.set({"efficiency": eta})
            s.fmu.exitInitializationMode()
        assert '"efficiency"' in s.log.text(), s.log.text()
    finally:
        s.fmu.freeInstance()


# --- The dump resistors ------------------------------------------------------------


def test_dc_dump_resistor_draws_the_request_up_to_v_over_r_at_duty_cycle_1(fmus, slaves):
    u = fmus["DcDumpResistor"]
    r = start(u, "resistance")
    s = slaves(u)
    v = 600.0
    limit = v / r
    for i in [0.0, 10.0, 0.5 * limit, 0.999 * limit, limit, 1.5 * limit, 1e5, -50.0]:
        s.set({"current.command": i, "bus.voltage": v})
        s.step(0.01)
        ib, d, p = s.get("bus.current"), s.get("dutyCycle"), s.get("power")
        assert ib == pytest.approx(min(max(i, 0.0), limit), rel=1e-15)
        assert p == pytest.approx(ib * v, rel=BALANCE)  # P = I V
        assert p == pytest.approx(d * v * v / r, rel=BALANCE, abs=1e-300)  # the averaged chopper
        if i >= limit:
            assert d == 1.0
        elif i > 0:
            assert d == pytest.approx(i * r / v, rel=1e-15) and d < 1
        else:
            assert d == 0.0


def test_dc_dump_resistor_on_a_dead_bus_draws_nothing(fmus, slaves):
    s = slaves(fmus["DcDumpResistor"], {"current.command": 100.0, "bus.voltage": 0.0})
    s.step(0.01)
    assert [s.get("bus.current"), s.get("power"), s.get("dutyCycle")] == [0.0, 0.0, 1.0]


def test_ac_dump_resistor_draws_the_request_up_to_the_phase_voltage_over_r(fmus, slaves):
    u = fmus["AcDumpResistor"]
    r = start(u, "resistance")
    s = slaves(u)
    for v in [start(u, "voltage"), 208.0, 0.0]:
        limit = v / (SQRT3 * r)
        for i in [0.0, 20.0, 0.7 * limit, limit, 2.0 * limit, -10.0]:
            s.set({"current.command": i, "voltage": v})
            s.step(0.01)
            ia, p = s.get("current"), s.get("power")
            assert ia == pytest.approx(min(max(i, 0.0), limit), rel=1e-15, abs=1e-300)
            assert p == pytest.approx(3 * ia * ia * r, rel=BALANCE, abs=1e-300)
            if i >= limit and v > 0:
                # Fully on: P = V_LL^2 / R = sqrt(3) V_LL I at unity power factor.
                assert p == pytest.approx(SQRT3 * v * ia, rel=BALANCE)
                assert p == pytest.approx(v * v / r, rel=BALANCE)


@pytest.mark.parametrize("name", ["DcDumpResistor", "AcDumpResistor"])
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_a_resistance_of_zero_or_less_is_refused_naming_it(fmus, name, bad):
    s = Slave(fmus[name])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    try:
        with pytest.raises(FMICallException):
            s.set({"resistance": bad})
            s.fmu.exitInitializationMode()
        assert '"resistance"' in s.log.text(), s.log.text()
    finally:
        s.fmu.freeInstance()


# --- The filter capacitor ----------------------------------------------------------


def rc(v0, i, t, r, c):
    v_inf = -i * r
    return v_inf + (v0 - v_inf) * math.exp(-t / (r * c))


def test_filter_capacitor_follows_the_closed_form_rc_solution_at_every_step(fmus, slaves):
    c, r, v0 = 3e-3, 1000.0, 600.0
    s = slaves(fmus["FilterCapacitor"], {"capacitance": c, "resistance": r, "voltageInitial": v0})
    assert s.get("bus.voltage") == v0
    h, v, t = 0.005, v0, 0.0
    for n in range(400):
        i = 20.0 * math.sin(0.05 * n) - 5.0  # held over each step
        s.set({"bus.current": i})
        assert s.get("bus.voltage") == pytest.approx(v, rel=BALANCE)  # no feedthrough
        s.step(h)
        v = rc(v, i, h, r, c)
        t += h
        assert s.get("bus.voltage") == pytest.approx(v, rel=BALANCE), n
        assert s.get("energy") == pytest.approx(0.5 * c * v * v, rel=BALANCE)
        assert s.get("power.loss") == pytest.approx(v * v / r, rel=BALANCE)


def test_filter_capacitor_is_exact_for_any_step_size(fmus, slaves):
    start_values = {"capacitance": 0.02, "resistance": 50.0, "voltageInitial": 28.0, "bus.current": -3.0}
    coarse = slaves(fmus["FilterCapacitor"], start_values, "coarse")
    fine = slaves(fmus["FilterCapacitor"], start_values, "fine")
    coarse.step(3.0)
    fine.step(0.001, 3000)
    expected = rc(28.0, -3.0, 3.0, 50.0, 0.02)
    assert coarse.get("bus.voltage") == pytest.approx(expected, rel=1e-12)
    assert fine.get("bus.voltage") == pytest.approx(expected, rel=BALANCE)


def test_filter_capacitor_spins_down_through_its_resistor_by_default(fmus, slaves):
    u = fmus["FilterCapacitor"]
    c, r, v0 = start(u, "capacitance"), start(u, "resistance"), start(u, "voltageInitial")
    assert v0 == 600.0
    s = slaves(u)
    s.step(0.5, 20)
    assert s.get("bus.voltage") == pytest.approx(v0 * math.exp(-10.0 / (r * c)), rel=1e-12)
    assert not [m for m in s.log.messages if m[2] == "logStatusWarning"]


def test_filter_capacitor_warns_once_about_a_step_too_large_for_its_capacitance(fmus, slaves):
    s = slaves(fmus["FilterCapacitor"], {"bus.current": 100.0})
    s.step(0.01, 20)  # 5 mF, 100 A: 200 V per step
    warnings = [m for m in s.log.messages if m[2] == "logStatusWarning"]
    assert len(warnings) == 1, s.log.messages
    text = warnings[0][3]
    assert text.startswith("FilterCapacitor: the step from t = 0 s to t = 0.01 s"), text
    assert "voltageChangeMax = 5%" in text and "reduce the step or raise the capacitance" in text, text
    assert math.isfinite(s.get("bus.voltage"))


def test_filter_capacitor_coupled_to_a_resistive_load_is_stable_below_the_stated_step(fmus, slaves):
    """The load drawing v / R_load, its current held over each step as a
    master passes it: stable below h = 2 tau atanh(R_load / R) (the step the
    warning states), unstable above."""
    c, r, r_load = 1e-3, 10.0, 0.5
    limit = 2 * r * c * math.atanh(r_load / r)
    for h, stable in [(0.9 * limit, True), (1.1 * limit, False)]:
        s = slaves(fmus["FilterCapacitor"], {"capacitance": c, "resistance": r}, f"h{h}")
        for _ in range(150):
            s.set({"bus.current": s.get("bus.voltage") / r_load})
            s.step(h)
        assert (abs(s.get("bus.voltage")) < 600.0) == stable, h
        warned = [m for m in s.log.messages if m[2] == "logStatusWarning"]
        assert len(warned) == 1  # 600 V collapses by more than 5 % per step in both cases
        assert "only below h = " in warned[0][3], warned


@pytest.mark.parametrize("parameter", ["capacitance", "resistance"])
@pytest.mark.parametrize("bad", [0.0, -1e-3])
def test_filter_capacitor_refuses_a_capacitance_or_resistance_of_zero_or_less(fmus, parameter, bad):
    s = Slave(fmus["FilterCapacitor"])
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    try:
        with pytest.raises(FMICallException):
            s.set({parameter: bad})
            s.fmu.exitInitializationMode()
        assert f'"{parameter}"' in s.log.text(), s.log.text()
    finally:
        s.fmu.freeInstance()


def step_integrals(v0, i, h, r, c):
    """(integral of v dt, integral of v^2 dt) over a step of the closed form."""
    tau, v_inf = r * c, -i * r
    a = v0 - v_inf
    decay, decay2 = -math.expm1(-h / tau), -math.expm1(-2 * h / tau)
    return v_inf * h + a * tau * decay, v_inf ** 2 * h + 2 * v_inf * a * tau * decay + a * a * tau / 2 * decay2


def test_a_low_voltage_bus_fed_by_the_dc_dc_converter_conserves_energy(fmus, slaves):
    """The 28 V bus held by a FilterCapacitor, fed by the DcDcConverter from
    the 600 V bus and drained by a DcDumpResistor, each current held over
    its step as a master passes it: the capacitor's stored energy changes by
    what the converter delivered minus what the dump resistor and the
    bleeder took, each the held current times the closed form's integral of
    v over the step, to 1e-9; and the converter drew delivered / eta from
    the 600 V bus."""
    c, r = 0.5, 1000.0
    cap = slaves(fmus["FilterCapacitor"], {"capacitance": c, "resistance": r, "voltageInitial": 28.0}, "cap")
    dcdc = slaves(fmus["DcDcConverter"], {"power.command": 2000.0}, "dcdc")
    dump = slaves(fmus["DcDumpResistor"], {"resistance": 0.5, "current.command": 60.0}, "dump")
    eta = start(fmus["DcDcConverter"], "efficiency")
    h = 0.01
    e0 = cap.get("energy")
    delivered = dumped = bled = drawn_from_600v = 0.0
    for n in range(500):
        v = cap.get("bus.voltage")
        dcdc.set({"low.voltage": v})
        dump.set({"bus.voltage": v})
        i_converter, i_dump = dcdc.get("low.current"), dump.get("bus.current")
        net = i_converter + i_dump
        cap.set({"bus.current": net})
        for block in (cap, dcdc, dump):
            block.step(h)
        integral_v, integral_v2 = step_integrals(v, net, h, r, c)
        delivered += -i_converter * integral_v
        dumped += i_dump * integral_v
        bled += integral_v2 / r
        drawn_from_600v += dcdc.get("high.current") * 600.0 * h
    change = cap.get("energy") - e0
    assert change == pytest.approx(delivered - dumped - bled, rel=BALANCE, abs=BALANCE * delivered)
    assert 20.0 < cap.get("bus.voltage") < 40.0
    # The converter drew 2 kW from the high bus throughout; the low bus got eta of it.
    assert drawn_from_600v == pytest.approx(2000.0 * 500 * h, rel=1e-12)
