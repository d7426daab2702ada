"""Every test that takes `fmu` runs once for each FMU in dist/, so a newly
packaged block is covered the moment `make fmus` has built it."""

import shutil
import subprocess

import pytest

from helpers import DIST, ROOT, Slave, cleanup, fmu_paths, unpack


def pytest_generate_tests(metafunc):
    if "fmu" in metafunc.fixturenames:
        paths = fmu_paths()
        if not paths:
            pytest.fail(f"no FMU in {DIST} (run `make fmus`)", pytrace=False)
        metafunc.parametrize("fmu", paths, ids=[p.stem for p in paths])


@pytest.fixture
def unpacked(fmu):
    return unpack(fmu)


@pytest.fixture
def slaves():
    """A factory of initialized instances (u, start values, name), freed after the test."""
    made = []

    def make(u, start=None, name="instance"):
        s = Slave(u, name).initialize(start or {})
        made.append(s)
        return s

    yield make
    for s in made:
        s.free()


@pytest.fixture(scope="session")
def rust_master():
    """Builds tools/fmu-fuzz/master (the `fmi` crate's importer) once."""
    if not shutil.which("cargo"):
        pytest.skip("cargo is not installed")
    subprocess.run(["cargo", "build", "--quiet", "--release", "-p", "fmu-master"], cwd=ROOT, check=True, timeout=3600)
    exe = ROOT / "target" / "release" / "fmu-master"
    assert exe.exists()
    return exe


def pytest_sessionfinish(session, exitstatus):
    cleanup()
