"""Robustness of every FMU in dist/, through the real exported C
functions: the fuzz driver tools/fmu-fuzz (a few seconds per library here;
`make fuzz` runs 10^6 sequences per library), leaks and invalid accesses
under valgrind, 64 instances on 8 threads, FMU states carried across
processes, and the logger's word on every error path.

A library is the set of FMUs whose binaries are byte-identical copies of
one cdylib; the fuzzer dlopens it once and reaches each block by its GUID.
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zipfile

import pytest
from fmpy.fmi1 import FMICallException

from helpers import DIST, ROOT, SUBPROCESS_PYTHONPATH, Slave, default_step, fmu_paths, unpack

FUZZ = ROOT / "tools" / "fmu-fuzz"
# A fixed number of sequences (not seconds), so that a run is the same on a
# busy machine as on an idle one: about 3 s per library under ASan.
FUZZ_SEQUENCES = int(os.environ.get("FUZZ_SEQUENCES", "4000"))
VALGRIND_CYCLES = int(os.environ.get("VALGRIND_CYCLES", "100"))
# Every (function, state) pair the fuzzer can reach: 31 functions in the 5
# states these FMUs enter (StepFailed needs a Discard and Fatal a panic;
# neither happens); with Model Exchange, 41 functions (each called on
# instances of both interfaces) in those and EventMode, ContinuousTimeMode.
REACHABLE_PAIRS = 31 * 5
REACHABLE_PAIRS_WITH_MODEL_EXCHANGE = 41 * 7


def library_groups() -> dict[str, list[pathlib.Path]]:
    """FMUs grouped by the SHA-256 of their binary, named by the first FMU."""
    groups: dict[str, list[pathlib.Path]] = {}
    for path in fmu_paths():
        with zipfile.ZipFile(path) as z:
            ident = path.stem
            digest = hashlib.sha256(z.read(f"binaries/linux64/{ident}.so")).hexdigest()
        groups.setdefault(digest, []).append(path)
    return {members[0].stem: members for members in sorted(groups.values())}


LIBRARIES = library_groups()


@pytest.fixture(scope="session")
def fuzz_work():
    """Builds the driver (plain, ASan+UBSan, and one with a deliberately
    wrong state table) and writes a spec for every FMU, in a directory of
    this session's own."""
    if not shutil.which("gcc"):
        pytest.skip("gcc is not installed")
    work = pathlib.Path(tempfile.mkdtemp(prefix="impact-fmu-fuzz-"))
    subprocess.run(["bash", str(FUZZ / "run.sh"), "build", "--work", str(work)], check=True, cwd=ROOT)
    yield work
    shutil.rmtree(work, ignore_errors=True)


def specs_of(work: pathlib.Path, fmus: list[pathlib.Path]) -> list[str]:
    return [str(work / "specs" / f"{p.stem}.spec") for p in fmus]


def run_json(cmd: list[str], timeout: float, env: dict | None = None) -> tuple[int, list[dict], str]:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env={**os.environ, **(env or {})})
    rows = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    return proc.returncode, rows, proc.stderr


# --------------------------------------------------------------------- the state table


# The states each interface never enters (ModelState::belongs_to).
FOREIGN_STATES = {"ME": {"StepComplete", "StepFailed"}, "CS": {"EventMode", "ContinuousTimeMode"}}


