"""The main job for now: a diesel (EngineSpeedOut) loaded by a generator-like
shaft load, driven through fmpy. Writes out/engine_scenario.csv and
out/engine_scenario.png.

Scenario (60 s): engine on at idle throttle 0.2, step to full throttle at
5 s, back to 0.5 at 30 s, switched off at 50 s. The load is a quadratic
(fan/propeller-law) torque T_load = k * w^2, with k chosen so that the load
absorbs the rated power at rated speed; the engine then settles where its
developed torque balances load and drag.
"""

import argparse
import csv
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def throttle_at(t: float) -> float:
    if t < 5.0:
        return 0.2
    if t < 30.0:
        return 1.0
    return 0.5


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out")
    parser.add_argument("--fmu", default=str(ROOT / "dist" / "EngineSpeedOut.fmu"))
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    md = read_model_description(args.fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    start = {v.name: v.start for v in md.modelVariables}
    rated_power_w = float(start["ratedPower"])
    rated_speed_rad_s = float(start["ratedSpeed"])
    load_coefficient = rated_power_w / rated_speed_rad_s**3  # T = k w^2 absorbs P_rated at w_rated

    unzipped = extract(args.fmu)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="engine")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([vr["speedInitial"]], [0.4 * rated_speed_rad_s])
    fmu.exitInitializationMode()

    h, t_end = 0.01, 60.0
    names = ["shaft.speed", "torque", "sfc", "fuel.mass", "fuel.massFlow"]
    rows = []
    t = 0.0
    for k in range(int(round(t_end / h))):
        t = k * h
        speed = fmu.getReal([vr["shaft.speed"]])[0]
        # The load's torque on the engine's shaft opposes its rotation: negative (one sign rule for every shaft port).
        fmu.setReal([vr["throttle"], vr["shaft.torque"]], [throttle_at(t), -load_coefficient * speed**2])
        fmu.setBoolean([vr["on"]], [t < 50.0])
        fmu.doStep(t, h)
        values = fmu.getReal([vr[n] for n in names])
        rows.append([t + h, throttle_at(t)] + list(values))
    fmu.terminate()
    fmu.freeInstance()

    csv_path = out / "engine_scenario.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time_s", "throttle"] + names)
        w.writerows(rows)

    time = [r[0] for r in rows]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    axes[0].plot(time, [r[1] for r in rows])
    axes[0].set_ylabel("throttle (1)")
    axes[1].plot(time, [r[2] * 60 / (2 * 3.141592653589793) for r in rows])
    axes[1].set_ylabel("speed (rpm)")
    axes[2].plot(time, [r[2] * r[3] / 1e3 for r in rows])
    axes[2].set_ylabel("developed power (kW)")
    axes[3].plot(time, [r[5] for r in rows])
    axes[3].set_ylabel("fuel mass (kg)")
    axes[3].set_xlabel("time (s)")
    fig.suptitle("EngineSpeedOut with a propeller-law load, through fmpy")
    fig.tight_layout()
    png_path = out / "engine_scenario.png"
    fig.savefig(png_path, dpi=100)
    print(f"wrote {csv_path} and {png_path}")


if __name__ == "__main__":
    main()
