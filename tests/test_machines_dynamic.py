"""The three-phase blocks of the Machines library through fmpy: Park's
transformation and its inverse (AbcToQd0, Qd0ToAbc), the balanced source
(VoltageSource3Ph) and the dynamic induction machine (InductionDynamic),
wired as a master would (one FMU instance each, values passed by name).

Sources: Krause, Wasynczuk, Sudhoff, "Analysis of Electric Machinery and
Drive Systems", 2nd ed. (2002): section 3.3 (q = 2/3 [a cos θ + b cos(θ -
2π/3) + c cos(θ + 2π/3)], d = 2/3 [a sin θ + ...], zero = (a + b + c)/3, and
its inverse), chapter 4 (the symmetrical induction machine: flux linkages
as states in an arbitrary reference frame); the Modelica Standard
Library's AIM_SquirrelCage data and its direct-on-line example (100 V rms,
50 Hz, a quadratic load of 161.4 N.m at 1440.45 rpm, load inertia
0.29 kg.m2)."""

import math
import random

import pytest
from fmpy.fmi1 import FMICallException

from fmi_harness import DIST, Slave, unpack

TAU = 2 * math.pi
IDENTIFIERS = ["AbcToQd0", "Qd0ToAbc", "VoltageSource3Ph"]


@pytest.fixture(scope="module")
def fmus():
    return {name: unpack(DIST / f"{name}.fmu") for name in IDENTIFIERS if (DIST / f"{name}.fmu").exists()}


def test_every_identifier_is_in_dist():
    assert [n for n in IDENTIFIERS if not (DIST / f"{n}.fmu").exists()] == []


def park(a, b, c, theta):
    """Krause section 3.3, written out with the shifted angles' own cosines."""
    k = 2 / 3
    q = k * (a * math.cos(theta) + b * math.cos(theta - TAU / 3) + c * math.cos(theta + TAU / 3))
    d = k * (a * math.sin(theta) + b * math.sin(theta - TAU / 3) + c * math.sin(theta + TAU / 3))
    return q, d, (a + b + c) / 3


def test_abc_to_qd0_then_qd0_to_abc_is_the_identity(fmus):
    forward = Slave(fmus["AbcToQd0"], "forward").initialize()
    inverse = Slave(fmus["Qd0ToAbc"], "inverse").initialize()
    rng = random.Random(3)
    for _ in range(500):
        abc = {n: rng.uniform(-400, 400) for n in "abc"}
        theta = rng.uniform(-50, 50)
        forward.set({**abc, "angle": theta})
        qd0 = {n: forward.get(n) for n in ["q", "d", "zero"]}
        q, d, z = park(abc["a"], abc["b"], abc["c"], theta)
        assert (qd0["q"], qd0["d"], qd0["zero"]) == pytest.approx((q, d, z), abs=1e-12 * 400)
        inverse.set({**qd0, "angle": theta})
        for n in "abc":
            assert inverse.get(n) == pytest.approx(abc[n], rel=1e-12, abs=1e-12 * 400), n
        # And the other way round: qd0 -> abc -> qd0.
        inverse.set({"q": abc["a"], "d": abc["b"], "zero": abc["c"], "angle": theta})
        forward.set({n: inverse.get(n) for n in "abc"} | {"angle": theta})
        for n, expected in zip(["q", "d", "zero"], [abc["a"], abc["b"], abc["c"]]):
            assert forward.get(n) == pytest.approx(expected, rel=1e-12, abs=1e-12 * 400), n
    forward.free()
    inverse.free()


def test_a_balanced_set_is_q_equal_to_the_amplitude_at_its_angle(fmus):
    source = Slave(fmus["VoltageSource3Ph"], "source").initialize({"amplitude": 325.0, "frequency": 60.0,
                                                                 "phase": 0.4})
    forward = Slave(fmus["AbcToQd0"], "forward").initialize()
    for _ in range(400):
        source.step(1e-4)
        forward.set({"a": source.get("va"), "b": source.get("vb"), "c": source.get("vc"),
                     "angle": source.get("angle")})
        assert forward.get("q") == pytest.approx(325.0, rel=1e-12)
        assert abs(forward.get("d")) < 1e-12 * 325 and abs(forward.get("zero")) < 1e-12 * 325
    source.free()
    forward.free()


def test_the_source_angle_is_integrated_exactly_and_wrapped(fmus):
    f, phase, h = 50.0, -1.0, 1e-4
    s = Slave(fmus["VoltageSource3Ph"]).initialize({"frequency": f, "phase": phase})
    assert s.get("angle") == pytest.approx(phase % TAU, abs=1e-15)
    for _ in range(30000):
        s.step(h)
        angle = s.get("angle")
        assert 0 <= angle < TAU
    # fmpy's time is the sum of the steps; the angle follows it with no drift over 150 periods.
    exact = (phase + TAU * f * s.time) % TAU
    assert min(abs(angle - exact), TAU - abs(angle - exact)) < 1e-10
    a = s.get("va")
    assert a == pytest.approx(s.get("amplitude") * math.cos(angle), rel=1e-12)
    assert s.get("vb") == pytest.approx(s.get("amplitude") * math.cos(angle - TAU / 3), rel=1e-12, abs=1e-12)
    # A new frequency continues the angle.
    s.set({"frequency": 20.0})
    before = s.get("angle")
    s.step(1e-3)
    assert s.get("angle") == pytest.approx((before + TAU * 20 * 1e-3) % TAU, abs=1e-12)
    s.free()


@pytest.mark.parametrize("name", ["amplitude", "frequency"])
@pytest.mark.parametrize("bad", [-1.0, math.nan])
def test_negative_or_nan_amplitude_or_frequency_is_an_error_naming_it(fmus, name, bad):
    s = Slave(fmus["VoltageSource3Ph"]).initialize()
    with pytest.raises(FMICallException):
        s.set({name: bad})
        s.step(1e-4)
    text = s.log.text()
    if math.isnan(bad):
        assert f'fmi2SetReal: variable "{name}" set to NaN' in text, text
    else:
        assert f'fmi2DoStep: "{name}" = -1: must be >= 0' in text, text
    s.free()
