"""FMI 2.0 Model Exchange: every FMU in dist/ is a Model Exchange
FMU as well as a Co-Simulation one, from the same binary.

- the model description declares both, with the derivatives and the event
  indicators (one per finite bound of a state, then the block's own);
- fmpy's CVode, a variable-step BDF/Adams integrator with its own event
  locator, integrates every FMU with states and agrees with the
  Co-Simulation step (RK4) at a fine internal step;
- the events happen where the physics puts them: the engine's tank runs
  dry, the transmission shifts, a flywheel is reset and a mission leg
  ends, each at its time to the event locator's tolerance;
- a Model Exchange call out of order, a Co-Simulation call on a Model
  Exchange instance (and the reverse) and bad arguments are fmi2Error with a
  message naming the call, the state or the variable; FMU states are saved,
  restored and serialized in Model Exchange as in Co-Simulation.

fmpy validation and fmutool's check of every FMU (tests/fmi/test_fmi_conformance.py,
tests/fmi/test_masters.py) cover both interfaces, since both are in the one
model description they read.
"""

from __future__ import annotations

import ctypes
import json
import math
import pathlib

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave

from helpers import DIST, callbacks_with, Log, unpack, fmu_paths


# fmpy's native logger proxy calls the last logger registered with it,
# whichever instance logs, also after that logger's instance is gone; the
# callbacks made here are kept for the whole session, so that a later FMU
# that logs (the engine's empty tank under simulate_fmu) never calls a
# freed one.
_callbacks_kept = []


def kept_callbacks(log: Log):
    callbacks = callbacks_with(log)
    _callbacks_kept.append(callbacks)
    return callbacks


def states_of(md):
    """The continuous states in the order of <Derivatives>."""
    return [d.variable.derivative for d in md.derivatives]


def finite_bounds(md) -> int:
    count = 0
    for s in states_of(md):
        for bound in (s.min, s.max):
            if bound is not None and math.isfinite(float(bound)):
                count += 1
    return count


def with_states():
    return [p for p in fmu_paths() if unpack(p).md.derivatives]


# -------------------------------------------------------- model description


def test_both_interfaces_name_the_same_binary(unpacked):
    md = unpacked.md
    assert md.modelExchange is not None and md.coSimulation is not None
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == unpacked.identifier
    assert md.modelExchange.canGetAndSetFMUstate and md.modelExchange.canSerializeFMUstate
    # Every derivative variable is listed once, in <Derivatives>, and points at its state.
    derivatives = [v for v in md.modelVariables if v.derivative is not None]
    assert [d.variable for d in md.derivatives] == derivatives
    # One event indicator per finite bound of a state, and the block's own after them.
    assert md.numberOfEventIndicators >= finite_bounds(md)


def test_each_derivative_lists_the_inputs_and_states_it_reads(unpacked):
    """<Derivatives> carries exact dependencies (fmu-pack's structure.rs
    measures them): indices of inputs and states only."""
    md = unpacked.md
    states = states_of(md)
    for d in md.derivatives:
        assert d.dependencies is not None, f"{d.variable.name} has no dependencies attribute"
        for known in d.dependencies:
            assert known.causality == "input" or known in states, f"{d.variable.name} depends on {known.name}"


# ------------------------------------------------------------- the instance


