"""The thermal library (IMPACT summary section 6) through fmpy: energy balances to
1e-9 (the radiator's coolant loss is its air's gain; the solid-to-liquid
exchanger at steady state gives the coolant all the heat put into the
solid; the sump against its closed form for constant flows), two radiators
stacked, zero flow as a defined limit, and bad input.

Sources of the expected values: Incropera, DeWitt, Bergman, Lavine,
Fundamentals of Heat and Mass Transfer, 6th ed.: eqs. 11.18/11.19 (stream
energy balances), table 11.3 eq. 11.32 (cross-flow, both unmixed), eq. 8.42b
(isothermal wall, T_out = T_s - (T_s - T_in) exp(-hA / (m cp))), eq. 8.60
(Dittus-Boelter Nu = 0.023 Re^0.8 Pr^0.4); mass and energy balance of a
perfectly mixed control volume."""

import json
import math
import pathlib

import pytest
from fmpy.fmi1 import FMICallException

from helpers import Slave, fmu_named, interp, start


def refused(u, values, text, at="init"):
    """Setting these values (or leaving initialization with them) is an error containing text."""
    s = Slave(u)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.set(values)
        s.fmu.exitInitializationMode()
    assert text in s.log.text(), s.log.text()
    s.fmu.freeInstance()


# --- Radiator ---------------------------------------------------------------


def effectiveness_unmixed(ntu, cr):
    """Incropera table 11.3, eq. 11.32, written independently."""
    return 1.0 - math.exp((1.0 / cr) * ntu ** 0.22 * (math.exp(-cr * ntu ** 0.78) - 1.0))


OPERATING_POINTS = [
    # coolant flow, air flow, coolant in, air in
    (3.0, 8.0, 368.15, 308.15),
    (0.4, 10.0, 360.0, 300.0),
    (5.0, 2.0, 340.0, 320.0),
    (2.0, 2.0 * 4180.0 / 1007.0, 355.0, 295.0),  # Cr = 1
    (1.0, 6.0, 300.0, 330.0),  # air the hotter: heat flows into the coolant
]


def test_radiator_coolant_loss_equals_air_gain_and_follows_epsilon_ntu():
    u = fmu_named("Radiator")
    ha, cpc, cpa = start(u, "hA"), start(u, "coolant.specificHeat"), start(u, "air.specificHeat")
    s = Slave(u).initialize()
    for mc, ma, tc, ta in OPERATING_POINTS:
        s.set({"coolant.massFlow": mc, "air.massFlow": ma, "coolant.inletTemperature": tc, "air.inletTemperature": ta})
        s.step(0.1)
        q = s.get("heat")
        loss = mc * cpc * (tc - s.get("coolant.outletTemperature"))
        gain = ma * cpa * (s.get("air.outletTemperature") - ta)
        assert loss == pytest.approx(q, rel=1e-9)
        assert gain == pytest.approx(q, rel=1e-9)
        cmin, cmax = min(mc * cpc, ma * cpa), max(mc * cpc, ma * cpa)
        eps = effectiveness_unmixed(ha / cmin, cmin / cmax)
        assert q == pytest.approx(eps * cmin * (tc - ta), rel=1e-12)
        assert s.get("effectiveness") == pytest.approx(eps, rel=1e-12)
        assert (s.get("coolant.massFlowOut"), s.get("air.massFlowOut")) == (mc, ma)
    s.free()


