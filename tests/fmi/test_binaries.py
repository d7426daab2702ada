"""The binaries inside every FMU in dist/: only the FMI 2.0
functions exported, stripped, built with no trace of the directory they were
built in, and each FMU under 600 KB.

Built by `fmu-pack build` with the workspace's `fmu` profile (Cargo.toml:
fat LTO, one codegen unit, symbols stripped)."""

from __future__ import annotations

import os
import pathlib
import re
import subprocess

from helpers import ROOT, unpack

# The FMI 2.0 functions (the standard's fmi2Functions.h): the common ones
# (section 2.1), Co-Simulation's (section 4.2) and Model Exchange's (section
# 3.2); every one of our FMUs offers both interfaces, so it exports them all.
COMMON_AND_CO_SIMULATION = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
    "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
    "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
    "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
    "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}  # fmt: skip
MODEL_EXCHANGE = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
    "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
    "fmi2GetContinuousStates", "fmi2GetNominalsOfContinuousStates",
}  # fmt: skip

# The bound on a whole .fmu (binary, model description, data files,
# documentation), in bytes.
MAX_FMU_BYTES = 600_000


def binary_of(fmu: pathlib.Path) -> pathlib.Path:
    u = unpack(fmu)
    return pathlib.Path(u.directory, "binaries", "linux64", f"{u.identifier}.so")


def run(*command: str) -> str:
    return subprocess.run(command, check=True, capture_output=True, text=True).stdout


def test_only_the_fmi_functions_are_exported(fmu):
    # `nm -D --defined-only`: the dynamic symbols the library defines, which
    # is what a master's dlsym can find. Anything else (a dependency's
    # #[no_mangle] function, say) could clash with another library loaded
    # into the same process.
    lines = run("nm", "-D", "--defined-only", str(binary_of(fmu))).splitlines()
    exported = {line.split()[-1] for line in lines if line.strip()}
    assert exported - COMMON_AND_CO_SIMULATION - MODEL_EXCHANGE == set()
    assert COMMON_AND_CO_SIMULATION - exported == set()
    assert MODEL_EXCHANGE - exported == set()


def test_the_fmu_is_small(fmu):
    size = fmu.stat().st_size
    assert size < MAX_FMU_BYTES, f"{fmu.name} is {size} bytes"


def test_the_binary_is_stripped(fmu):
    # `readelf -SW` lists the section headers: no symbol table, no DWARF.
    sections = re.findall(r"\]\s+(\.\S+)", run("readelf", "-SW", str(binary_of(fmu))))
    assert ".dynsym" in sections and ".eh_frame" in sections  # the exports, and the unwind tables panics need
    assert [s for s in sections if s == ".symtab" or s.startswith(".debug")] == []


def test_the_binary_names_no_build_directory(fmu):
    # Panic locations are the only paths a release binary keeps: the
    # workspace's own crates by their relative path, the registry's by
    # /cargo/... (fmu-pack's --remap-path-prefix), so the bytes do not depend
    # on where the repository or cargo's downloads are.
    data = binary_of(fmu).read_bytes()
    cargo_home = pathlib.Path(os.environ.get("CARGO_HOME", pathlib.Path.home() / ".cargo"))
    for directory in (ROOT, cargo_home):
        assert str(directory).encode() not in data, f"{fmu.name}'s binary contains {directory}"