class Model:
    """One Model Exchange instance of an FMU in dist/, with its own logger."""

    def __init__(self, u, name="me"):
        self.u = u
        self.log = Log()
        self.callbacks = kept_callbacks(self.log)
        self.fmu = FMU2Model(
            guid=u.md.guid, unzipDirectory=u.directory, modelIdentifier=u.identifier, instanceName=name
        )
        self.fmu.instantiate(callbacks=self.callbacks)
        self.nx = len(u.md.derivatives)
        self.nz = u.md.numberOfEventIndicators

    def initialize(self, start=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in (start or {}).items():
            self.fmu.setReal([self.u.vr[name]], [value])
        self.fmu.exitInitializationMode()
        self.event_update()
        self.fmu.enterContinuousTimeMode()
        return self

    def event_update(self):
        needed = True
        while needed:
            needed, terminate, _, changed, defined, next_time = self.fmu.newDiscreteStates()
            assert not terminate
        return changed, (next_time if defined else None)

    def vector(self, getter, n):
        values = (ctypes.c_double * max(n, 1))()
        getter(values, n)
        return np.array(values[:n])

    def states(self):
        return self.vector(self.fmu.getContinuousStates, self.nx)

    def derivatives(self):
        return self.vector(self.fmu.getDerivatives, self.nx)

    def indicators(self):
        return self.vector(self.fmu.getEventIndicators, self.nz)

    def set_states(self, x):
        self.fmu.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))

    def get(self, name):
        return self.fmu.getReal([self.u.vr[name]])[0]

    def euler(self, t0, t1, n):
        """Explicit Euler from t0 to t1 in n steps, the master's side of an integrator step."""
        h = (t1 - t0) / n
        for k in range(n):
            x = self.states() + h * self.derivatives()
            self.fmu.setTime(t0 + (k + 1) * h)
            self.set_states(x)
            self.fmu.completedIntegratorStep()


def raw(fmu, function: str, *args) -> int:
    """Calls an exported function fmpy does not bind for this interface; returns its status."""
    f = getattr(fmu.dll, function)
    f.restype = ctypes.c_int
    return f(ctypes.c_void_p(fmu.component), *args)


def test_a_model_exchange_instance_runs_the_cycle_and_refuses_co_simulation_calls(unpacked):
    m = Model(unpacked).initialize()
    assert len(m.states()) == m.nx and len(m.derivatives()) == m.nx
    assert np.all(np.isfinite(m.indicators()))
    assert list(m.vector(m.fmu.getNominalsOfContinuousStates, m.nx)) == [1.0] * m.nx
    m.euler(0.0, 1e-3, 2)
    assert raw(m.fmu, "fmi2DoStep", ctypes.c_double(0.0), ctypes.c_double(0.1), 0) == 3
    assert "fmi2DoStep: not a function of this instance's interface (it was instantiated as fmi2ModelExchange)" in (
        m.log.text()
    )
    m.fmu.reset()
    m.fmu.freeInstance()


def test_a_co_simulation_instance_refuses_model_exchange_calls(unpacked):
    log = Log()
    s = FMU2Slave(guid=unpacked.md.guid, unzipDirectory=unpacked.directory,
                  modelIdentifier=unpacked.identifier, instanceName="cs")
    s.instantiate(callbacks=kept_callbacks(log))
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    assert raw(s, "fmi2EnterEventMode") == 3
    assert "fmi2EnterEventMode: not a function of this instance's interface (it was instantiated as fmi2CoSimulation)" in (
        log.text()
    )
    s.reset()
    assert raw(s, "fmi2GetNominalsOfContinuousStates", (ctypes.c_double * 1)(), ctypes.c_size_t(0)) == 3
    assert "fmi2GetNominalsOfContinuousStates: not a function" in log.text()
    s.freeInstance()


def test_model_exchange_calls_out_of_order_are_errors_naming_the_state(unpacked):
    m = Model(unpacked)
    with pytest.raises(FMICallException):
        m.fmu.enterContinuousTimeMode()
    assert "fmi2EnterContinuousTimeMode: illegal call in state Instantiated" in m.log.text()
    m.fmu.reset()
    m.initialize()
    m.log.clear()
    with pytest.raises(FMICallException):
        m.fmu.newDiscreteStates()
    assert "fmi2NewDiscreteStates: illegal call in state ContinuousTimeMode" in m.log.text()
    # After an error only reset (or free) helps; reset gives a fresh instance.
    with pytest.raises(FMICallException):
        m.fmu.setTime(0.5)
    m.fmu.reset()
    m.initialize()
    m.fmu.enterEventMode()
    m.log.clear()
    with pytest.raises(FMICallException):
        m.set_states([0.0] * m.nx)
    assert "fmi2SetContinuousStates: illegal call in state EventMode" in m.log.text()
    m.fmu.freeInstance()