def test_two_radiators_stacked_in_the_air_stream():
    """Radiator 1's air outlet is radiator 2's air inlet (IMPACT summary section 6: stacked arrangements)."""
    u = fmu_named("Radiator")
    cpc, cpa = start(u, "coolant.specificHeat"), start(u, "air.specificHeat")
    upstream = Slave(u, name="charge-air cooler").initialize({"hA": 2500.0})
    downstream = Slave(u, name="main radiator").initialize()
    air_in, air_flow = 303.15, 7.5
    loops = [(1.2, 345.0), (3.0, 368.15)]  # (coolant flow, coolant inlet) of each radiator
    for k in range(20):
        upstream.set({"air.inletTemperature": air_in, "air.massFlow": air_flow,
                      "coolant.massFlow": loops[0][0], "coolant.inletTemperature": loops[0][1] + k})
        upstream.step(0.1)
        downstream.set({"air.inletTemperature": upstream.get("air.outletTemperature"),
                        "air.massFlow": upstream.get("air.massFlowOut"),
                        "coolant.massFlow": loops[1][0], "coolant.inletTemperature": loops[1][1]})
        downstream.step(0.1)
        q1, q2 = upstream.get("heat"), downstream.get("heat")
        # Each radiator balances, and the air carries away the sum.
        air_out = downstream.get("air.outletTemperature")
        assert air_flow * cpa * (air_out - air_in) == pytest.approx(q1 + q2, rel=1e-9)
        assert loops[1][0] * cpc * (loops[1][1] - downstream.get("coolant.outletTemperature")) == pytest.approx(q2, rel=1e-9)
        assert downstream.get("air.massFlowOut") == air_flow
        # The downstream radiator sees warmer air, so it rejects less than it would alone.
        assert upstream.get("air.outletTemperature") > air_in
    alone = Slave(u, name="alone").initialize({"air.inletTemperature": air_in, "air.massFlow": air_flow})
    alone.step(0.1)
    assert alone.get("heat") > q2
    for s in (upstream, downstream, alone):
        s.free()


def test_radiator_zero_flows_are_a_defined_limit():
    u = fmu_named("Radiator")
    s = Slave(u).initialize({"coolant.massFlow": 0.0})
    s.step(0.1)
    assert s.get("heat") == 0.0
    assert s.get("coolant.outletTemperature") == start(u, "air.inletTemperature")
    assert s.get("air.outletTemperature") == start(u, "air.inletTemperature")
    s.set({"coolant.massFlow": 3.0, "air.massFlow": 0.0})
    s.step(0.1)
    assert s.get("heat") == 0.0
    assert s.get("air.outletTemperature") == start(u, "coolant.inletTemperature")
    s.set({"coolant.massFlow": 0.0})
    s.step(0.1)
    assert (s.get("heat"), s.get("coolant.outletTemperature")) == (0.0, start(u, "coolant.inletTemperature"))
    assert all(math.isfinite(x) for x in s.outputs())
    s.free()


@pytest.mark.parametrize("name, value, text", [
    ("hA", -1.0, '"hA" set to -1: outside its range'),
    ("coolant.specificHeat", -4180.0, '"coolant.specificHeat" set to -4180: outside its range'),
    ("air.specificHeat", 0.0, '"air.specificHeat" = 0 is invalid'),
])
def test_radiator_bad_parameters_are_refused_naming_them(name, value, text):
    refused(fmu_named("Radiator"), {name: value}, text)


def test_radiator_reverse_flow_is_an_error_naming_the_input():
    s = Slave(fmu_named("Radiator")).initialize()
    s.set({"coolant.massFlow": -0.5})
    with pytest.raises(FMICallException):
        s.step(0.1)
    assert '"coolant.massFlow" = -0.5: is negative' in s.log.text()
    s.fmu.freeInstance()


# --- SolidLiquidHx ----------------------------------------------------------


def hx_convection(u, solid_k, inlet_k, flow, table):
    """hA, heat to the coolant, outlet temperature and pressure drop, written independently: Dittus-Boelter
    scaling (Incropera eq. 8.60) with the viscosity at the bulk mean temperature (once corrected from the
    inlet), isothermal wall (eq. 8.42b), Blasius pressure drop (eqs. 8.20b, 8.22a)."""
    ha_ref, m_ref, t_ref, dp_ref, cp = (start(u, n) for n in (
        "hA.reference", "massFlow.reference", "temperature.reference", "pressureDrop.reference",
        "coolant.specificHeat"))
    mu = lambda t: interp(table["temperature"], table["viscosity"], t)
    mean = inlet_k
    for _ in range(2):
        ratio = mu(mean) / mu(t_ref)
        ha = ha_ref * (flow / m_ref) ** 0.8 * ratio ** -0.4
        eps = 1 - math.exp(-ha / (flow * cp))
        outlet = inlet_k + eps * (solid_k - inlet_k)
        q = eps * flow * cp * (solid_k - inlet_k)
        dp = dp_ref * (flow / m_ref) ** 1.75 * ratio ** 0.25
        mean = 0.5 * (inlet_k + outlet)
    return ha, q, outlet, dp