def rust_state_table(interface: str) -> dict[str, set[str]]:
    """FmiFunction::allowed_in of crates/fmu-runtime/src/state_machine.rs,
    read from the source, for one interface ("CS" or "ME"): function name ->
    the names of its states. The other interface's own functions
    (FmiFunction::interfaces) and states are left out."""
    src = (ROOT / "crates/fmu-runtime/src/state_machine.rs").read_text()
    src = re.sub(r"//[^\n]*", "", src)
    src = src[: src.index("#[cfg(test)]")]
    abbreviations = dict(re.findall(r"const (\w+): u16 = ModelState::(\w+)\.bit\(\);", src))
    names = dict(re.findall(r"FmiFunction::(\w+) => \"(fmi2\w+)\"", src))
    interfaces = src[src.index("pub const fn interfaces") : src.index("pub const fn allowed_in")]
    other_only = {
        variant.strip()
        for left in re.findall(r"((?:\w+\s*\|\s*)*\w+)\s*=>\s*" + ("CS" if interface == "ME" else "ME") + ",", interfaces)
        for variant in left.split("|")
    }
    body = src[src.index("pub const fn allowed_in") :]
    body = body[body.index("match self") : body.index("\n    }\n}")]
    table: dict[str, set[str]] = {}
    for left, right in re.findall(r"((?:\w+\s*\|\s*)*\w+)\s*=>\s*\{?\s*((?:[A-Z]+\s*\|\s*)*[A-Z]+)\s*\}?", body):
        states = {abbreviations[a.strip()] for a in right.split("|")} - FOREIGN_STATES[interface]
        for variant in left.split("|"):
            if variant.strip() not in other_only:
                table[names[variant.strip()]] = states
    return table


@pytest.mark.parametrize("interface, functions", [("CS", 31), ("ME", 32)])
def test_the_fuzzer_state_table_is_the_runtime_state_table(fuzz_work, interface, functions):
    """Co-Simulation: 22 common functions and 9 of its own; Model Exchange:
    the 22 common ones and its 10."""
    flag = ["--model-exchange"] if interface == "ME" else []
    out = subprocess.run([str(fuzz_work / "bin/fmufuzz"), "table", *flag], capture_output=True, text=True, check=True).stdout
    fuzzer = {line.split()[0]: set(line.split()[1:]) for line in out.splitlines()}
    rust = rust_state_table(interface)
    assert len(rust) == functions, sorted(rust)
    assert fuzzer == rust


def test_the_oracle_notices_a_wrong_state_table(fuzz_work):
    """The same fuzz with fmi2DoStep wrongly allowed in InitializationMode
    must fail: the oracle is awake."""
    group = LIBRARIES[next(iter(LIBRARIES))]
    rc, rows, err = run_json(
        [str(fuzz_work / "bin/fmufuzz-wrong-table"), "fuzz", "--seconds", "1", *specs_of(fuzz_work, group)], 60
    )
    assert rc == 1 and rows[0]["failures"] > 0, err
    assert "fmi2DoStep" in rows[0]["first_failure"]


# --------------------------------------------------------------------- fuzzing


@pytest.mark.parametrize("library", list(LIBRARIES))
def test_fuzzed_call_sequences_find_nothing(fuzz_work, library):
    """A few thousand random call sequences through the ASan+UBSan build:
    every status as the state table and the arguments demand, every error
    message naming its instance, function and culprit, no fmi2Fatal, no
    crash, no hang, no leak (LeakSanitizer at each worker's exit), and every
    instance usable again after reset."""
    group = LIBRARIES[library]
    rc, rows, err = run_json(
        [str(fuzz_work / "bin/fmufuzz-asan"), "fuzz", "--count", str(FUZZ_SEQUENCES), "--name", library,
         *specs_of(fuzz_work, group)],
        600,
        env={"ASAN_OPTIONS": "detect_leaks=1"},
    )
    summary = rows[-1]
    print(json.dumps(summary))
    assert summary["failures"] == 0, f"{summary['first_failure']}\n{err[-4000:]}"
    assert (summary["crashes"], summary["hangs"], summary["leaks"], summary["fatal"]) == (0, 0, 0, 0), err[-4000:]
    assert rc == 0, err[-4000:]
    assert summary["sequences"] == FUZZ_SEQUENCES
    assert summary["expected_errors"] > 0 and summary["status"]["OK"] > 0
    model_exchange = unpack(group[0]).md.modelExchange is not None
    if model_exchange:
        assert summary["me_instances"] > 0.3 * summary["instances"]
    reachable = REACHABLE_PAIRS_WITH_MODEL_EXCHANGE if model_exchange else REACHABLE_PAIRS
    assert summary["covered_function_states"] >= reachable - 3, summary["uncovered"]


