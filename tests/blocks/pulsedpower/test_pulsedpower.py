"""The pulsed-power library (IMPACT summary section 8) through fmpy: energy bookkeeping
over charge-shot-recharge sequences, with the energy drawn from the bus
summed here from the bus current the block reports at each communication
point (the current it draws over the step that follows), the PFN's current
bound and complete discharge, the HPM's band edges and duty cycle over many
periods, the armor's latent voltage reused on the next charge, and bad
parameters and impossible discharges refused with a message naming the
variable and its value.

Sources of the expected values: the kinetic energy of a rotor E = J w^2 / 2
and J w dw/dt = T w - b w^2 (Meriam & Kraige, Engineering Mechanics:
Dynamics, ch. 6); a linear capacitor W = C v^2 / 2, C dv/dt = i and its RC
discharge v = v0 exp(-t / (R C)) (Hayt, Kemmerly, Durbin, Engineering
Circuit Analysis, 8th ed., sections 7.1 and 8.1); P = V I; the IMPACT summary's HPM
duty cycle (0.5 s on, 1 s off) and band (80 to 113 kV)."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from helpers import DIST, Slave, start, unpack

IDENTIFIERS = ["PulsedAlternator", "PulseFormingNetwork", "HighPowerMicrowave", "EmArmorDcCharger", "EmArmor"]
H = 0.01


@pytest.fixture(scope="module")
def fmus():
    return {name: unpack(DIST / f"{name}.fmu") for name in IDENTIFIERS}


def test_every_identifier_is_in_dist():
    assert [n for n in IDENTIFIERS if not (DIST / f"{n}.fmu").exists()] == []


def test_the_first_input_of_every_block_is_a_real(fmus):
    for name, u in fmus.items():
        inputs = [v for v in u.md.modelVariables if v.causality == "input"]
        assert inputs[0].type == "Real", name


def test_the_armor_siblings_share_their_ports_and_defaults(fmus):
    dc, plain = fmus["EmArmorDcCharger"].var, fmus["EmArmor"].var
    shared = ["hit", "dump", "capacitance", "voltageRated", "latentFraction", "dumpResistance", "voltageInitial",
              "voltage", "energy", "ready", "power.dump"]
    for n in shared:
        assert dc[n].start == plain[n].start and dc[n].unit == plain[n].unit and dc[n].type == plain[n].type, n
    assert "bus.current" in dc and "bus.current" not in plain
    assert "charge" in dc and "charge.current" in plain


# --- Pulsed alternator ---------------------------------------------------------


class Ledger:
    """The energy a block drew from its bus, summed from what it reported."""

    def __init__(self):
        self.from_bus = 0.0

    def step(self, s, h, inputs):
        s.set(inputs)
        # The current reported at this point, inputs set, is the one drawn over the step.
        self.from_bus += s.get("bus.voltage") * s.get("bus.current") * h
        s.step(h)


def test_pulsed_alternator_bookkeeping_over_charge_shot_recharge(fmus):
    u = fmus["PulsedAlternator"]
    j, eta, b = start(u, "inertia"), start(u, "chargeEfficiency"), start(u, "viscousDrag")
    w0 = math.sqrt(2 * 5.0e6 / j)
    s = Slave(u).initialize({"speedInitial": w0})
    e0 = s.get("energy")
    assert e0 == pytest.approx(5.0e6, rel=1e-15)
    ledger, shots = Ledger(), 0.0
    # (duration, charge.command, shot at the first step, bus voltage)
    sequence = [(3.0, 1.0, False, 600.0), (0.5, 0.0, True, 590.0), (4.0, 0.6, True, 610.0),
                (2.0, 0.3, True, 600.0), (25.0, 1.0, False, 600.0), (1.0, 1.0, True, 600.0)]
    worst, ends = 0.0, []
    for duration, command, shot, vbus in sequence:
        for k in range(round(duration / H)):
            fire = shot and k == 0
            stored = s.get("energy")
            ledger.step(s, H, {"charge.command": command, "discharge": fire, "bus.voltage": vbus})
            if fire:
                shots += s.get("discharge.energy")
                assert s.get("energy.discharged") == pytest.approx(shots, rel=1e-15)
            # energy in from the bus x efficiency = stored + delivered in shots + losses
            residual = eta * ledger.from_bus - (s.get("energy") - e0 + shots + s.get("energy.drag"))
            worst = max(worst, abs(residual) / max(e0, stored))
        ends.append(s.get("energy"))
    assert worst < 1e-9, worst
    assert s.get("energy.fromBus") == pytest.approx(ledger.from_bus, rel=1e-12)
    # The 25 s at full command reached speedMax and held it (within one step's charge).
    e_max = 0.5 * j * start(u, "speedMax") ** 2
    assert e_max <= ends[4] <= e_max + eta * start(u, "chargerPower") * H
    # After the last shot, at full command, it is back at speedMax and held there; the
    # charger makes up the drag: P = b w^2 / eta.
    s.set({"charge.command": 1.0, "discharge": False})
    s.step(H, 600)
    w = s.get("shaft.speed")
    assert w >= start(u, "speedMax")
    assert w <= start(u, "speedMax") * (1 + eta * start(u, "chargerPower") * H / (2 * e_max))
    assert s.get("power.charge") == pytest.approx(b * w * w / eta, rel=1e-12)
    s.free()


def test_pulsed_alternator_drag_is_the_closed_form_and_a_shot_is_a_step_in_speed(fmus):
    u = fmus["PulsedAlternator"]
    j = start(u, "inertia")
    b = 0.5
    s = Slave(u).initialize({"viscousDrag": b})
    e0 = s.get("energy")
    s.step(H, 100)
    e1 = e0 * math.exp(-2 * b * 1.0 / j)  # dE/dt = -2 b E / J
    assert s.get("energy") == pytest.approx(e1, rel=1e-11)
    assert s.get("energy.drag") == pytest.approx(e0 - e1, rel=1e-9)
    s.set({"discharge": True, "discharge.energy": 3.0e6})
    s.step(H)
    e2 = (e1 - 3.0e6) * math.exp(-2 * b * H / j)
    assert s.get("energy") == pytest.approx(e2, rel=1e-12)
    assert s.get("shaft.speed") == pytest.approx(math.sqrt(2 * e2 / j), rel=1e-12)
    s.free()


def test_a_discharge_larger_than_stored_is_an_error_through_the_logger(fmus):
    u = fmus["PulsedAlternator"]
    s = Slave(u).initialize()
    s.set({"discharge": True, "discharge.energy": 11.0e6})
    with pytest.raises(FMICallException):
        s.step(H)
    text = s.log.text()
    assert 'fmi2DoStep: "discharge.energy" = 11000000: asks for more energy than is stored' in text, text
    assert s.log.messages[-1][2] == "logStatusError"
    s.free()


# --- Pulse forming network -----------------------------------------------------


def test_pfn_current_bound_and_complete_discharge_and_bookkeeping(fmus):
    u = fmus["PulseFormingNetwork"]
    c, eta, i_max = start(u, "capacitance"), start(u, "chargeEfficiency"), start(u, "currentMax")
    s = Slave(u).initialize()
    from_bus, shots, v = 0.0, 0.0, 0.0
    worst = 0.0
    # Charge at a command above the bound, fire, recharge, three shots in all.
    for cycle in range(3):
        for k in range(450):
            fire = cycle > 0 and k == 0
            command = 250.0 if k < 400 else 0.0
            s.set({"charge.current": command, "fire": fire})
            v_start = 0.0 if fire else s.get("voltage")
            s.step(H)
            i = min(command, i_max)
            v_end = s.get("voltage")
            assert v_end == pytest.approx(v_start + i * H / c, rel=1e-13, abs=1e-9)
            # v is linear over the step: the bus energy is the trapezoid of v i / eta.
            from_bus += H * i * (v_start + v_end) / (2 * eta)
            if fire:
                assert s.get("shot.energy") == pytest.approx(0.5 * c * v * v, rel=1e-13)
                shots += s.get("shot.energy")
            else:
                assert s.get("shot.energy") == 0.0
            v = v_end
            residual = eta * from_bus - (s.get("energy") + shots)
            worst = max(worst, abs(residual) / (0.5 * c * start(u, "voltageRated") ** 2))
        # 4 s at the bound: exactly the rated voltage (C V / I = 4 s).
        assert s.get("voltage") == pytest.approx(start(u, "voltageRated"), rel=1e-12)
        assert s.get("soc") == pytest.approx(1.0, rel=1e-12)
    assert worst < 1e-9, worst
    # The third shot empties it completely.
    s.set({"fire": True})
    s.step(H)
    assert s.get("voltage") == 0.0 and s.get("energy") == 0.0 and s.get("soc") == 0.0
    assert s.get("shot.energy") == pytest.approx(0.5 * c * start(u, "voltageRated") ** 2, rel=1e-12)
    assert s.get("energy.fromBus") == pytest.approx(from_bus, rel=1e-12)
    s.free()


def test_pfn_bus_current_is_v_i_over_eta_vbus_and_overcharge_is_flagged(fmus):
    u = fmus["PulseFormingNetwork"]
    eta = start(u, "chargeEfficiency")
    s = Slave(u).initialize({"voltageInitial": 9.99e3})
    s.set({"charge.current": 80.0, "bus.voltage": 580.0})
    assert s.get("bus.current") == pytest.approx(9.99e3 * 80.0 / (eta * 580.0), rel=1e-14)
    assert not s.get("overcharged")
    s.step(H, 10)
    assert s.get("soc") > 1.0 and s.get("overcharged")
    s.free()


# --- High powered microwave ----------------------------------------------------


@pytest.mark.parametrize("v, draws", [(79_999.999, False), (80.0e3, True), (96.5e3, True), (113.0e3, True),
                                      (113_000.001, False), (0.0, False), (-100.0e3, False)])
def test_hpm_band_edges(fmus, v, draws):
    u = fmus["HighPowerMicrowave"]
    p = start(u, "peakPower")
    s = Slave(u).initialize({"bus.voltage": v, "trigger": True})
    s.step(H)
    assert s.get("radiating") == draws
    assert s.get("power") == (p if draws else 0.0)
    assert s.get("bus.current") == (pytest.approx(p / v, rel=1e-15) if draws else 0.0)
    s.free()


@pytest.mark.parametrize("h", [0.01, 0.05, 0.1, 0.25])
def test_hpm_duty_cycle_is_exact_over_many_periods(fmus, h):
    u = fmus["HighPowerMicrowave"]
    on, off, p = start(u, "onTime"), start(u, "offTime"), start(u, "peakPower")
    s = Slave(u).initialize()
    s.step(h, round(0.5 / h))  # the trigger rises at t = 0.5 s, not at 0
    s.set({"trigger": True})
    per_period = round((on + off) / h)
    drawn = 0.0
    for period in range(8):
        radiating = []
        for _ in range(per_period):
            radiating.append(s.get("radiating"))
            drawn += s.get("power") * h
            s.step(h)
        assert radiating == [True] * round(on / h) + [False] * round(off / h), (period, radiating)
    assert drawn == pytest.approx(8 * p * on, rel=1e-12)
    assert s.get("energy.fromBus") == pytest.approx(8 * p * on, rel=1e-12)
    # The trigger falls: nothing more is drawn.
    s.set({"trigger": False})
    assert not s.get("radiating") and s.get("bus.current") == 0.0
    s.free()


# --- Electromagnetic armor -----------------------------------------------------


def test_armor_dc_charger_reuses_the_latent_voltage_with_exact_bookkeeping(fmus):
    u = fmus["EmArmorDcCharger"]
    c, vr, f = start(u, "capacitance"), start(u, "voltageRated"), start(u, "latentFraction")
    eta, pc, r = start(u, "chargerEfficiency"), start(u, "chargerPower"), start(u, "dumpResistance")
    e_rated = 0.5 * c * vr * vr
    s = Slave(u).initialize()
    ledger, worst = Ledger(), 0.0

    def run_until_ready(**inputs):
        steps = 0
        while not s.get("ready"):
            ledger.step(s, H, {"charge": True, "hit": False, "dump": False, **inputs})
            steps += 1
            check()
            assert steps < 10_000
        return steps

    def check():
        nonlocal worst
        residual = eta * ledger.from_bus - (s.get("energy") + s.get("energy.delivered") + s.get("energy.dumped"))
        worst = max(worst, abs(residual) / e_rated)

    # From 0 V at constant power: the rated energy after E / (eta P), within one step.
    first = run_until_ready()
    assert first == math.ceil(e_rated / (eta * pc) / H - 1e-9)
    v_charged = s.get("voltage")
    assert vr <= v_charged <= math.sqrt(2 * (e_rated + eta * pc * H) / c)
    # A hit: the latent voltage, reversed.
    ledger.step(s, H, {"charge": False, "hit": True, "dump": False})
    check()
    assert s.get("voltage") == pytest.approx(-f * v_charged, rel=1e-13)
    assert s.get("energy.delivered") == pytest.approx((1 - f * f) * 0.5 * c * v_charged ** 2, rel=1e-13)
    assert not s.get("ready")
    # The recharge reuses the latent energy: |v| rises in the negative polarity, sooner than from 0 V.
    second = run_until_ready(**{"bus.voltage": 620.0})
    assert second == math.ceil((e_rated - f * f * 0.5 * c * v_charged ** 2) / (eta * pc) / H - 1e-9)
    assert second < first
    assert s.get("voltage") <= -vr
    # Dump: v = v0 exp(-t / (R C)), the energy into the resistor.
    v0 = s.get("voltage")
    for _ in range(100):
        ledger.step(s, H, {"charge": False, "hit": False, "dump": True})
        check()
    assert s.get("voltage") == pytest.approx(v0 * math.exp(-1.0 / (r * c)), rel=1e-8)
    assert s.get("power.dump") == pytest.approx(s.get("voltage") ** 2 / r, rel=1e-12)
    assert worst < 1e-9, worst
    s.free()


def test_armor_without_charger_reuses_the_latent_voltage(fmus):
    u = fmus["EmArmor"]
    c, vr, f = start(u, "capacitance"), start(u, "voltageRated"), start(u, "latentFraction")
    s = Slave(u).initialize()
    supplied, worst = 0.0, 0.0
    e_rated = 0.5 * c * vr * vr

    def step(i, hit=False):
        nonlocal supplied, worst
        s.set({"charge.current": i, "hit": hit})
        v_start = abs(s.get("voltage")) * (f if hit else 1.0)
        s.step(H)
        # |v| is linear over the step: the energy the current supplies is the trapezoid of |v| i.
        supplied += H * i * (v_start + abs(s.get("voltage"))) / 2
        worst = max(worst, abs(supplied - (s.get("energy") + s.get("energy.delivered"))) / e_rated)

    for _ in range(100):  # 100 A for 1 s: C V / I = 1 s to the rating
        step(100.0)
    assert s.get("voltage") == pytest.approx(vr, rel=1e-13) and s.get("ready")
    step(0.0, hit=True)
    assert s.get("voltage") == pytest.approx(-f * vr, rel=1e-13)
    for _ in range(80):  # (1 - f) C V / I = 0.8 s back to the rating, negative
        step(100.0)
    assert s.get("voltage") == pytest.approx(-vr, rel=1e-12) and s.get("ready")
    assert worst < 1e-9, worst
    s.free()


# --- Bad parameters and inputs -------------------------------------------------


@pytest.mark.parametrize("name, values, message", [
    ("PulsedAlternator", {"inertia": 0.0}, 'parameter "inertia" = 0 is invalid'),
    ("PulsedAlternator", {"chargeEfficiency": 0.0}, 'parameter "chargeEfficiency" = 0 is invalid: must be in (0, 1]'),
    ("PulsedAlternator", {"speedMax": 0.0}, 'parameter "speedMax" = 0 is invalid'),
    ("PulseFormingNetwork", {"capacitance": 0.0}, 'parameter "capacitance" = 0 is invalid'),
    ("PulseFormingNetwork", {"voltageRated": 0.0}, 'parameter "voltageRated" = 0 is invalid'),
    ("PulseFormingNetwork", {"chargeEfficiency": 0.0}, 'parameter "chargeEfficiency" = 0 is invalid'),
    ("HighPowerMicrowave", {"onTime": 0.0}, 'parameter "onTime" = 0 is invalid'),
    ("HighPowerMicrowave", {"voltageMin": 0.0}, 'parameter "voltageMin" = 0 is invalid'),
    ("HighPowerMicrowave", {"voltageMax": 70.0e3}, 'parameter "voltageMax" = 70000 is invalid'),
    ("EmArmorDcCharger", {"capacitance": 0.0}, 'parameter "capacitance" = 0 is invalid'),
    ("EmArmorDcCharger", {"dumpResistance": 0.0}, 'parameter "dumpResistance" = 0 is invalid'),
    ("EmArmorDcCharger", {"chargerEfficiency": 0.0}, 'parameter "chargerEfficiency" = 0 is invalid'),
    ("EmArmorDcCharger", {"latentFraction": 1.0}, 'parameter "latentFraction" = 1 is invalid'),
    ("EmArmor", {"capacitance": 0.0}, 'parameter "capacitance" = 0 is invalid'),
    ("EmArmor", {"dumpResistance": 0.0}, 'parameter "dumpResistance" = 0 is invalid'),
])
def test_bad_parameters_are_refused_naming_them(fmus, name, values, message):
    s = Slave(fmus[name])
    with pytest.raises(FMICallException):
        s.initialize(values)
    assert message in s.log.text(), s.log.text()
    s.free()


@pytest.mark.parametrize("name, parameter, value", [
    ("PulsedAlternator", "inertia", -1.0), ("PulseFormingNetwork", "capacitance", -1.0),
    ("PulseFormingNetwork", "chargeEfficiency", 1.5), ("EmArmorDcCharger", "dumpResistance", -5.0),
    ("EmArmor", "capacitance", -0.01),
])
def test_negative_values_and_efficiencies_above_one_are_refused_at_set(fmus, name, parameter, value):
    s = Slave(fmus[name])
    with pytest.raises(FMICallException):
        s.initialize({parameter: value})
    assert f'fmi2SetReal: variable "{parameter}" set to {value:g}' in s.log.text(), s.log.text()
    s.free()


@pytest.mark.parametrize("name, inputs", [
    ("PulsedAlternator", {"charge.command": 1.0, "bus.voltage": 0.0}),
    ("PulseFormingNetwork", {"charge.current": 10.0, "bus.voltage": 0.0}),
    ("EmArmorDcCharger", {"charge": True, "bus.voltage": 0.0}),
])
def test_charging_from_a_bus_at_zero_volts_is_an_error_never_nan(fmus, name, inputs):
    u = fmus[name]
    s = Slave(u).initialize({"speedInitial": 0.0} if name == "PulsedAlternator" else None)
    s.set(inputs)
    assert math.isfinite(s.get("bus.current"))
    with pytest.raises(FMICallException):
        s.step(H)
    assert 'fmi2DoStep: "bus.voltage" = 0: must be > 0 while the block charges from the bus' in s.log.text()
    s.free()
