"""Road-load energy on the EPA UDDS and HWFET cycles: Vehicle2Dof
follows the cycle that MissionMobility plays from its shipped mission, with
a speed-following driver written here, and the work the vehicle reports
against the aerodynamic drag and the rolling resistance equals the road-load
energy computed on the cycle's own samples.

Sources: Gillespie, "Fundamentals of Vehicle Dynamics" (1992), ch. 4 (road
load: aerodynamic drag 1/2 rho Cd A v^2, rolling resistance f_r W); over a
trace sampled at t_i with segment means vbar_i = (v_i + v_(i+1)) / 2, the
drag work is 1/2 rho Cd A sum vbar_i^3 dt_i and the rolling-resistance work
Crr m g sum vbar_i dt_i; U.S. EPA dynamometer drive schedules (40 CFR 86 and
600, appendix I), shipped in the missions library with their source."""

import pathlib

import pytest

from helpers import DIST, Slave, unpack

H = 0.05  # communication step, s
CRR = 0.03  # rolling-resistance coefficient of the test (a hard road for a tracked vehicle)


@pytest.fixture(scope="module")
def fmus():
    names = ["Vehicle2Dof", "MissionMobility"]
    missing = [n for n in names if not (DIST / f"{n}.fmu").exists()]
    assert missing == []
    return {n: unpack(DIST / f"{n}.fmu") for n in names}


def cycle_samples(mission, csv_name):
    rows = []
    for line in pathlib.Path(mission.directory, "resources", csv_name).read_text().splitlines():
        if line.strip() and not line.startswith("#") and line[0] not in "tT":  # comments and the header
            t, v = (float(x) for x in line.split(",")[:2])
            rows.append((t, v))
    return rows


@pytest.mark.parametrize("mission_file, csv_name", [("mission_epa_udds.json", "epa_udds.csv"),
                                                    ("mission_epa_hwfet.json", "epa_hwfet.csv")])
def test_road_load_energy_on_the_epa_cycles(fmus, mission_file, csv_name):
    u_vehicle = fmus["Vehicle2Dof"]
    p = {n: float(u_vehicle.var[n].start) for n in
         ["massEmpty", "sprocketRadius", "dragCoefficient", "frontalArea", "airDensity", "brakeForceMax", "gravity"]}
    mass, c_drag = p["massEmpty"], 0.5 * p["airDensity"] * p["dragCoefficient"] * p["frontalArea"]
    vehicle = Slave(u_vehicle, "vehicle").initialize({"fuel.mass": 0.0, "rollingResistance": CRR, "grade": 0.0})
    mission = Slave(fmus["MissionMobility"], "mission").initialize({"missionFile": mission_file})
    samples = cycle_samples(fmus["MissionMobility"], csv_name)
    duration = samples[-1][0]

    worst_error = 0.0
    for _ in range(round(duration / H)):
        v = vehicle.get("speed")
        # The mission one step ahead gives the speed to reach at the end of this step.
        mission.set({"distance": vehicle.get("distance")})
        mission.step(H)
        v_next = mission.get("speed.reference")
        # Dead-beat driver: the force that reaches v_next over the step against the road load.
        force = mass * (v_next - v) / H + c_drag * v * abs(v) + (CRR * mass * p["gravity"] if v > 0 or v_next > 0 else 0.0)
        if force >= 0:
            vehicle.set({"drive.torque": force * p["sprocketRadius"], "brake.command": 0.0})
        else:
            vehicle.set({"drive.torque": 0.0, "brake.command": min(1.0, -force / p["brakeForceMax"])})
        vehicle.step(H)
        worst_error = max(worst_error, abs(vehicle.get("speed") - v_next))
    assert worst_error < 0.05, f"the driver follows the cycle: worst speed error {worst_error} m/s"

    # The road load on the cycle's own samples.
    drag_trace = rolling_trace = 0.0
    for (t0, v0), (t1, v1) in zip(samples, samples[1:]):
        vbar, dt = 0.5 * (v0 + v1), t1 - t0
        drag_trace += c_drag * vbar ** 3 * dt
        rolling_trace += CRR * mass * p["gravity"] * vbar * dt
    assert vehicle.get("energy.drag") == pytest.approx(drag_trace, rel=5e-3)
    assert vehicle.get("energy.rollingResistance") == pytest.approx(rolling_trace, rel=5e-3)
    # The distance is the cycle's.
    assert vehicle.get("distance") == pytest.approx(sum(0.5 * (a[1] + b[1]) * (b[0] - a[0])
                                                        for a, b in zip(samples, samples[1:])), rel=5e-3)
    vehicle.free()
    mission.free()