def test_vectors_of_the_wrong_length_and_bad_states_are_refused(unpacked):
    m = Model(unpacked).initialize()
    with pytest.raises(FMICallException):
        m.vector(m.fmu.getDerivatives, m.nx + 1)
    assert f'fmi2GetDerivatives: argument "nx" = {m.nx + 1}: this FMU has {m.nx}' in m.log.text()
    m.fmu.reset()
    m.initialize()
    with pytest.raises(FMICallException):
        m.vector(m.fmu.getEventIndicators, m.nz + 2)
    assert f'fmi2GetEventIndicators: argument "ni" = {m.nz + 2}: this FMU has {m.nz}' in m.log.text()
    if m.nx:
        m.fmu.reset()
        m.initialize()
        x = list(m.states())
        x[-1] = float("nan")
        with pytest.raises(FMICallException):
            m.set_states(x)
        name = states_of(unpacked.md)[-1].name
        assert f'fmi2SetContinuousStates: variable "{name}" set to NaN' in m.log.text()
    m.fmu.freeInstance()


@pytest.mark.parametrize("path", with_states(), ids=lambda p: p.stem)
def test_no_derivative_moves_with_a_known_its_dependencies_leave_out(path):
    """Through the shipped binary, at the initialized defaults: move each
    state and each Real input a little; a derivative whose dependencies do
    not list that known stays the same to the bit."""
    u = unpack(path)
    states = states_of(u.md)
    listed = [{k.name for k in d.dependencies} for d in u.md.derivatives]
    m = Model(u).initialize()
    saved = m.fmu.getFMUstate()
    reference = m.derivatives()
    inputs = [v for v in u.md.modelVariables if v.causality == "input" and v.type == "Real"]
    for known in states + inputs:
        m.fmu.setFMUstate(saved)
        if known in states:
            x = m.states()
            i = states.index(known)
            x[i] += 1e-4 * max(abs(x[i]), 1.0) * (-1.0 if known.max is not None and x[i] >= float(known.max) else 1.0)
            m.set_states(x)
        else:
            value = m.get(known.name)
            m.fmu.setReal([known.valueReference], [value + 1e-4 * max(abs(value), 1.0)])
        moved = m.derivatives()
        for i, d in enumerate(u.md.derivatives):
            if known.name not in listed[i]:
                assert moved[i] == reference[i], f"der of {states[i].name} moved with {known.name}, which it does not list"
    m.fmu.freeFMUstate(saved)
    m.fmu.freeInstance()


@pytest.mark.parametrize("path", with_states(), ids=lambda p: p.stem)
def test_fmu_states_restore_and_serialize_in_model_exchange(path):
    u = unpack(path)
    m = Model(u).initialize()
    m.euler(0.0, 0.01, 4)
    saved = m.fmu.getFMUstate()
    m.euler(0.01, 0.02, 4)
    x_first, dx_first = m.states(), m.derivatives()
    m.fmu.setFMUstate(saved)
    m.fmu.setTime(0.01)
    m.euler(0.01, 0.02, 4)
    assert np.array_equal(m.states(), x_first) and np.array_equal(m.derivatives(), dx_first)
    # Serialized, and restored into another Model Exchange instance.
    data = m.fmu.serializeFMUstate(saved)
    other = Model(u, "other").initialize()
    other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(data))
    other.euler(0.01, 0.02, 4)
    assert np.array_equal(other.states(), x_first)
    m.fmu.freeFMUstate(saved)
    m.fmu.freeInstance()
    other.fmu.freeInstance()


def test_a_co_simulation_state_is_refused_by_a_model_exchange_instance():
    u = unpack(DIST / "Flywheel.fmu")
    log = Log()
    s = FMU2Slave(guid=u.md.guid, unzipDirectory=u.directory, modelIdentifier=u.identifier, instanceName="cs")
    s.instantiate(callbacks=kept_callbacks(log))
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    s.doStep(0.0, 0.1)
    data = s.serializeFMUstate(s.getFMUstate())
    m = Model(u).initialize()
    with pytest.raises(FMICallException):
        m.fmu.setFMUstate(m.fmu.deSerializeFMUstate(data))
    assert "saved in state StepComplete, which an instance of fmi2ModelExchange never has" in m.log.text()
    s.freeInstance()
    m.fmu.freeInstance()


# ------------------------------------------ CVode in Model Exchange vs RK4 in Co-Simulation

