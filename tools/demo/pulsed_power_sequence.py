"""A pulsed-power sequence on the notional vehicle's buses: the pulse forming
network (PulseFormingNetwork) charged from the 600 V main bus (Battery)
through a DcDcConverter, three 2 MJ shots fired by the PulsedWeapon, all five
FMUs from dist/ with their defaults, driven through fmpy at a fixed 10 ms
step. Writes OUT/pulsed_power_sequence.png and .csv and prints the energy
balance, which it checks.

Wiring, and why. The PFN's own ports include its charger: it takes
`bus.voltage` and outputs the `bus.current` that charger draws,
v i / (chargeEfficiency bus.voltage), so it sits on a DC bus and needs a
block that holds that bus's voltage. The DcDcConverter holds no voltage (both
its bus voltages are inputs), so "charging from the bus through a
DcDcConverter" is two buses, each with its holder (the bus convention of
docs/conventions.md, no sign change on any connection):

    Battery (main bus) --high-- DcDcConverter --low-- FilterCapacitor (PFN's
    charging bus, a 600 V DC link) -- PulseFormingNetwork <- PulsedWeapon

- main bus: Battery `bus.voltage` -> DcDcConverter `high.voltage`;
  DcDcConverter `high.current` -> Battery `bus.current` (the only load here).
- charging bus: FilterCapacitor `bus.voltage` -> DcDcConverter `low.voltage`,
  PFN `bus.voltage`; PFN `bus.current` + DcDcConverter `low.current`
  (negative: it feeds the link) -> FilterCapacitor `bus.current`.
- PulsedWeapon `shot.fire` -> PFN `fire`. Its shot file is the first three
  shots of the shipped notional burst (shots_railgun_burst.json: 2 MJ at
  0, 8, 16 s after the trigger), written to OUT/pulsed_power_shots.json;
  the trigger rises at 9 s, when the PFN is full.

So the DcDcConverter is the isolated stage between the main bus and the
weapon's DC link (efficiency 0.93) and the PFN's charger the step-up stage
from the link to the capacitor (0.95): two stages, each loss counted once.
The script is the controller the blocks leave to the master: the PFN is
charged at a commanded current, currentMax (100 A) bounded by a 300 kW
charger rating on the link (the shot file's "300 kW charger on the DC bus"),
stopping exactly at the rated 10 kV (soc 1; the PFN does not stop itself);
the DcDcConverter's power.command feeds the link forward what the PFN draws
plus its bleeder, with a proportional correction (time constant 0.1 s) that
holds it at 600 V. The Battery's terminal voltage depends on its current
(feedthrough) and the converter's current on that voltage: that loop is
solved by fixed-point iteration at each communication point.

Energy balance (J, over the run): the battery's chemical energy drawn (the
fall of its energy.stored, the integral of its OCV over the charge) =
shots + energy left in the PFN and the link + losses (battery resistance,
converter, PFN charger, link bleeder) + residual. Every term is a block
output; the residual is the coupling's. Each current is held over a step
(zero-order hold) while the PFN's own draw rises with its voltage within
the step, so the link pays the PFN i^2 h^2 / (2 C eta) per step less than
the PFN integrates (v is linear in time at a held current: Hayt, Kemmerly,
Durbin, Engineering Circuit Analysis, section 7.1); and the battery's
voltage drifts down over a step while the converter's current,
power.command / high.voltage, is held, so it delivers a little less than
power.command. Both defects are computed from the blocks' outputs at the
two ends of each step. The script asserts that the residual is those
defects to 1e-9 of the energy drawn, and that the residual itself is below
0.5 % of it (about 0.14 % at 10 ms; it falls with the step, O(h): about
0.014 % with --step 0.001). It also asserts three shots, each releasing
the energy the weapon asked for (the PFN full), and no overcharge.

Sources: the IMPACT Toolbox v3.00 summary, sections 7 (DC to DC Converter,
Filter Capacitor), 8 (Pulse Forming Network) and 9 (Pulsed Weapon); the
bus convention of docs/conventions.md.

usage: pulsed_power_sequence.py [--out DIR] [--step H]
"""

import argparse
import csv
import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from fmi_callbacks import Log, callbacks_with  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]

T_END_S = 35.0
TRIGGER_S = 9.0  # the PFN, empty at 0 s, is full at about 7.6 s
SHOTS = 3
CHARGER_POWER_W = 300e3  # the PFN charger's rating on the link
# Charged to the rated voltage less a rounding margin: the PFN flags overcharged at soc > 1 with no tolerance,
# and a step landing exactly on the rating ends a few ulps above it.
V_TARGET = 1.0 - 1e-12
LINK_VOLTAGE_V = 600.0
LINK_TIME_CONSTANT_S = 0.1
# Stated tolerances of the balance (fractions of the energy drawn from the battery).
COUPLING_TOLERANCE = 0.005  # the residual: the O(h) defects of the zero-order hold at the ports
CLOSURE_TOLERANCE = 1e-9  # what is left once those defects are accounted for


