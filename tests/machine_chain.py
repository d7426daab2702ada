"""A machine controller's commands through ControlledConverter into its
machine (PmsmDq or InductionDq), wired as a master wires them: one FMU
instance each, values passed by name in causal order. Shared by the PM and
induction machine tests."""

import math

from helpers import Slave


class Chain:
    def __init__(self, controller, converter, machine):
        self.c, self.k, self.m = controller, converter, machine

    def run(self, speed, bus_voltage=600.0, step=None, **command):
        """One communication point: the command in, every block evaluated in
        causal order (and, with `step`, each block stepped after its inputs)."""
        def advance(s):
            if step:
                s.step(step)

        self.c.set({"shaft.speed": speed, **command})
        if "bus.voltage" in self.c.u.var:
            self.c.set({"bus.voltage": bus_voltage})
        advance(self.c)
        self.k.set({"vqs.command": self.c.get("vqs.command"), "vds.command": self.c.get("vds.command"),
                    "bus.voltage": bus_voltage})
        machine_inputs = {"vqs": self.k.get("vqs"), "vds": self.k.get("vds"), "shaft.speed": speed}
        # The induction machine takes the frame's frequency from its controller; the PM machine computes it.
        if self.m.u.var["omegaE"].causality == "input":
            machine_inputs["omegaE"] = self.c.get("omegaE")
        self.m.set(machine_inputs)
        advance(self.m)
        self.k.set({"iqs": self.m.get("iqs"), "ids": self.m.get("ids")})
        advance(self.k)
        return self

    def stator_current(self):
        return math.hypot(self.m.get("iqs"), self.m.get("ids"))


def chains(fmus, machine):
    """The body of a `chain` fixture: yields a factory of fresh chains
    (controller -> ControlledConverter -> `machine`) and frees them after."""
    slaves = []

    def make(controller, **start_values):
        c = Slave(fmus[controller], "controller").initialize(start_values)
        k = Slave(fmus["ControlledConverter"], "converter").initialize()
        m = Slave(fmus[machine], "machine").initialize()
        slaves.extend([c, k, m])
        return Chain(c, k, m)

    yield make
    for s in slaves:
        s.free()
