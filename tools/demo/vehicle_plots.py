"""The demonstration vehicle's mission plots (PNG), from what
vehicle_mission.simulate records: speed against the reference, engine and
generator power, battery SOC and bus voltage, motor torques, the weapon's
shots with the PFN voltage, coolant and motor temperatures; each in its own
file and all six in one overview."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

KELVIN_0_DEGC = 273.15
NOMINAL_BUS_V = 600.0
BUS_BAND = 0.15  # the issue's +-15 % of nominal


def _minutes(r):
    return r["time"] / 60.0


def speed(ax, r, limits):
    ax.plot(_minutes(r), 3.6 * r["mission.speed.reference"], lw=1.0, color="0.5", label="reference")
    ax.plot(_minutes(r), 3.6 * r["vehicle.speed"], lw=0.8, color="C0", label="vehicle")
    ax.set_ylabel("speed (km/h)")
    ax.set_title("Speed against the mission's reference")
    ax.legend(loc="upper right")


def power(ax, r, limits):
    t = _minutes(r)
    engine_kw = -1e-3 * r["generator.shaft.torque"] * r["engine.shaft.speed"]
    ax.plot(t, 1e-3 * r["controller.power.demand"], lw=0.5, color="0.7", label="bus demand (controller)")
    ax.plot(t, engine_kw, lw=0.9, color="C3", label="engine shaft power")
    ax.plot(t, -1e-3 * r["generator.power.electric"], lw=0.9, color="C2", label="generator to the bus")
    ax.set_ylabel("power (kW)")
    ax.set_title("Engine and generator power")
    ax.legend(loc="upper right", fontsize=8)


def battery(ax, r, limits):
    t = _minutes(r)
    ax.plot(t, r["battery.soc"], color="C0", lw=0.9, label="soc")
    for level in limits["soc band"]:
        ax.axhline(level, color="C0", lw=0.6, ls=":")
    ax.set_ylabel("battery soc", color="C0")
    ax.set_title("Battery state of charge (band dotted) and bus voltage (+-15 % of 600 V dashed)")
    ax2 = ax.twinx()
    ax2.plot(t, r["battery.bus.voltage"], color="C1", lw=0.5)
    for level in (NOMINAL_BUS_V * (1 - BUS_BAND), NOMINAL_BUS_V * (1 + BUS_BAND)):
        ax2.axhline(level, color="C1", lw=0.6, ls="--")
    ax2.set_ylabel("bus voltage (V)", color="C1")


def torques(ax, r, limits):
    t = _minutes(r)
    ax.plot(t, r["motorLeft.shaft.torque"], lw=0.8, color="C0", label="left motor")
    ax.plot(t, r["motorRight.shaft.torque"], lw=0.8, ls="--", color="C1", label="right motor")
    ax.set_ylabel("torque (N.m)")
    ax.set_title("Traction motor torques (negative: regenerating) and brake")
    ax2 = ax.twinx()
    ax2.plot(t, r["controller.brake.command"], lw=0.6, color="C3")
    ax2.set_ylabel("brake command", color="C3")
    ax2.set_ylim(-0.05, 2.0)
    ax.legend(loc="upper right", fontsize=8)


def _shot_indices(r):
    return np.flatnonzero(np.diff(r["weapon.shotsFired"]) > 0) + 1


def weapon(ax, r, limits):
    t = r["time"]
    shots = _shot_indices(r)
    ax.plot(_minutes(r), 1e-3 * r["pfn.voltage"], lw=0.8, color="C4", label="PFN voltage")
    ax.plot(t[shots] / 60.0, np.full(len(shots), 10.5), "v", color="C3", ms=4,
            label=f"shots ({int(r['weapon.shotsFired'][-1])})")
    ax.set_ylim(0, 12)
    ax.set_ylabel("PFN voltage (kV)")
    ax.set_title("Weapon shots and the pulse forming network's voltage")
    ax.legend(loc="lower right", fontsize=8)


def weapon_events(r, path: pathlib.Path, window_s: float = 50.0):
    """One panel per weapon event (shots more than window_s apart start a
    new one): the PFN voltage, the shots and the bus voltage."""
    t = r["time"]
    shots = _shot_indices(r)
    starts = [k for j, k in enumerate(shots) if j == 0 or t[k] - t[shots[j - 1]] > window_s]
    fig, axes = plt.subplots(1, max(len(starts), 1), figsize=(4 * max(len(starts), 1), 3.2), squeeze=False)
    for ax, k in zip(axes[0], starts):
        m = (t >= t[k] - 5.0) & (t <= t[k] + window_s)
        ax.plot(t[m], 1e-3 * r["pfn.voltage"][m], color="C4", lw=0.9, label="PFN (kV)")
        fired = shots[(t[shots] >= t[k]) & (t[shots] <= t[k] + window_s)]
        ax.plot(t[fired], np.full(len(fired), 10.6), "v", color="C3", ms=5, label=f"{len(fired)} shots")
        ax.set_ylim(0, 12)
        ax.set_xlabel("time (s)")
        ax2 = ax.twinx()
        ax2.plot(t[m], r["battery.bus.voltage"][m], color="C1", lw=0.6)
        ax2.set_ylim(NOMINAL_BUS_V * (1 - BUS_BAND), NOMINAL_BUS_V * (1 + BUS_BAND))
        ax2.set_ylabel("bus voltage (V)", color="C1")
        ax.legend(loc="lower left", fontsize=7)
    axes[0][0].set_ylabel("PFN voltage (kV)")
    fig.suptitle("Weapon events: the PFN recharged between the shots, the bus within +-15 %")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def thermal(ax, r, limits):
    t = _minutes(r)
    for name, label in (("hxLeft.solid.temperature", "left motor"), ("hxRight.solid.temperature", "right motor"),
                        ("sump.temperature", "coolant (sump)"),
                        ("radiator.coolant.outletTemperature", "radiator outlet")):
        ax.plot(t, r[name] - KELVIN_0_DEGC, lw=0.9, label=label)
    ax.set_ylabel("temperature (degC)")
    ax.set_title("Motor and coolant temperatures")
    ax.legend(loc="upper right", fontsize=8)


PANELS = {"speed": speed, "power": power, "battery": battery, "torques": torques, "weapon": weapon,
          "thermal": thermal}


def write(result: dict, out: pathlib.Path, limits: dict, prefix: str = "vehicle_") -> list[pathlib.Path]:
    """One PNG per panel and the overview; returns the paths."""
    paths = []
    for name, panel in PANELS.items():
        if name == "weapon":
            paths.append(weapon_events(result, out / f"{prefix}{name}.png"))
            continue
        fig, ax = plt.subplots(figsize=(10, 3.2))
        panel(ax, result, limits)
        ax.set_xlabel("time (min)")
        fig.tight_layout()
        path = out / f"{prefix}{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    fig, axes = plt.subplots(len(PANELS), 1, figsize=(11, 2.6 * len(PANELS)), sharex=True)
    for ax, panel in zip(axes, PANELS.values()):
        panel(ax, result, limits)
    axes[-1].set_xlabel("time (min)")
    fig.tight_layout()
    path = out / f"{prefix}mission.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    paths.append(path)
    return paths
