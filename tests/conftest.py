"""Every test that takes `fmu` runs once for each FMU in dist/, so a newly
packaged block is covered the moment `make fmus` has built it."""

import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parent))

from fmi_harness import Slave, cleanup, fmu_paths, unpack  # noqa: E402


def pytest_generate_tests(metafunc):
    if "fmu" in metafunc.fixturenames:
        paths = fmu_paths()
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


def pytest_sessionfinish(session, exitstatus):
    cleanup()
