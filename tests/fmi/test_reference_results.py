"""Every block's FMU, run through its default experiment by fmpy as a
Co-Simulation master, gives its reference result tests/reference/<Identifier>.csv
within the tolerance stated in tests/reference/generate.py (the rule of the
run, its rows and columns are there too). A change of behaviour fails here
and, once `python tests/reference/generate.py` has rewritten the files, shows
as a diff of the CSV."""

from helpers import fmu_paths
from reference.generate import HERE, differences, read, simulate

REGENERATE = "if the change is intended: .venv/bin/python tests/reference/generate.py"


def test_the_default_experiment_gives_the_reference_result(unpacked):
    path = HERE / f"{unpacked.path.stem}.csv"
    assert path.exists(), f"{path.name} is missing ({REGENERATE} {unpacked.path.stem})"
    header, rows = simulate(unpacked.directory, unpacked.md)
    found = differences(unpacked.md, header, rows, read(path))
    assert not found, "\n".join(found[:20] + [f"({len(found)} in all; {REGENERATE} {unpacked.path.stem})"])


def test_every_reference_result_is_of_a_block_in_dist():
    """No reference of an FMU that is gone (renamed or removed)."""
    assert sorted(p.stem for p in HERE.glob("*.csv")) == sorted(p.stem for p in fmu_paths())