# Inputs (held) that set each block with states in motion over its default
# experiment; a block not listed runs its defaults.
SCENARIOS = {
    "AmphibiousVehicle": {"drive.torque": 3000.0},
    "Battery": {"bus.current": 100.0},
    "BatteryThermalR": {"bus.current": 100.0},
    "DynamicBusController": {"torque.command": 200.0, "shaft.speed": 100.0},
    "EmArmor": {"charge.current": 10.0},
    "EmArmorDcCharger": {"charge": True},
    "EngineSpeedIn": {"throttle": 0.8, "shaft.speed": 200.0},
    "EngineSpeedOut": {"throttle": 1.0, "shaft.torque": -500.0},
    "Flywheel": {"shaft.torque": 100.0},
    "FlywheelMagBearing": {"shaft.torque": 100.0},
    "FlywheelMagBearingReset": {"shaft.torque": 100.0},
    "FlywheelReset": {"shaft.torque": 100.0},
    "HighPowerMicrowave": {"trigger": True},
    "InductionDynamic": {"va": 10.0, "vb": -5.0, "vc": -5.0},
    "PulseBattery": {"bus.current": 200.0},
    "PulseBatteryChargeR": {"bus.current": 200.0},
    "PulseBatteryLimits": {"bus.current": 200.0},
    "PulseFormingNetwork": {"charge.current": 10.0},
    "PulsedAlternator": {"charge.command": 1.0, "speedInitial": 600.0},
    "TrackedVehicleTurning": {"left.torque": 2000.0, "right.torque": 1000.0},
    "Vehicle2Dof": {"drive.torque": 3000.0},
}

# How close CVode (relative and absolute tolerance 1e-10 on the states) and
# the Co-Simulation step must agree, relative to each output's largest
# magnitude. Both sample the held inputs at the same points (fmpy enters an
# event at every output time of a block that samples at steps, and the
# Co-Simulation step is the output interval), so what is left is the two
# integrators' error. CVode's is held to 1e-10; RK4's global error at
# integrator.maxStep = h/20 is about (lambda h/20)^4 / 120 of the state
# for the fastest rate lambda of a block: below 1e-6 for all but the
# exceptions, which say why they need more.
RELATIVE_TOLERANCE = 1e-6
TOLERANCES = {
    # The stator's fast electrical modes, followed over 5000 steps: the
    # magnetic energy (a square of the fluxes) differs by 1.1e-6 at the end
    # (measured); the bound leaves a factor of 10.
    "InductionDynamic": 1e-5,
}
# Outputs that wrap (an angle in [0, 2 pi)) are compared through sin and cos.
ANGLES = {"VoltageSource3Ph": ["angle"], "InductionDynamic": ["rotor.angle"]}


@pytest.mark.parametrize("path", with_states(), ids=lambda p: p.stem)
def test_cvode_in_model_exchange_agrees_with_the_co_simulation_step(path):
    u = unpack(path)
    md = u.md
    name = md.modelName
    stop, h = float(md.defaultExperiment.stopTime), float(md.defaultExperiment.stepSize)
    start = dict(SCENARIOS.get(name, {}))
    outputs = [v.name for v in u.variables("output")]
    me = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                      output_interval=h, stop_time=stop, start_values=start, output=outputs, record_events=False)
    cs_start = dict(start)
    if "integrator.maxStep" in u.var:
        cs_start["integrator.maxStep"] = h / 20
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", step_size=h, output_interval=h, stop_time=stop,
                      start_values=cs_start, output=outputs)
    assert len(me) == len(cs) and np.allclose(me["time"], cs["time"], rtol=0, atol=1e-9 * stop)
    tolerance = TOLERANCES.get(name, RELATIVE_TOLERANCE)
    moving = False
    for output in outputs:
        # From the first step on: Co-Simulation's outputs at the start time
        # are those of initialization, before discrete_update first runs at
        # the first communication point (a vehicle's direction of motion is
        # settled there); Model Exchange records them after the initial event.
        a, b = me[output][1:].astype(float), cs[output][1:].astype(float)
        pairs = [(np.sin(a), np.sin(b)), (np.cos(a), np.cos(b))] if output in ANGLES.get(name, []) else [(a, b)]
        for x, y in pairs:
            scale = max(np.max(np.abs(y)), 1e-300)
            error = np.max(np.abs(x - y))
            assert error <= tolerance * scale + 1e-12, f"{output}: |ME - CS| = {error:.3g} of {scale:.3g}"
        moving = moving or np.ptp(b) > 0
    assert moving, f"{name}: the scenario moves no output; the comparison would be empty"