def first_fmu_with_states() -> pathlib.Path | None:
    for path in fmu_paths():
        u = unpack(path)
        if any(v.name == "integrator.maxStep" for v in u.md.modelVariables):
            return path
    return None


def test_an_enormous_step_returns(fuzz_work):
    path = first_fmu_with_states()
    if path is None:
        pytest.skip("no FMU with an integrator")
    proc = subprocess.run(
        [str(fuzz_work / "bin/fmufuzz"), "step", str(fuzz_work / "specs" / f"{path.stem}.spec"), "1e300", "3"],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert proc.returncode == 0, proc.stderr


# --------------------------------------------------------------------- memory


@pytest.fixture(scope="session")
def valgrind():
    exe = shutil.which("valgrind")
    if not exe:
        pytest.skip("valgrind is not installed (tools/scripts/install-deps.sh installs it)")
    return exe


def valgrind_cycles(valgrind, fuzz_work, specs, cycles, env=None):
    log = tempfile.NamedTemporaryFile(prefix="valgrind-", suffix=".log", delete=False).name
    proc = subprocess.run(
        [valgrind, "-q", "--leak-check=full", "--errors-for-leak-kinds=definite,indirect",
         "--show-leak-kinds=definite,indirect", "--error-exitcode=99", f"--log-file={log}",
         str(fuzz_work / "bin/fmufuzz"), "cycles", "--cycles", str(cycles), *specs],
        capture_output=True, text=True, timeout=1800, env={**os.environ, **(env or {})},
    )
    report = pathlib.Path(log).read_text()
    os.unlink(log)
    return proc, report


@pytest.mark.parametrize("library", list(LIBRARIES))
def test_no_leak_and_no_invalid_access_under_valgrind(valgrind, fuzz_work, library):
    """valgrind memcheck over cycles of instantiate, initialize, 100 steps,
    every getter, get/serialize/deserialize/set/free state, an error,
    reset, a second run, terminate, free (10^4 cycles per FMU in make fuzz)."""
    proc, report = valgrind_cycles(valgrind, fuzz_work, specs_of(fuzz_work, LIBRARIES[library]), VALGRIND_CYCLES)
    assert proc.returncode == 0, f"{proc.stderr}\n{report[-6000:]}"
    assert "definitely lost" not in report and "Invalid read" not in report and "Invalid write" not in report
    cycles = [json.loads(line) for line in proc.stdout.splitlines()]
    assert {c["fmu"] for c in cycles} == {p.stem for p in LIBRARIES[library]}


def test_valgrind_would_see_a_leak(valgrind, fuzz_work):
    group = LIBRARIES[next(iter(LIBRARIES))]
    proc, report = valgrind_cycles(valgrind, fuzz_work, specs_of(fuzz_work, group[:1]), 1, {"FMUFUZZ_SELFTEST_LEAK": "1"})
    assert proc.returncode == 99 and "definitely lost" in report


# --------------------------------------------------------------------- threads


@pytest.mark.parametrize("library", list(LIBRARIES))
def test_64_instances_on_8_threads_equal_sequential_runs_bit_for_bit(fuzz_work, library):
    rc, rows, err = run_json(
        [str(fuzz_work / "bin/fmufuzz"), "threads", "--instances", "64", "--threads", "8", "--steps", "200",
         *specs_of(fuzz_work, LIBRARIES[library])],
        600,
    )
    assert rc == 0, err
    assert {r["fmu"] for r in rows} == {p.stem for p in LIBRARIES[library]}
    for r in rows:
        assert r["mismatches"] == 0, r
        # the 64 instances run on different inputs, so the comparison is not of 64 copies of one run
        if unpack(DIST / f"{r['fmu']}.fmu").variables("input"):
            assert r["distinct_runs"] > 1, r


# --------------------------------------------------------------------- state across processes

BEFORE, AFTER = 30, 30

FMPY_SIDE = r"""
import struct, sys
from helpers import Slave, default_step, drive_inputs, unpack
import pathlib
mode, fmu, blob, rows_path, before, after = sys.argv[1:7]
u = unpack(pathlib.Path(fmu))
h = default_step(u)
outs = [v.valueReference for v in u.variables("output")]
def rows(s, n):
    lines = []
    for _ in range(int(n)):
        s.step(h)
        lines.append(" ".join(f"{struct.unpack('<Q', struct.pack('<d', y))[0]:016x}" for y in s.fmu.getReal(outs)))
    return "\n".join(lines) + "\n"
if mode == "save":
    s = Slave(u, name="fmpy-saver").initialize(start_values=drive_inputs(u))
    s.step(h, int(before))
    state = s.fmu.getFMUstate()
    pathlib.Path(blob).write_bytes(bytes(s.fmu.serializeFMUstate(state)))
    s.fmu.freeFMUstate(state)
    pathlib.Path(rows_path).write_text(rows(s, after))
else:
    s = Slave(u, name="fmpy-loader")
    state = s.fmu.deSerializeFMUstate(pathlib.Path(blob).read_bytes())
    s.fmu.setFMUstate(state)
    s.fmu.freeFMUstate(state)
    s.time = s.fmu.getRealStatus(2)
    pathlib.Path(rows_path).write_text(rows(s, after))
s.free()
"""


def fmpy_process(mode, fmu, blob, rows):
    path = os.pathsep.join(filter(None, [SUBPROCESS_PYTHONPATH, os.environ.get("PYTHONPATH")]))
    subprocess.run(
        [sys.executable, "-c", FMPY_SIDE, mode, str(fmu), str(blob), str(rows), str(BEFORE), str(AFTER)],
        check=True, cwd=ROOT, timeout=300, env={**os.environ, "PYTHONPATH": path},
    )


def test_a_state_continues_bit_identically_in_a_fresh_process(fuzz_work, fmu, tmp_path):
    """Serialized by one process, restored by a fresh one: the next steps
    give the same bits. Both masters: the C driver and fmpy, each way round."""
    spec = str(fuzz_work / "specs" / f"{fmu.stem}.spec")
    exe = str(fuzz_work / "bin/fmufuzz")
    c_blob, c_ref, c_again, c_in_fmpy = (tmp_path / n for n in ("c.state", "c.ref", "c.again", "c.fmpy"))
    subprocess.run([exe, "save", spec, c_blob, c_ref, str(BEFORE), str(AFTER)], check=True, timeout=120)
    subprocess.run([exe, "load", spec, c_blob, c_again, str(AFTER)], check=True, timeout=120)
    fmpy_process("load", fmu, c_blob, c_in_fmpy)
    ref = c_ref.read_text()
    assert len(ref.splitlines()) == AFTER and ref.strip()
    assert c_again.read_text() == ref, "a fresh C process continued differently"
    assert c_in_fmpy.read_text() == ref, "a fresh fmpy process continued differently"
    p_blob, p_ref, p_in_c = (tmp_path / n for n in ("p.state", "p.ref", "p.c"))
    fmpy_process("save", fmu, p_blob, p_ref)
    subprocess.run([exe, "load", spec, p_blob, p_in_c, str(AFTER)], check=True, timeout=120)
    assert p_in_c.read_text() == p_ref.read_text() == ref, "a state saved by fmpy continued differently in C"


def guid_offset_state(blob: bytes) -> int:
    """The byte offset of the ModelState variant in a serialized state
    (8 magic bytes, u32 version, u64 GUID length, the GUID; snapshot.rs)."""
    (length,) = struct.unpack_from("<Q", blob, 12)
    return 20 + length


def test_a_state_claiming_fatal_is_refused():
    s = Slave(unpack(fmu_paths()[0])).initialize()
    state = s.fmu.getFMUstate()
    blob = bytearray(s.fmu.serializeFMUstate(state))
    s.fmu.freeFMUstate(state)
    struct.pack_into("<I", blob, guid_offset_state(bytes(blob)), 6)  # ModelState::Fatal
    crafted = s.fmu.deSerializeFMUstate(bytes(blob))
    try:
        with pytest.raises(FMICallException):
            s.fmu.setFMUstate(crafted)
    finally:
        s.fmu.freeFMUstate(crafted)
        s.fmu.freeInstance()


# --------------------------------------------------------------------- the logger


def first_of(u, causality, type_="Real"):
    vs = u.variables(causality, type_)
    return vs[0] if vs else None


def error_catalogue(u):
    """(call, function, culprit) for every error kind of the runtime that a
    master can provoke on this FMU, in the order they are provoked."""
    h = default_step(u)
    real_in = first_of(u, "input")
    real_param = next((v for v in u.variables("parameter") if v.min is not None), None)
    real_out = first_of(u, "output")
    bool_var = next((v for v in u.md.modelVariables if v.type == "Boolean"), None)
    string_param = next((v for v in u.variables("parameter", "String") if v.name.endswith("File")), None)
    cat = [
        (lambda s: s.fmu.doStep(0.0, h), "fmi2DoStep", "illegal call in state Instantiated", False),
        (lambda s: s.fmu.getReal([987654]), "fmi2GetReal", "987654", True),
        (lambda s: s.fmu.doStep(0.0, -h), "fmi2DoStep", "communicationStepSize", True),
        (lambda s: s.fmu.doStep(7.0, h), "fmi2DoStep", "currentCommunicationPoint 7", True),
        (lambda s: s.fmu.setupExperiment(startTime=float("nan")), "fmi2SetupExperiment", "startTime", False),
        (lambda s: s.fmu.deSerializeFMUstate(b"\x00" * 16), "fmi2DeSerializeFMUstate", "not a serialized", True),
        (lambda s: s.fmu.cancelStep(), "fmi2CancelStep", "not supported", True),
    ]
    if real_in is not None:
        cat.append((lambda s: s.fmu.setReal([real_in.valueReference], [float("nan")]), "fmi2SetReal",
                    f'"{real_in.name}" set to NaN', True))
    if real_param is not None:
        lo = float(real_param.min)
        cat.append((lambda s: s.fmu.setReal([real_param.valueReference], [lo - 1.0 - abs(lo)]), "fmi2SetReal",
                    f'"{real_param.name}" set to', False))
    if real_out is not None:
        cat.append((lambda s: s.fmu.setReal([real_out.valueReference], [1.0]), "fmi2SetReal",
                    f'"{real_out.name}" (output) cannot be set', True))
        cat.append((lambda s: s.fmu.getInteger([real_out.valueReference]), "fmi2GetInteger",
                    f'"{real_out.name}" is of type Real, not Integer', True))
    if bool_var is not None:
        cat.append((lambda s: s.fmu.getReal([bool_var.valueReference]), "fmi2GetReal",
                    f'"{bool_var.name}" is of type Boolean, not Real', True))
    if string_param is not None:
        cat.append((lambda s: s.fmu.setString([string_param.valueReference], ["no_such_table.json"])
                    or s.fmu.enterInitializationMode() or s.fmu.exitInitializationMode(),
                    "fmi2ExitInitializationMode", "no_such_table.json", False))
    return cat


def test_every_error_path_names_instance_function_and_culprit(unpacked):
    """Each error kind through fmpy, each on a fresh instance with a name of
    its own: exactly one logStatusError message, from that instance, that
    starts with the function's name and names the offending variable,
    value reference, argument or value."""
    for k, (call, function, culprit, initialized) in enumerate(error_catalogue(unpacked)):
        name = f"culprit-{k}"
        s = Slave(unpacked, name=name)
        if initialized:
            s.initialize()
        s.log.clear()
        with pytest.raises(FMICallException):
            call(s)
        errors = [m for m in s.log.messages if m[1] == 3]
        assert len(errors) == 1, (culprit, s.log.messages)
        instance, status, category, text = errors[0]
        assert (instance, category) == (name, "logStatusError"), errors[0]
        if function is not None:
            assert text.startswith(f"{function}: "), text
        else:
            assert re.match(r"fmi2\w+: ", text), text
        assert culprit in text, (culprit, text)
        s.fmu.freeInstance()
