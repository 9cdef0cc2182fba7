"""Shared fixtures.  Runs are cached per session: the suite runs in one
process so numba's compiled kernels load once."""
from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "experiments" / "paper"
FIG3_SCENES = ["fig3-frictional-40MPa", "fig3-frictional-60MPa",
               "fig3-frictionless-40MPa", "fig3-frictionless-60MPa"]


@functools.lru_cache(maxsize=None)
def assert_committed_without_outputs(path) -> None:
    """A notebook as committed: valid, no outputs, no execution counts (CI
    executes it; outputs in git would go stale)."""
    import nbformat
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for c in nb.cells:
        if c.cell_type == "code":
            assert c.outputs == [] and c.execution_count is None, c.source[:80]


def paper_run(name: str, method: str = "rodas", rtol: float = 1e-6, trajectory: bool = True):
    import triggering
    from triggering.experiment.load import load

    exp = load(PAPER / f"{name}.yaml")
    exp = dataclasses.replace(
        exp.with_solver(method=method, rtol=rtol),
        outputs=("trajectory", "events", "summary") if trajectory else ("events", "summary"))
    return triggering.run(exp)


@pytest.fixture
def run_paper():
    return paper_run


def pytest_addoption(parser):
    parser.addoption("--long", action="store_true", default=False,
                     help="stress tests (tests/test_stress.py): thousands of generated cases")
