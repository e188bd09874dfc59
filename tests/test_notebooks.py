"""The notebooks: committed without outputs, and each runs top to bottom on a fresh kernel
(executed by the documentation build of the session, tests/conftest.py ``built_site``)."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("*.ipynb"))


def test_the_notebooks_exist():
    names = [p.stem for p in PATHS]
    assert names == ["01_velocity_loop", "02_position_loop", "03_regenerate", "04_four_cases",
                     "05_symbolic_vs_numeric", "06_reversal_errors", "07_root_locus", "08_margins",
                     "09_identify", "10_two_mass", "11_rigid_current"]


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.stem)
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata.kernelspec.name == "python3"
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name}: cell {i} carries stale outputs"
            assert cell.execution_count is None, f"{path.name}: cell {i} has an execution count"


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.stem)
def test_runs_top_to_bottom(path, built_site):
    # The documentation build executed every notebook on a fresh kernel in the notebooks
    # folder (myst-nb, nb_execution_mode=force, any error in any cell fails that build), so
    # each runs once per session; here, what it executed: every code cell ran, in order.
    executed = built_site.executed_notebooks / path.name
    assert executed.is_file(), f"the documentation build did not execute {path.name}"
    nb = nbformat.read(executed, as_version=4)
    source = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert [c.source for c in code] == [c.source for c in source.cells if c.cell_type == "code"]
    assert [c.execution_count for c in code] == list(range(1, len(code) + 1))
    outputs = [o for c in code for o in c.outputs]
    assert outputs, f"{path.name} printed nothing"
    assert not [o for o in outputs if o.output_type == "error"]
