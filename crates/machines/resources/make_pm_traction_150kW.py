"""Writes pm_traction_150kW.json, the normalized system (motor + inverter)
efficiency and winding-current maps that PmsmScalable ships by default.

Run from anywhere: python3 make_pm_traction_150kW.py (standard library only).
The numbers are notional, not measured: a loss model of the same notional
150 kW / 600 V / 3000 rpm base / 9000 rpm top PM traction motor that
crates/machines/src/pm.rs derives (8 poles, rs = 12 mOhm, Ld = Lq = 0.4 mH,
lambda_m = 0.2 Wb), driven by stator flux orientation with flux weakening on
a 600 V bus at modulation 0.95 (Krause, Wasynczuk, Sudhoff, "Analysis of
Electric Machinery and Drive Systems", 2nd ed., 2002, section 7.2 and 15.8).
Losses, by the usual separation:
  - stator copper 3/2 rs (iq^2 + id^2) (Krause et al. 2002, section 7.2);
  - iron, hysteresis ~ f psi^2 and eddy current ~ f^2 psi^2 with psi the
    stator flux linkage over lambda_m (Steinmetz's and the classical eddy
    terms at constant flux-density shape), 1.5 kW at base speed and full flux;
  - friction ~ w and windage ~ w^3 (0.15 kW and 0.08 kW at base speed);
  - inverter conduction and switching, a I + b I^2: 6.0 W/A and 0.012 W/A^2
    of the rms phase current (2.6 kW, 1.8 %, at the rated current;
    N. Mohan, T. Undeland, W. Robbins, "Power Electronics", 3rd ed., 2003,
    ch. 7 and 8: switching losses ~ V_dc I f_s, conduction ~ V_on I + r I^2).
The resulting map has the shape of the published maps of PM traction
drives (ORNL/TM-2006/423, R. H. Staunton et al., "Evaluation of 2004 Toyota
Prius Hybrid Electric Drive System", 2006; T. A. Burress et al., ORNL/TM-
2010/253, "Evaluation of the 2010 Toyota Prius Hybrid Synergy Drive
System", 2011): a peak of about 95-96 % at medium speed and medium-to-high
torque, falling towards light load and towards standstill, flattened in
the flux-weakening region.
"""

import json
import math
import pathlib

POLE_PAIRS = 4
RS = 0.012
L = 0.4e-3
LM = 0.2
V_LIMIT = 0.95 * 600.0 / math.sqrt(3.0)
W_BASE = 3000.0 * math.pi / 30.0
T_RATED = 150e3 / W_BASE
K_T = 1.5 * POLE_PAIRS * LM  # N.m per A of peak iq (non-salient: id adds no torque)
I_RATED_PEAK = T_RATED / K_T

IRON_BASE_W = 1500.0
HYSTERESIS_FRACTION = 0.6
FRICTION_BASE_W = 150.0
WINDAGE_BASE_W = 80.0
INVERTER_A = 6.0
INVERTER_B = 0.012

SPEEDS = [0.0, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0,
          2.25, 2.5, 2.75, 3.0]
