"""The thermal library (seed section 6) through fmpy: energy balances to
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

from fmi_harness import DIST, Slave, unpack


def fmu(name):
    path = DIST / f"{name}.fmu"
    if not path.exists():
        pytest.skip(f"{path} is not built")
    return unpack(path)


def start(u, name):
    return float(u.var[name].start)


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
    u = fmu("Radiator")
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
    """Radiator 1's air outlet is radiator 2's air inlet (seed section 6: stacked arrangements)."""
    u = fmu("Radiator")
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
    u = fmu("Radiator")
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
    refused(fmu("Radiator"), {name: value}, text)


def test_radiator_reverse_flow_is_an_error_naming_the_input():
    s = Slave(fmu("Radiator")).initialize()
    s.set({"coolant.massFlow": -0.5})
    with pytest.raises(FMICallException):
        s.step(0.1)
    assert '"coolant.massFlow" = -0.5: is negative' in s.log.text()
    s.fmu.freeInstance()
