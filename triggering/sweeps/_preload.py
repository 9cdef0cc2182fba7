"""Imported by the fork server of local sweep workers (:mod:`.workers`):
what a point needs, loaded once there, so that every worker forked from it
starts with the runner imported and the compiled kernels in memory.  Not
imported anywhere else (importing it runs a tiny experiment).

It also makes the fork server start the sweep's workers (processes named
:data:`.workers.NAME`-N) without re-importing the caller's ``__main__``:
their task needs nothing from it, and a plain script would otherwise run
its own top level again in each of them."""
import multiprocessing.spawn as _spawn

_prepare = _spawn.prepare


def _prepare_worker(data):
    # what multiprocessing does in a new process before unpickling its task
    if str(data.get("name", "")).startswith(NAME):
        data = {k: v for k, v in data.items() if k not in WITHOUT_MAIN}
        import sys
        sys.excepthook = quiet_if_pool_gone     # the fork server reports a start's failure so
    return _prepare(data)


try:
    # (importing the package loads numba: inside the try, for a Ctrl-C meanwhile)
    import os

    from .workers import NAME, PRELOAD_METHOD, WITHOUT_MAIN, quiet_if_pool_gone
    _spawn.prepare = _prepare_worker    # in the fork server only: this module is imported nowhere else

    from . import execute  # noqa: F401  (the module of run_batch, which each task unpickles)
    from ..runner import run
    from ..solvers.methods import METHODS

    # the kernel of the points' method (if compiled), the schedule's and the
    # event catalog's compiled functions
    _method = os.environ.get(PRELOAD_METHOD)
    run({"pressure": 50, "loading": [{"shear_rate": 100, "until_strain": 0.01}],
         "vibration": [{"kind": "window", "rho": 5.0e-4, "start_strain": 0, "end_strain": 0.01}],
         "outputs": ["regime"],
         **({"solver": {"method": _method}} if _method in METHODS and METHODS[_method].compiled else {})})
except BaseException:    # the workers then warm up on their first point, as without it (a
    pass                 # Ctrl-C while the server still compiles is the parent's to report)
else:
    # what is loaded stays shared with the workers: their collections neither
    # walk nor touch (copy) it (the use gc.freeze documents for a pre-fork server)
    import gc
    gc.freeze()