def test_hx_at_steady_state_gives_the_coolant_all_the_heat_put_into_the_solid():
    u = fmu_named("SolidLiquidHx")
    table = json.loads(pathlib.Path(u.directory, "resources", u.var["viscosityFile"].start).read_text())
    cp = start(u, "coolant.specificHeat")
    for heat, inlet, flow in [(5000.0, 333.15, 0.5), (12000.0, 318.15, 0.9), (2000.0, 350.0, 0.2)]:
        s = Slave(u).initialize({"heat": heat, "coolant.inletTemperature": inlet, "coolant.massFlow": flow})
        s.step(5.0, 1200)  # 6000 s, some 80 time constants
        q = s.get("heat.toCoolant")
        assert q == pytest.approx(heat, rel=1e-9)
        # The coolant's gain is the heat it takes (at every instant, by construction).
        assert flow * cp * (s.get("coolant.outletTemperature") - inlet) == pytest.approx(q, rel=1e-12)
        ha, q_ind, outlet, dp = hx_convection(u, s.get("solid.temperature"), inlet, flow, table)
        assert s.get("hA") == pytest.approx(ha, rel=1e-12)
        assert q == pytest.approx(q_ind, rel=1e-12)
        assert s.get("coolant.outletTemperature") == pytest.approx(outlet, rel=1e-14)
        assert s.get("coolant.pressureDrop") == pytest.approx(dp, rel=1e-12)
        s.free()


def test_hx_with_a_constant_viscosity_follows_the_lumped_closed_form(tmp_path):
    flat = tmp_path / "flat_viscosity.json"
    flat.write_text(json.dumps({"temperature": [250.0, 450.0], "viscosity": [8e-4, 8e-4]}))
    u = fmu_named("SolidLiquidHx")
    cs, ha, m, cp, heat, tin, t0 = 30000.0, 1200.0, 0.4, 4180.0, 6000.0, 325.0, 300.0
    s = Slave(u).initialize({"viscosityFile": str(flat), "solid.heatCapacity": cs, "hA.reference": ha,
                             "massFlow.reference": m, "coolant.massFlow": m, "heat": heat,
                             "coolant.inletTemperature": tin, "solid.temperatureInitial": t0,
                             "integrator.maxStep": 0.25})
    k = (1 - math.exp(-ha / (m * cp))) * m * cp
    t_inf = tin + heat / k
    h = 1.0
    for n in range(1, 301):
        s.step(h)
        assert s.get("solid.temperature") == pytest.approx(t_inf + (t0 - t_inf) * math.exp(-k * n * h / cs), rel=1e-11)
    # The calibration point, then Dittus-Boelter and Blasius scaling with the flow alone.
    assert s.get("hA") == pytest.approx(ha, rel=1e-15)
    assert s.get("coolant.pressureDrop") == pytest.approx(start(u, "pressureDrop.reference"), rel=1e-15)
    for factor in (0.25, 2.0, 3.0):
        s.set({"coolant.massFlow": factor * m})
        s.step(h)
        assert s.get("hA") == pytest.approx(ha * factor ** 0.8, rel=1e-14)
        assert s.get("coolant.pressureDrop") == pytest.approx(start(u, "pressureDrop.reference") * factor ** 1.75,
                                                              rel=1e-14)
    s.free()


def test_hx_zero_flow_removes_nothing():
    u = fmu_named("SolidLiquidHx")
    cs, heat = start(u, "solid.heatCapacity"), start(u, "heat")
    s = Slave(u).initialize({"coolant.massFlow": 0.0})
    s.step(1.0, 20)
    assert (s.get("heat.toCoolant"), s.get("coolant.pressureDrop"), s.get("hA")) == (0.0, 0.0, 0.0)
    assert s.get("solid.temperature") == pytest.approx(start(u, "solid.temperatureInitial") + heat * 20 / cs, rel=1e-13)
    assert s.get("coolant.outletTemperature") == s.get("solid.temperature")
    s.free()