# ------------------------------------------------------------------ events

# fmpy's CVode locates a state event to about 100 unit roundoffs of the time
# (SUNDIALS' root finder); 1e-9 s leaves room for that at these times.
EVENT_TIME_TOLERANCE = 1e-9


def signals(times, **columns):
    """An fmpy input table: a time column and one column per input."""
    dtype = [("time", np.float64)] + [(n, np.float64 if not isinstance(v[0], bool) else np.bool_) for n, v in columns.items()]
    return np.array(list(zip(times, *columns.values())), dtype=dtype)


def first_time(result, condition):
    rows = np.flatnonzero(condition(result))
    assert len(rows), "the event never happened"
    return result["time"][rows[0]]


def test_the_engine_s_tank_runs_dry_at_its_time():
    """EngineSpeedIn at full throttle (the lag starting and held at its
    upper bound 1) and a constant speed burns a constant flow, so the tank
    of m0 is dry at exactly m0 / flow; the engine stops there, with the tank
    at its bound."""
    path = DIST / "EngineSpeedIn.fmu"
    start = {"throttle": 1.0, "throttleInitial": 1.0, "shaft.speed": 200.0, "fuelMassInitial": 0.05}
    first = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=0.1, output_interval=0.1,
                         start_values=start, output=["fuel.massFlow"])
    t_dry = 0.05 / first["fuel.massFlow"][0]
    assert 2.0 < t_dry < 18.0
    result = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                          stop_time=20.0, output_interval=0.5, start_values=start, record_events=True,
                          output=["fuel.mass", "running", "throttleLagged"])
    assert abs(first_time(result, lambda r: ~r["running"]) - t_dry) <= EVENT_TIME_TOLERANCE * 10 + 1e-9 * t_dry
    assert 0.0 <= result["fuel.mass"][-1] <= 2.3e-16
    assert np.all(result["throttleLagged"][result["time"] < t_dry - 1e-6] == 1.0)


def test_the_transmission_shifts_at_the_schedule_s_points_and_after_the_dwell():
    """A ramp of engine speed at half throttle crosses gear 1's upshift
    speed (188.4956 rad/s in the shipped schedule) at 188.4956 / 20 s;
    the speed goes on rising (no engine is coupled), so each further
    upshift waits for minTimeInGear (0.5 s) and happens at its end."""
    path = DIST / "AutomaticTransmission.fmu"
    schedule = json.loads((pathlib.Path(unpack(path).directory) / "resources" / "transmission_5speed.json").read_text())
    upshift_rad_s = np.interp(0.5, schedule["upshift"][0]["x"], schedule["upshift"][0]["y"])
    slope = 20.0
    inputs = signals([0.0, 20.0], engineSpeed=[0.0, 20.0 * slope], throttle=[0.5, 0.5])
    result = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=15.0, output_interval=0.25,
                          input=inputs, record_events=True, output=["gear"])
    t_first = upshift_rad_s / slope
    for gear in (2, 3, 4, 5):
        expected = t_first + (gear - 2) * 0.5
        assert abs(first_time(result, lambda r: r["gear"] >= gear) - expected) <= 1e-6, gear
    assert result["gear"][-1] == 5


