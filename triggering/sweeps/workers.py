"""Local sweep workers that start warm.

A worker started from scratch imports the runner and loads numba's compiled
kernels before its first point: about a second, paid again by every
worker, while a point takes milliseconds.  Here the workers are forked from
a fork server that has done this once (``set_forkserver_preload`` of
:mod:`._preload`): they start with the kernels in memory.  A fork server,
not a fork of the caller, because the caller may hold threads (the progress
bar, pyarrow, a notebook kernel).  When the cache is cold, the kernels are
compiled once, in the fork server, instead of in every worker at once.
"""
from __future__ import annotations

PRELOAD = __package__ + "._preload"


def context():
    """The multiprocessing context for local workers: a fork server that
    preloads :mod:`._preload` where there is one (POSIX), else spawn."""
    import multiprocessing as mp
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload([PRELOAD])
    return ctx


def start() -> None:
    """Start the fork server now, so that it warms up while the caller goes
    on (reading the journal, importing pandas) instead of before the first
    point; a no-op without a fork server or when it runs already."""
    ctx = context()
    if ctx.get_start_method() == "forkserver":
        from multiprocessing import forkserver
        forkserver.ensure_running()