@pytest.mark.parametrize("name, value, text", [
    ("solid.heatCapacity", -75000.0, '"solid.heatCapacity" set to -75000: outside its range'),
    ("solid.heatCapacity", 0.0, '"solid.heatCapacity" = 0 is invalid'),
    ("coolant.specificHeat", -1.0, '"coolant.specificHeat" set to -1: outside its range'),
    ("massFlow.reference", 0.0, '"massFlow.reference" = 0 is invalid'),
    ("hA.reference", -10.0, '"hA.reference" set to -10: outside its range'),
])
def test_hx_bad_parameters_are_refused_naming_them(name, value, text):
    refused(fmu_named("SolidLiquidHx"), {name: value}, text)


@pytest.mark.parametrize("text, expected", [
    ('{"temperature": [300, 350], "viscosity": [0.001]}', '"viscosity" has 1 values for 2 points of "temperature"'),
    ('{"temperature": [300, 350], "viscosity": [0.001, 0]}', '"viscosity[1]" = 0 Pa.s: a viscosity is > 0'),
    ('{"temperature": [300, 350], "viscosity": [0.001, ', "malformed JSON"),
    ('{"temperature": [300, 350]}', "missing field `viscosity`"),
])
def test_hx_bad_viscosity_file_is_an_error_naming_the_file_and_the_fault(tmp_path, text, expected):
    path = tmp_path / "bad_viscosity.json"
    path.write_text(text)
    refused(fmu_named("SolidLiquidHx"), {"viscosityFile": str(path)}, f'table file "{path}": ')
    refused(fmu_named("SolidLiquidHx"), {"viscosityFile": str(path)}, expected)
    refused(fmu_named("SolidLiquidHx"), {"viscosityFile": "no_such_viscosity.json"}, "cannot be read")


# --- InsulatedSump ----------------------------------------------------------


def sump_closed_form(m0, t0, in1, temp1, in2, temp2, out, t):
    """Perfectly mixed volume, constant flows, written independently: m = m0 + (in - out) t and
    T_mix - T = (T_mix - T0) (m / m0)^(-in / (in - out)) (exp(-in t / m0) for in = out)."""
    inflow = in1 + in2
    t_mix = (in1 * temp1 + in2 * temp2) / inflow
    net = inflow - out
    m = m0 + net * t
    decay = math.exp(-inflow * t / m0) if net == 0 else (m / m0) ** (-inflow / net)
    return m, t_mix - (t_mix - t0) * decay


def simpson(f, a, b, n=20000):
    h = (b - a) / n
    return h / 3 * (f(a) + f(b) + sum((4 if k % 2 else 2) * f(a + k * h) for k in range(1, n)))


@pytest.mark.parametrize("flows", [
    # loop1 in, T1, loop1 out, loop2 in, T2, loop2 out
    (0.5, 353.15, 0.5, 0.3, 323.15, 0.3),   # level holds
    (0.9, 360.0, 0.2, 0.4, 310.0, 0.3),     # filling
    (0.2, 365.0, 0.6, 0.1, 300.0, 0.3),     # draining
])
def test_sump_with_constant_flows_follows_its_closed_form_and_balances_energy(flows):
    u = fmu_named("InsulatedSump")
    in1, temp1, out1, in2, temp2, out2 = flows
    m0, t0, cp = start(u, "massInitial"), start(u, "temperatureInitial"), start(u, "specificHeat")
    rho, area = start(u, "density"), start(u, "area")
    s = Slave(u).initialize({"loop1.massFlowIn": in1, "loop1.inletTemperature": temp1, "loop1.massFlowOut": out1,
                             "loop2.massFlowIn": in2, "loop2.inletTemperature": temp2, "loop2.massFlowOut": out2})
    e0 = s.get("energy")
    assert e0 == pytest.approx(m0 * cp * t0, rel=1e-15)
    h = 0.5
    for n in range(1, 121):
        s.step(h)
        m, temp = sump_closed_form(m0, t0, in1, temp1, in2, temp2, out1 + out2, n * h)
        assert s.get("mass") == pytest.approx(m, rel=1e-12)
        assert s.get("temperature") == pytest.approx(temp, rel=1e-12)
        assert s.get("level") == pytest.approx(m / (rho * area), rel=1e-12)
    # First law over the 60 s: E - E0 = cp (sum m_in T_in t - m_out int T dt).
    t_end = 120 * h
    outflow_heat = (out1 + out2) * simpson(
        lambda t: sump_closed_form(m0, t0, in1, temp1, in2, temp2, out1 + out2, t)[1], 0.0, t_end)
    expected = cp * ((in1 * temp1 + in2 * temp2) * t_end - outflow_heat)
    assert s.get("energy") - e0 == pytest.approx(expected, rel=1e-9)
    s.free()


