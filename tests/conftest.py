"""Shared fixtures, and how the suite is spread over processes.

``python3 -m pytest`` with no paths (the README's command, CI's) runs on
two pytest-xdist workers where the plugin is installed (the test extra)
and the machine has two cores; naming tests (``pytest tests/test_x.py``)
or ``-n`` runs as asked.  The tests that share a costly result are one
``xdist_group``, run by one worker in order: the Radau5 kernel is
compiled in that worker (so test_radau5's uncached generic integrator
reuses what it compiled), and scipy's reference of Fig. 3 at 60 MPa is
computed there once (:func:`reference_run`).
"""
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


@functools.lru_cache(maxsize=None)
def reference_run(name: str, rtol: float = 1e-11):
    """scipy Radau on a paper scene, the independent reference, once per
    process (test_solver and test_radau5 compare against the same ones;
    a scipy solve of Fig. 3 at rtol 1e-11 costs ~12 s of CPU)."""
    return paper_run(name, "scipy-radau", rtol, trajectory=False)


# test_radau5, test_stress and test_solver's tests against reference_run of
# fig3-frictional-60MPa or the smooth scene of test_solver.observed_order
SHARED = "radau5-and-references"


@pytest.fixture
def run_paper():
    return paper_run


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config):
    """Two workers for the whole suite (see the module's docstring)."""
    import os
    if hasattr(config, "workerinput") or os.environ.get("PYTEST_XDIST_WORKER"):
        return              # a worker: never workers of its own
    if config.args_source != pytest.Config.ArgsSource.TESTPATHS or config.getoption("usepdb"):
        return
    if not config.pluginmanager.hasplugin("xdist") or config.option.numprocesses is not None \
            or config.option.tx:
        return
    if config.option.dist == "no" and (os.cpu_count() or 1) >= 2:
        config.option.numprocesses = 2
        config.option.dist = "loadgroup"


def pytest_collection_modifyitems(config, items):
    """On xdist workers, the long units first: the shared group (one
    worker's, in order) and the notebooks (a minute each), so that the
    short tests fill both workers at the end instead of one long test
    running alone.  Stable: both workers collect the same order."""
    if not hasattr(config, "workerinput"):
        return

    def first(item):
        shared = any(m.args and m.args[0] == SHARED for m in item.iter_markers("xdist_group"))
        return 0 if shared or item.name.endswith("notebook_runs") else 1
    items.sort(key=first)


def pytest_configure(config):
    import os
    if hasattr(config, "workerinput"):
        # the two workers keep both cores busy: a child compiling a kernel ahead
        # (triggering.solvers.ahead) would only make a worker wait for it (the
        # suite from an empty cache: 344 s with it, 301 s without)
        os.environ.setdefault("TRIGGERING_COMPILE_AHEAD", "0")
    # xdist registers the mark itself; without the plugin it is an unknown mark
    config.addinivalue_line("markers", "xdist_group(name): tests run by one xdist worker, in order")


def pytest_addoption(parser):
    parser.addoption("--long", action="store_true", default=False,
                     help="stress tests (tests/test_stress.py): thousands of generated cases")