def test_a_flywheel_reset_takes_its_energy_out_at_the_reset():
    """FlywheelReset coasting (no torque): the reset at t = 1 s takes
    resetEnergy out at once, w+ = sqrt(w-^2 - 2 E / J), and nowhere else."""
    path = DIST / "FlywheelReset.fmu"
    u = unpack(path)
    inertia = float(u.var["inertia"].start)
    energy_j = float(u.var["resetEnergy"].start)
    inputs = signals([0.0, 1.0, 1.0, 1.5, 1.5, 3.0], reset=[False, False, True, True, False, False])
    result = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                          stop_time=3.0, output_interval=0.1, input=inputs, record_events=True,
                          output=["shaft.speed"])
    at_reset = np.flatnonzero(np.isclose(result["time"], 1.0, rtol=0, atol=1e-12))
    before, after = result["shaft.speed"][at_reset[0]], result["shaft.speed"][at_reset[-1]]
    assert after == pytest.approx(math.sqrt(before**2 - 2 * energy_j / inertia), rel=1e-12)
    # Once: the speed only coasts down after it, with no second jump at 1.5 s.
    speeds = result["shaft.speed"]
    assert np.all(np.diff(speeds) <= 0)
    jumps = np.flatnonzero(-np.diff(speeds) > 0.5 * (before - after))
    assert len(jumps) == 1


def test_mission_legs_end_at_their_time_and_distance():
    """The notional combat mission (resources/) with the vehicle at 15 m/s
    from t = 60 s: the 60 s start-up halt ends at 60 s (a time event), the
    12 km road march at 60 + 12000 / 15 s and the 4 km approach 4000 / 15 s
    later (state events of the distance input), and the 120 s firing halt
    120 s after that (a time event), none of them on an output point."""
    path = DIST / "MissionMobility.fmu"
    inputs = signals([0.0, 60.0, 2000.0], distance=[0.0, 0.0, 15.0 * 1940.0])
    result = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=1400.0, output_interval=7.0,
                          input=inputs, record_events=True, output=["leg", "leg.time"])
    starts = {2: 60.0, 3: 60.0 + 12000.0 / 15.0, 4: 60.0 + 16000.0 / 15.0, 5: 60.0 + 16000.0 / 15.0 + 120.0}
    for leg, expected in starts.items():
        t = first_time(result, lambda r: r["leg"] >= leg)
        assert abs(t - expected) <= 1e-6, (leg, t, expected)
        row = np.flatnonzero(result["leg"] >= leg)[0]
        assert result["leg.time"][row] == pytest.approx(0.0, abs=1e-6)


def test_a_weapon_s_shots_are_asked_for_at_their_due_times():
    """PulsedWeapon's notional burst (resources/: five 2 MJ shots at 0, 8,
    16, 24 and 32 s after the trigger), triggered at 1.3 s, none of the due
    times on an output point: each shot is a time event and shot.fire rises
    right at it, for one step, with its energy."""
    path = DIST / "PulsedWeapon.fmu"
    inputs = signals([0.0, 1.3, 1.3, 50.0], trigger=[False, False, True, True])
    result = simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=40.0, output_interval=0.7,
                          input=inputs, record_events=True, output=["shot.fire", "shot.energy", "shotsFired"])
    fire = result["shot.fire"]
    rises = result["time"][1:][fire[1:] & ~fire[:-1]]
    assert list(rises) == pytest.approx([1.3, 9.3, 17.3, 25.3, 33.3], abs=1e-9)
    assert set(result["shot.energy"][fire]) == {2.0e6}
    assert result["shotsFired"][-1] == 5


def test_a_microwave_s_duty_cycle_switches_at_its_instants():
    """HighPowerMicrowave on its IMPACT summary duty cycle (0.5 s on, 1 s off),
    triggered at 0.2 s inside the voltage band: the draw switches on at
    0.2 + 1.5 k s and off 0.5 s later, each a time event, off the output
    grid; the energy drawn over 6 s is four pulses of peakPower x onTime."""
    path = DIST / "HighPowerMicrowave.fmu"
    inputs = signals([0.0, 0.2, 0.2, 10.0], trigger=[False, False, True, True])
    result = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                          stop_time=6.1, output_interval=0.35, input=inputs, record_events=True,
                          start_values={"bus.voltage": 100.0e3}, output=["radiating", "energy.fromBus"])
    on = result["radiating"]
    t = result["time"][1:]
    assert list(t[on[1:] & ~on[:-1]]) == pytest.approx([0.2, 1.7, 3.2, 4.7], abs=1e-9)
    assert list(t[~on[1:] & on[:-1]]) == pytest.approx([0.7, 2.2, 3.7, 5.2], abs=1e-9)
    assert result["energy.fromBus"][-1] == pytest.approx(4 * 1.0e6 * 0.5, rel=1e-9)