class Fmu:
    """One initialized instance from dist/, its variables by name, its log messages kept."""

    def __init__(self, identifier, instance, **start):
        path = ROOT / "dist" / f"{identifier}.fmu"
        md = read_model_description(str(path))
        self.var = {v.name: v for v in md.modelVariables}
        self.unzipped = extract(str(path))
        self.log = Log()
        self.callbacks = callbacks_with(self.log)
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipped, modelIdentifier=identifier,
                               instanceName=instance)
        self.slave.instantiate(callbacks=self.callbacks)
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for name, value in start.items():
            self.set(name, value)
        self.slave.exitInitializationMode()

    def set(self, name, value):
        v = self.var[name]
        setter = {"Real": self.slave.setReal, "Boolean": self.slave.setBoolean,
                  "Integer": self.slave.setInteger, "String": self.slave.setString}[v.type]
        setter([v.valueReference], [value])

    def get(self, name):
        v = self.var[name]
        getter = {"Real": self.slave.getReal, "Boolean": self.slave.getBoolean,
                  "Integer": self.slave.getInteger}[v.type]
        return getter([v.valueReference])[0]

    def start(self, name):
        return float(self.var[name].start)

    def step(self, t, h):
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out")
    parser.add_argument("--step", type=float, default=0.01, help="communication step (s), default 0.01")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    h = args.step

    # The first three shots of the shipped burst, as a shot file of their own.
    weapon_dir = pathlib.Path(extract(str(ROOT / "dist" / "PulsedWeapon.fmu")))
    burst = json.loads((weapon_dir / "resources" / "shots_railgun_burst.json").read_text())
    shot_file = (out / "pulsed_power_shots.json").resolve()
    shot_file.write_text(json.dumps({
        "description": f"The first {SHOTS} shots of shots_railgun_burst.json (written by pulsed_power_sequence.py)",
        "offset": burst["offset"][:SHOTS], "energy": burst["energy"][:SHOTS]}, indent=2) + "\n")

    battery = Fmu("Battery", "battery")
    converter = Fmu("DcDcConverter", "converter")
    link = Fmu("FilterCapacitor", "link", voltageInitial=LINK_VOLTAGE_V)
    pfn = Fmu("PulseFormingNetwork", "pfn")
    weapon = Fmu("PulsedWeapon", "weapon", shotFile=str(shot_file))
    blocks = [battery, converter, link, pfn, weapon]

    c_pfn, v_rated = pfn.start("capacitance"), pfn.start("voltageRated")
    i_max, eta_pfn = pfn.start("currentMax"), pfn.start("chargeEfficiency")
    eta_dc = converter.start("efficiency")
    c_link, r_link = link.start("capacitance"), link.start("resistance")

    names = ["time_s", "pfn.voltage_V", "pfn.soc", "pfn.energy_J", "pfn.charge.current_A", "pfn.fire",
             "pfn.bus.current_A", "pfn.shot.energy_J", "weapon.shot.energy_J", "converter.power.command_W",
             "converter.high.current_A", "converter.low.current_A", "converter.power.loss_W",
             "link.bus.voltage_V", "link.bus.current_A", "battery.bus.voltage_V", "battery.bus.current_A",
             "battery.soc", "battery.power.loss_W", "energy.battery_J", "energy.shots_J", "energy.losses_J"]
    rows = []
    e = dict(chem=0.0, batt_loss=0.0, dc_loss=0.0, charger_loss=0.0, bleeder=0.0, shots=0.0, defect=0.0,
             defect_battery=0.0)
    e_pfn0, e_link0 = pfn.get("energy"), link.get("energy")
    shot_log = []  # (time, asked by the weapon, released by the PFN)
    fire_pending = None
    overcharged = False

    # Row k: the outputs at t_k, the inputs (and so the currents) held over [t_k, t_k + h), the energies to t_k.
    n = int(round(T_END_S / h))
    for k in range(n + 1):
        t = k * h
        # The weapon's shot of the step that ended here fires the PFN in the step that starts here.
        fire = weapon.get("shot.fire")
        asked = weapon.get("shot.energy")
        v_pfn = pfn.get("voltage")
        v_link = link.get("bus.voltage")

        # Charge at a commanded current: currentMax, bounded by the charger rating, stopping at the rated voltage.
        v_from = 0.0 if fire else v_pfn  # a shot fired here empties the PFN first
        i_cmd = min(i_max, eta_pfn * CHARGER_POWER_W / v_from if v_from > 0 else i_max,
                    max(0.0, c_pfn * (V_TARGET * v_rated - v_from) / h))
        pfn.set("charge.current", i_cmd)
        pfn.set("fire", fire)
        pfn.set("bus.voltage", v_link)
        i_pfn = pfn.get("bus.current")
        e_pfn_start = 0.0 if fire else pfn.get("energy")

        # Feed the link what the PFN and the bleeder draw, and pull it back to 600 V.
        i_feed = i_pfn + v_link / r_link + c_link * (LINK_VOLTAGE_V - v_link) / LINK_TIME_CONSTANT_S
        p_cmd = v_link * i_feed / eta_dc
        converter.set("power.command", p_cmd)
        converter.set("low.voltage", v_link)
        # The main bus: battery voltage <-> converter current, a fixed point.
        v_batt = battery.get("bus.voltage")
        for _ in range(50):
            converter.set("high.voltage", v_batt)
            i_batt = converter.get("high.current")
            battery.set("bus.current", i_batt)
            v_new = battery.get("bus.voltage")
            if abs(v_new - v_batt) <= 1e-12 * abs(v_new):
                v_batt = v_new
                break
            v_batt = v_new
        else:
            raise RuntimeError(f"the main bus did not converge at t = {t} s")
        converter.set("high.voltage", v_batt)
        i_batt = converter.get("high.current")
        battery.set("bus.current", i_batt)
        i_low, dc_loss = converter.get("low.current"), converter.get("power.loss")
        link.set("bus.current", i_pfn + i_low)
        weapon.set("trigger", t >= TRIGGER_S - 0.5 * h)

        losses = e["batt_loss"] + e["dc_loss"] + e["charger_loss"] + e["bleeder"]
        rows.append([t, v_pfn, pfn.get("soc"), pfn.get("energy"), i_cmd, int(fire), i_pfn, pfn.get("shot.energy"),
                     asked, p_cmd, i_batt, i_low, dc_loss, v_link, i_pfn + i_low, v_batt, i_batt,
                     battery.get("soc"), battery.get("power.loss"), e["chem"], e["shots"], losses])
        if k == n:
            break
        start = dict(stored=battery.get("energy.stored"), batt_loss=battery.get("power.loss"),
                     bleeder=link.get("power.loss"))
        for b in blocks:
            b.step(t, h)

        # The step's energies, from the outputs at its two ends.
        e["chem"] += start["stored"] - battery.get("energy.stored")
        e["batt_loss"] += 0.5 * h * (start["batt_loss"] + battery.get("power.loss"))
        e["bleeder"] += 0.5 * h * (start["bleeder"] + link.get("power.loss"))
        e["dc_loss"] += dc_loss * h
        # The battery's voltage drifts over the step while the converter's current, p_cmd / v_batt, is held.
        e["defect_battery"] += p_cmd * h - 0.5 * h * i_batt * (v_batt + battery.get("bus.voltage"))
        shot = pfn.get("shot.energy")
        gain = pfn.get("energy") - e_pfn_start  # what the capacitor gained over the step
        e["charger_loss"] += gain * (1.0 / eta_pfn - 1.0)
        e["shots"] += shot
        # The PFN's draw over the step (gain / eta) less what the link paid at the held current.
        e["defect"] += gain / eta_pfn - i_pfn * v_link * h
        overcharged |= pfn.get("overcharged")
        if fire:
            fire_pending = (t, asked)
        if shot > 0.0:
            shot_log.append((fire_pending[0], fire_pending[1], shot))

    # The balance.
    d_stored = pfn.get("energy") - e_pfn0 + link.get("energy") - e_link0
    for b in blocks:
        b.close()
    losses = e["batt_loss"] + e["dc_loss"] + e["charger_loss"] + e["bleeder"]
    residual = e["chem"] - (e["shots"] + d_stored + losses)
    defects = e["defect"] + e["defect_battery"]
    print(f"pulsed_power_sequence: {len(shot_log)} shots, battery {e['chem'] / 1e6:.4f} MJ drawn = "
          f"shots {e['shots'] / 1e6:.4f} MJ + stored {d_stored / 1e6:.4f} MJ + losses {losses / 1e6:.4f} MJ "
          f"(battery {e['batt_loss'] / 1e6:.4f}, converter {e['dc_loss'] / 1e6:.4f}, "
          f"PFN charger {e['charger_loss'] / 1e6:.4f}, bleeder {e['bleeder'] / 1e6:.5f}) "
          f"+ residual {residual:.1f} J ({100 * residual / e['chem']:.3f} %; held currents: {-e['defect']:.1f} J at "
          f"the PFN, {-e['defect_battery']:.1f} J at the battery, leaving {residual + defects:.1e} J)")

    messages = [(b.slave.instanceName, s, m) for b in blocks for _, s, _, m in b.log.messages if s >= 1]
    for name, status, text in messages:
        print(f"  {name} (status {status}): {text}")
    assert len(shot_log) == SHOTS, shot_log
    for t_fire, asked, released in shot_log:
        assert abs(released - asked) <= 1e-9 * asked, f"shot at {t_fire} s: {released} J released, {asked} J asked"
    assert not overcharged, "the PFN went past soc 1"
    assert abs(residual) <= COUPLING_TOLERANCE * e["chem"], residual
    assert abs(residual + defects) <= CLOSURE_TOLERANCE * e["chem"], (residual, defects)

    csv_path = out / "pulsed_power_sequence.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        w.writerows(rows)

    col = {name: [r[i] for r in rows] for i, name in enumerate(names)}
    time = col["time_s"]
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    ax = axes[0]
    ax.plot(time, [v / 1e3 for v in col["pfn.voltage_V"]], color="C0")
    ax.set_ylabel("PFN voltage (kV)", color="C0")
    ax.set_ylim(0, 11)
    ax2 = ax.twinx()
    ax2.plot(time, col["pfn.soc"], color="C1", linestyle="--")
    ax2.set_ylabel("PFN soc (1)", color="C1")
    ax2.set_ylim(0, 1.1)
    for t_fire, _, _ in shot_log:
        for a in axes:
            a.axvline(t_fire, color="0.6", linewidth=0.8, linestyle=":")
    ax.set_title("PulseFormingNetwork: charged at currentMax (100 A) within a 300 kW charger rating, "
                 "emptied by each shot", fontsize=10)

    ax = axes[1]
    ax.plot(time, col["battery.bus.current_A"], drawstyle="steps-post", label="main bus: battery current (= converter high.current)")
    ax.plot(time, col["pfn.bus.current_A"], drawstyle="steps-post", label="link: PFN bus.current (drawn)")
    ax.plot(time, col["converter.low.current_A"], drawstyle="steps-post", label="link: converter low.current (feeding, < 0)")
    ax.plot(time, col["link.bus.current_A"], drawstyle="steps-post", label="link: net current into FilterCapacitor", linewidth=0.8)
    ax.axhline(0, color="k", linewidth=0.5)
    ax.set_ylabel("bus current (A)")
    ax.set_ylim(-700, 1000)
    ax.legend(loc="upper center", fontsize=8, ncol=2)

    ax = axes[2]
    ax.plot(time, col["battery.bus.voltage_V"], label="main bus (Battery terminal)")
    ax.plot(time, col["link.bus.voltage_V"], label="link (FilterCapacitor)")
    ax.set_ylabel("bus voltage (V)")
    ax.set_ylim(540, 690)
    ax.legend(loc="lower center", fontsize=8, ncol=2)
    ax2 = ax.twinx()
    ax2.plot(time, [100 * s for s in col["battery.soc"]], color="C2", linestyle="--")
    ax2.set_ylabel("battery soc (%)", color="C2")

    ax = axes[3]
    ax.plot(time, [x / 1e6 for x in col["energy.battery_J"]], label="drawn from the battery (chemical)")
    ax.plot(time, [x / 1e6 for x in col["energy.shots_J"]], label="delivered in shots")
    ax.plot(time, [x / 1e6 for x in col["energy.losses_J"]], label="losses")
    ax.bar([s[0] for s in shot_log], [s[2] / 1e6 for s in shot_log], width=0.4, color="C3", alpha=0.6,
           label="shot energy (PFN shot.energy)")
    for t_fire, _, released in shot_log:
        ax.annotate(f"{released / 1e6:.3f} MJ", (t_fire, released / 1e6), textcoords="offset points",
                    xytext=(4, 4), fontsize=8)
    ax.set_ylabel("energy (MJ)")
    ax.set_xlabel("time (s)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_xlim(0, T_END_S)
    fig.suptitle(f"Battery -> DcDcConverter -> DC link -> PulseFormingNetwork, {len(shot_log)} shots of the "
                 f"PulsedWeapon (h = {h * 1e3:g} ms)\nbattery {e['chem'] / 1e6:.3f} MJ = shots "
                 f"{e['shots'] / 1e6:.3f} + stored {d_stored / 1e6:.3f} + losses {losses / 1e6:.3f} MJ, "
                 f"residual {residual / 1e3:.2f} kJ ({100 * residual / e['chem']:.2f} %)", fontsize=10)
    fig.tight_layout()
    png_path = out / "pulsed_power_sequence.png"
    fig.savefig(png_path, dpi=100)
    print(f"wrote {csv_path} and {png_path}")


if __name__ == "__main__":
    main()
