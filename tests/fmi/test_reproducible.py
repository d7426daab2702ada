"""Building twice from the same commit gives byte-identical FMUs.

Two things make an FMU: the zip archive (fmu-pack's writer: entries in a
fixed order, one fixed time stamp, fixed permissions, no build date in the
model description) and the library's binary (rustc and the linker are
deterministic given the same sources, flags and paths; the only paths in a
binary are the panic locations, relative or remapped, see
tests/fmi/test_binaries.py). The first test packs every FMU twice and compares
both with dist/; the last builds the binaries again from nothing in a fresh
cargo target directory and compares an FMU with dist/'s."""

from __future__ import annotations

import os
import pathlib
import subprocess
import zipfile

import pytest

from helpers import DIST, ROOT, fmu_paths

PACK = ["cargo", "run", "--quiet", "--release", "-p", "fmu-pack", "--"]
# The zip format's earliest date (MS-DOS time stamps start in 1980): what
# every entry carries, so the archive does not depend on when it was made.
ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)
# fmu-pack builds every library's binary together whichever FMU is asked
# for (cargo_build.rs says why), so one FMU is enough to compare; this one's
# library is the smallest.
FRESH_BUILD_BLOCK = "DcBusJunction"


def pack(out: pathlib.Path, *names: str, command=PACK, env=None) -> None:
    subprocess.run(
        [*command, "build", "--out", str(out), *names],
        cwd=ROOT,
        env=env,
        check=True,
        capture_output=True,
        timeout=1800,
    )


def same_bytes(a: pathlib.Path, b: pathlib.Path) -> bool:
    return a.read_bytes() == b.read_bytes()


def test_packing_twice_gives_the_same_bytes(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    pack(first)
    pack(second)
    names = sorted(p.name for p in first.glob("*.fmu"))
    assert names == sorted(p.name for p in fmu_paths())
    assert [n for n in names if not same_bytes(first / n, second / n)] == []
    stale = [n for n in names if not same_bytes(first / n, DIST / n)]
    assert stale == [], f"dist/ is not what this tree builds (run make fmus): {stale}"


def test_entries_carry_a_fixed_time_stamp_and_permissions(fmu):
    with zipfile.ZipFile(fmu) as archive:
        entries = archive.infolist()
    names = [e.filename for e in entries]
    assert names[0] == "modelDescription.xml" and names[-1] == "documentation/index.html"
    assert names[1].startswith("binaries/linux64/")
    for entry in entries:
        assert entry.date_time == ZIP_EPOCH, entry.filename
        assert entry.compress_type == zipfile.ZIP_DEFLATED, entry.filename
        mode = (entry.external_attr >> 16) & 0o777
        assert mode == (0o755 if entry.filename.startswith("binaries/") else 0o644), entry.filename
    model_description = zipfile.ZipFile(fmu).read("modelDescription.xml").decode()
    assert "generationDateAndTime" not in model_description


def test_a_fresh_target_directory_builds_the_same_fmu(tmp_path):
    # fmu-pack's own binary (built by the first test's `cargo run`) builds
    # the libraries again from nothing in another target directory: the same
    # cargo command, profile and flags as `make fmus`.
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    fmu_pack = target / "release" / "fmu-pack"
    if not fmu_pack.exists():
        pytest.fail(f"{fmu_pack} is not built (run `make fmus`)", pytrace=False)
    env = {**os.environ, "CARGO_TARGET_DIR": str(tmp_path / "target")}
    pack(tmp_path / "dist", FRESH_BUILD_BLOCK, command=[str(fmu_pack)], env=env)
    name = f"{FRESH_BUILD_BLOCK}.fmu"
    assert same_bytes(tmp_path / "dist" / name, DIST / name)