TORQUES_POS = [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
TORQUES = [-t for t in reversed(TORQUES_POS)] + [0.0] + TORQUES_POS


def currents(torque, x):
    """(iq, id) peak of stator flux orientation with flux weakening, or None
    beyond what the voltage limit allows."""
    we = POLE_PAIRS * x * W_BASE
    iq = torque / K_T
    c = RS * iq + we * LM
    a = we * L
    if math.hypot(c, a * iq) <= V_LIMIT:
        return iq, 0.0
    # |v|^2 = (c + a id)^2 + (rs id - a iq)^2 = vLimit^2, the root nearest 0.
    qa = a * a + RS * RS
    qb = a * c - RS * a * iq
    qc = c * c + a * a * iq * iq - V_LIMIT * V_LIMIT
    disc = qb * qb - qa * qc
    if disc < 0.0:
        return None
    idd = (-qb + math.sqrt(disc)) / qa
    if idd < -LM / L or idd > 0.0:
        return None
    return iq, idd


def losses(iq, idd, x):
    i_rms = math.hypot(iq, idd) / math.sqrt(2.0)
    copper = 1.5 * RS * (iq * iq + idd * idd)
    psi = math.hypot(L * iq, L * idd + LM) / LM
    iron = IRON_BASE_W * (HYSTERESIS_FRACTION * x + (1.0 - HYSTERESIS_FRACTION) * x * x) * psi * psi
    mechanical = FRICTION_BASE_W * x + WINDAGE_BASE_W * x ** 3
    inverter = INVERTER_A * i_rms + INVERTER_B * i_rms * i_rms
    return copper + iron + mechanical + inverter


def point(tau, x):
    """(efficiency, normalized current) at normalized torque tau (> 0
    motoring) and normalized speed x >= 0."""
    i = currents(tau * T_RATED, x)
    if i is None:
        return None
    iq, idd = i
    current = math.hypot(iq, idd) / I_RATED_PEAK
    if x == 0.0:
        return 0.0, current  # standstill: no mechanical power, efficiency 0 by definition
    p_mech = abs(tau * T_RATED * x * W_BASE)
    loss = losses(iq, idd, x)
    eta = p_mech / (p_mech + loss) if tau > 0 else max(0.0, (p_mech - loss) / p_mech)
    return eta, current


def main():
    eff = []
    cur = []
    for x in SPEEDS:
        row_e, row_i = {}, {}
        for sign in (1.0, -1.0):
            held = None
            for t in TORQUES_POS:  # increasing |torque|: beyond the voltage limit, hold the last feasible point
                p = point(sign * t, x)
                if p is None:
                    p = held
                held = p
                row_e[sign * t], row_i[sign * t] = p
        # Zero torque: the efficiency of the lightest motoring load (the loss
        # then vanishes with the torque), the current of zero torque.
        row_e[0.0] = row_e[TORQUES_POS[0]]
        iq0, id0 = currents(0.0, x)
        row_i[0.0] = math.hypot(iq0, id0) / I_RATED_PEAK
        eff.append([round(row_e[t], 4) for t in TORQUES])
        cur.append([round(row_i[t], 4) for t in TORQUES])
    data = {
        "description": (
            "Notional 150 kW / 600 V / 3000 rpm base / 9000 rpm top PM traction drive (motor + inverter), "
            "normalized (IMPACT-FMU machines library, written by make_pm_traction_150kW.py from a loss model of "
            "the PM machine of pm.rs; not measured data). x = |shaft.speed| / ratedSpeed (0..3), y = torque / "
            "ratedTorque signed so that y > 0 is motoring (torque along the rotation) and y < 0 generating. "
            "efficiency.z: system efficiency, electric-to-mechanical when motoring, mechanical-to-electric when "
            "generating; 0 at standstill (x = 0) by definition; the zero-torque row repeats the lightest "
            "motoring load. Points beyond the machine's voltage limit (outside the envelope, never reached) hold "
            "the values of the largest torque it reaches at that speed. current.z: rms winding current / ratedCurrent (the current at ratedTorque and "
            "ratedSpeed), 1 at (1, 1)."
        ),
        "efficiency": {"x": SPEEDS, "y": TORQUES, "z": eff},
        "current": {"x": SPEEDS, "y": TORQUES, "z": cur},
    }
    out = pathlib.Path(__file__).with_name("pm_traction_150kW.json")
    out.write_text(compact(data) + "\n")
    peak = max(max(r) for r in eff)
    print(f"wrote {out}; peak efficiency {peak}")
    print("      " + " ".join(f"{t:5.2f}" for t in TORQUES))
    for x, r in zip(SPEEDS, eff):
        print(f"{x:5.2f} " + " ".join(f"{v:5.3f}" for v in r))
    for x, r in zip(SPEEDS, cur):
        print(f"{x:5.2f} " + " ".join(f"{v:5.3f}" for v in r))


def compact(data):
    def table(t):
        rows = ",\n      ".join(json.dumps(r) for r in t["z"])
        return (f'{{\n    "x": {json.dumps(t["x"])},\n    "y": {json.dumps(t["y"])},\n'
                f'    "z": [\n      {rows}\n    ]\n  }}')
    return (f'{{\n  "description": {json.dumps(data["description"])},\n'
            f'  "efficiency": {table(data["efficiency"])},\n  "current": {table(data["current"])}\n}}')


if __name__ == "__main__":
    main()