def test_sump_that_runs_dry_is_held_at_empty_with_a_warning():
    u = fmu_named("InsulatedSump")
    s = Slave(u).initialize({"massInitial": 6.0, "loop1.massFlowOut": 1.1})
    warned = []
    for k in range(20):
        s.step(1.0)
        assert s.get("mass") >= 0.0
        warned.append(any(m[1] == 1 for m in s.log.messages))
    # Out 1.4, in 0.8: empty at 6 / 0.6 = 10 s.
    assert s.get("mass") == 0.0 and s.get("level") == 0.0 and s.get("dry")
    assert s.get("temperature") == pytest.approx((0.5 * 353.15 + 0.3 * 323.15) / 0.8, rel=1e-14)
    warnings = [m for m in s.log.messages if m[1] == 1]
    assert len(warnings) == 1, s.log.messages
    assert "the sump ran dry at t = 10 s" in warnings[0][3] and warnings[0][2] == "logStatusWarning"
    assert all(math.isfinite(x) for x in s.outputs())
    s.free()


@pytest.mark.parametrize("name, value, text", [
    ("massInitial", -1.0, '"massInitial" set to -1: outside its range'),
    ("area", -0.2, '"area" set to -0.2: outside its range'),
    ("area", 0.0, '"area" = 0 is invalid'),
    ("specificHeat", -4180.0, '"specificHeat" set to -4180: outside its range'),
    ("density", 0.0, '"density" = 0 is invalid'),
])
def test_sump_bad_parameters_are_refused_naming_them(name, value, text):
    refused(fmu_named("InsulatedSump"), {name: value}, text)


def test_a_motor_loop_closes_through_exchanger_radiator_and_sump():
    """SolidLiquidHx -> Radiator -> InsulatedSump -> back to SolidLiquidHx, one loop at 0.5 kg/s: at steady
    state the radiator rejects the motor's heat and every block balances."""
    hx = Slave(fmu_named("SolidLiquidHx"), name="motor").initialize({"heat": 8000.0})
    rad = Slave(fmu_named("Radiator"), name="radiator").initialize({"coolant.massFlow": 0.5, "hA": 1500.0})
    sump = Slave(fmu_named("InsulatedSump"), name="sump").initialize(
        {"loop1.massFlowIn": 0.5, "loop1.massFlowOut": 0.5, "loop2.massFlowIn": 0.0, "loop2.massFlowOut": 0.0})
    h = 2.0
    for _ in range(3000):
        hx.set({"coolant.inletTemperature": sump.get("temperature"), "coolant.massFlow": 0.5})
        rad.set({"coolant.inletTemperature": hx.get("coolant.outletTemperature")})
        sump.set({"loop1.inletTemperature": rad.get("coolant.outletTemperature")})
        for s in (hx, rad, sump):
            s.step(h)
    assert hx.get("heat.toCoolant") == pytest.approx(8000.0, rel=1e-6)
    assert rad.get("heat") == pytest.approx(8000.0, rel=1e-6)
    assert sump.get("mass") == start(fmu_named("InsulatedSump"), "massInitial")
    for s in (hx, rad, sump):
        s.free()
