"""Writes pumpjet_notional.json, the notional pumpjet of AmphibiousVehicle.

A made-up pumpjet for a ~20 t amphibious vehicle (not measured data):
- pump in water: torque T = k_q w^2 (a centrifugal/axial pump at fixed
  geometry, the affinity laws: torque ~ speed^2), k_q from the design point
  of 200 kW at 2000 rpm;
- thrust by the momentum theory of waterjet propulsion (as in Carlton,
  "Marine Propellers and Propulsion", the chapter on waterjets): the pump gives the water
  eta_p T w = 1/2 rho A_j V_j (V_j^2 - V_0^2), the thrust is
  F = rho A_j V_j (V_j - V_0), with V_0 the vehicle's speed through the
  water (ideal inlet), V_j the jet speed, A_j the nozzle area.
Run: python3 make_pumpjet.py (writes the JSON beside this script).
"""

import json
import math
import pathlib

RHO = 1000.0  # fresh water, kg/m3
ETA_PUMP = 0.75  # pump hydraulic efficiency
JET_AREA = 0.08  # m2, both nozzles
DESIGN_POWER = 200e3  # W
DESIGN_SPEED = 2000 * math.pi / 30  # rad/s
K_Q = DESIGN_POWER / DESIGN_SPEED**3  # N.m/(rad/s)^2: T = K_Q w^2

TORQUES = [100.0 * k for k in range(16)]  # 0..1500 N.m
SPEEDS = [0.5 * k for k in range(17)]  # 0..8 m/s


def pump_speed(torque):
    return math.sqrt(torque / K_Q)


def thrust(torque, v0):
    power_water = ETA_PUMP * torque * pump_speed(torque)
    if power_water <= 0:
        return 0.0
    lo, hi = v0, v0 + 100.0
    for _ in range(200):  # bisection on the monotone jet power
        vj = 0.5 * (lo + hi)
        if 0.5 * RHO * JET_AREA * vj * (vj * vj - v0 * v0) < power_water:
            lo = vj
        else:
            hi = vj
    vj = 0.5 * (lo + hi)
    return RHO * JET_AREA * vj * (vj - v0)


data = {
    "description": "NOTIONAL pumpjet (made up for IMPACT-FMU, not measured): pump torque = k_q w^2 with the design "
    "point 200 kW at 2000 rpm; thrust by water-jet momentum theory, eta_p T w = 1/2 rho A_j V_j (V_j^2 - V_0^2), "
    "F = rho A_j V_j (V_j - V_0), rho = 1000 kg/m3, eta_p = 0.75, A_j = 0.08 m2. speed: pump shaft speed (rad/s) "
    "over pump torque (N.m); thrust: thrust (N) over pump torque (x, N.m) and speed through the water (y, m/s). "
    "Written by make_pumpjet.py.",
    "speed": {"x": TORQUES, "y": [round(pump_speed(t), 6) for t in TORQUES]},
    "thrust": {
        "x": TORQUES,
        "y": SPEEDS,
        "z": [[round(thrust(t, v), 4) for v in SPEEDS] for t in TORQUES],
    },
}
out = pathlib.Path(__file__).with_name("pumpjet_notional.json")
out.write_text(json.dumps(data, indent=1) + "\n")
print(out, K_Q, thrust(954.93, 0.0), thrust(954.93, 4.0))
