"""The paper's Figs. 1-8, from the specs in ``experiments/paper/figN.yaml``:
``triggering figures -o DIR``.

Each figure is a module ``figN`` of this package with

* ``load_spec(path)``: the spec file, checked, as a typed object (errors are
  :class:`~triggering.experiment.load.SpecError`: file, line, key);
* ``compute(spec)``: the numbers behind the figure (tables and scalars, no
  matplotlib), what the tests check;
* ``draw(data, fig)``: the figure on a matplotlib ``Figure``;
* ``TITLE``: one line saying what it shows.

A module that is not there is reported by :func:`missing` and skipped.
Importing this package does not import matplotlib.
"""
from __future__ import annotations

import importlib
from pathlib import Path

__all__ = ["NUMBERS", "module", "available", "missing", "spec_path", "compute", "render"]

NUMBERS = (1, 2, 3, 4, 5, 6, 7, 8)
_REPO_SPECS = Path(__file__).resolve().parents[2] / "experiments" / "paper"


def module(n: int):
    """The module of figure ``n``, or None if it does not exist."""
    if n not in NUMBERS:
        raise ValueError(f"no figure {n}: the paper has figures {NUMBERS[0]}-{NUMBERS[-1]}")
    name = f"{__name__}.fig{n}"
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name == name:
            return None
        raise


def available() -> list[int]:
    return [n for n in NUMBERS if module(n) is not None]


def missing() -> list[int]:
    return [n for n in NUMBERS if module(n) is None]


def spec_path(n: int, spec_dir=None) -> Path:
    """``figN.yaml`` in ``spec_dir``; by default ``experiments/paper`` of the
    current folder if it has one, else of this checkout."""
    if spec_dir is None:
        here = Path("experiments") / "paper"
        spec_dir = here if (here / f"fig{n}.yaml").is_file() else _REPO_SPECS
    return Path(spec_dir) / f"fig{n}.yaml"


def compute(n: int, spec_dir=None, workdir=None):
    """The numbers behind figure ``n`` (``figN.compute`` of its spec).
    ``workdir``: where a figure that keeps intermediate results (Fig. 8's
    sweep) keeps them, so that the next call resumes from them."""
    import inspect
    mod = module(n)
    if mod is None:
        raise ValueError(f"figure {n} is not available (no module {__name__}.fig{n})")
    kw = {"workdir": workdir} if "workdir" in inspect.signature(mod.compute).parameters else {}
    return mod.compute(mod.load_spec(spec_path(n, spec_dir)), **kw)


def render(n: int, outdir, *, spec_dir=None, dpi: int = 300, data=None) -> Path:
    """Write ``figN.png`` into ``outdir``; ``data`` skips the computation.
    The figures are the "figures" slot of the folder's manifest
    (:func:`triggering.outdir.publish`): a file figN.png that triggering
    did not write there is refused, not overwritten."""
    from ..outdir import check_writable, publish
    from .common import save
    mod = module(n)
    if mod is None:
        raise ValueError(f"figure {n} is not available (no module {__name__}.fig{n})")
    outdir = Path(outdir)
    name = f"fig{n}.png"
    check_writable(outdir, [name])          # before the computation, which may take a while
    heading = getattr(mod.load_spec(spec_path(n, spec_dir)), "title", "")   # a bad spec before the runs
    if data is None:
        data = compute(n, spec_dir, workdir=outdir)
    with publish(outdir, "figures", merge=True) as st:
        save(mod.draw, data, st.file(name), dpi=dpi, title=f"Fig. {n}: {heading or mod.TITLE}",
             heading=heading)
    return st.final_path(name)
