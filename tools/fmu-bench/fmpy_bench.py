"""The fmpy columns of the step-cost benchmark, for every plan line
that is an extracted FMU (tools/fmu-bench/plan.py):

- fmpy_slave: fmpy's FMU2Slave as the master, the same loop as the C
  harness (setReal of every Real input, doStep, getReal of every Real output),
  runs of at most the DefaultExperiment on fresh instances, only the step
  loop timed, repetitions of about --target-ms;
- fmpy_simulate: one whole simulate_fmu() of the DefaultExperiment on the
  extracted FMU (validate=False: reading the XML, loading the binary,
  instantiating, stepping and recording every Real output are all in the
  figure), divided by its number of steps.

Repetitions of all FMUs are interleaved. One JSON line per FMU and column
(ns per step, like the native columns).

usage: fmpy_bench.py --plan PLAN [--target-ms MS] [--reps N] [--simulate-reps N]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys
import time

from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

PROBE_STEPS = 2000


class PlanLine:
    def __init__(self, line: str):
        f = line.rstrip("\n").split("\t")
        if len(f) != 10:
            raise ValueError(f"a plan line has 10 tab-separated fields, this one {len(f)}")
        self.identifier, self.so_path, self.fmu_dir, self.guid = f[0], f[1], pathlib.Path(f[2]), f[3]
        self.start, self.stop, self.step = float(f[4]), float(f[5]), float(f[6])
        parse = lambda s, t: [] if s in ("-", "") else [t(x) for x in s.split(",")]
        self.in_vrs, self.in_values, self.out_vrs = parse(f[7], int), parse(f[8], float), parse(f[9], int)
        self.steps_per_run = max(1, round((self.stop - self.start) / self.step))


class SlaveJob:
    """The FMU2Slave loop of one FMU."""

    column = "fmpy_slave"

    def __init__(self, plan: PlanLine):
        self.plan = plan
        self.samples: list[float] = []
        self.steps = 0
        self.runs = 0
        self.error = None

    def run(self, steps: int) -> float:
        p = self.plan
        slave = FMU2Slave(guid=p.guid, unzipDirectory=str(p.fmu_dir), modelIdentifier=p.identifier,
                          instanceName="bench")
        slave.instantiate(loggingOn=False)
        try:
            slave.setupExperiment(startTime=p.start)
            slave.enterInitializationMode()
            if p.in_vrs:
                slave.setReal(p.in_vrs, p.in_values)
            slave.exitInitializationMode()
            set_real, do_step, get_real = slave.setReal, slave.doStep, slave.getReal
            in_vrs, in_values, out_vrs, start, h = p.in_vrs, p.in_values, p.out_vrs, p.start, p.step
            t0 = time.perf_counter_ns()
            for k in range(steps):
                set_real(in_vrs, in_values)
                do_step(start + k * h, h)
                out = get_real(out_vrs)
            t1 = time.perf_counter_ns()
            if not all(math.isfinite(y) for y in out):
                raise RuntimeError(f"an output is not finite after the run: {out}")
            slave.terminate()
        finally:
            slave.freeInstance()
        return float(t1 - t0)

    def repetition(self, steps: int) -> float:
        done, runs, ns = 0, 0, 0.0
        while done < steps:
            n = min(steps - done, self.plan.steps_per_run)
            ns += self.run(n)
            done += n
            runs += 1
        self.runs = runs
        return ns / steps

    def prepare(self, target_ms: float):
        try:
            ns = self.repetition(min(PROBE_STEPS, self.plan.steps_per_run))
            self.steps = max(1, math.ceil(target_ms * 1e6 / max(ns, 1.0)))
        except Exception as e:  # noqa: BLE001 - reported in the table
            self.error = f"{type(e).__name__}: {e}"

    def repeat(self):
        if self.error is None:
            try:
                self.samples.append(self.repetition(self.steps))
            except Exception as e:  # noqa: BLE001
                self.error = f"{type(e).__name__}: {e}"

    def result(self) -> dict:
        out = {"identifier": self.plan.identifier, "column": self.column}
        if self.error is not None:
            return out | {"error": self.error}
        return out | {"ns_per_step": self.samples, "steps_per_rep": self.steps, "runs_per_rep": self.runs,
                      "error": None}


class SimulateJob(SlaveJob):
    """One whole simulate_fmu() of the DefaultExperiment."""

    column = "fmpy_simulate"

    def __init__(self, plan: PlanLine):
        super().__init__(plan)
        md = read_model_description(str(plan.fmu_dir / "modelDescription.xml"))
        name = {v.valueReference: v.name for v in md.modelVariables}
        self.start_values = {name[vr]: x for vr, x in zip(plan.in_vrs, plan.in_values)}
        self.outputs = [name[vr] for vr in plan.out_vrs]

    def repetition(self, steps: int) -> float:
        p = self.plan
        t0 = time.perf_counter_ns()
        result = simulate_fmu(str(p.fmu_dir), validate=False, start_time=p.start, stop_time=p.stop,
                              step_size=p.step, output_interval=p.step, fmi_type="CoSimulation",
                              start_values=self.start_values, output=self.outputs)
        t1 = time.perf_counter_ns()
        if len(result) < p.steps_per_run:
            raise RuntimeError(f"simulate_fmu returned {len(result)} rows for {p.steps_per_run} steps")
        self.runs = 1
        return (t1 - t0) / p.steps_per_run

    def prepare(self, target_ms: float):
        self.steps = self.plan.steps_per_run
        self.repeat()  # warm-up, not kept
        self.samples.clear()


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--plan", required=True, type=pathlib.Path)
    parser.add_argument("--target-ms", type=float, default=25.0)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--simulate-reps", type=int, default=3)
    args = parser.parse_args()
    plans = [PlanLine(l) for l in args.plan.read_text().splitlines() if l and not l.startswith("#")]
    plans = [p for p in plans if (p.fmu_dir / "modelDescription.xml").is_file()]
    slaves = [SlaveJob(p) for p in plans]
    simulations = [SimulateJob(p) for p in plans]
    for job in slaves + simulations:
        job.prepare(args.target_ms)
    for r in range(max(args.reps, args.simulate_reps)):
        for job in slaves if r < args.reps else []:
            job.repeat()
        for job in simulations if r < args.simulate_reps else []:
            job.repeat()
    for job in slaves + simulations:
        print(json.dumps(job.result()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
