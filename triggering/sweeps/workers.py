"""Local sweep workers that start warm and do not run the caller's script.

A worker started from scratch imports the runner and loads numba's compiled
kernels before its first point: about a second, paid again by every
worker, while a point takes milliseconds.  Here the workers are forked from
a fork server that has done this once (``set_forkserver_preload`` of
:mod:`._preload`): they start with the kernels in memory.  A fork server,
not a fork of the caller, because the caller may hold threads (the progress
bar, pyarrow, a notebook kernel).  When the cache is cold, the kernels are
compiled once, in the fork server, instead of in every worker at once.

multiprocessing re-imports the caller's ``__main__`` in each new process
(as ``__mp_main__``), so that functions defined there unpickle; a plain
script without ``if __name__ == "__main__":`` would then run its own
top-level code -- and its sweep -- again in every worker.  A sweep's task
(:func:`.execute.run_batch` and the points) is all in this package, so its
workers need none of ``__main__``: they are named :data:`NAME`-N, and the
fork server (:mod:`._preload`) starts processes of that name without it.
Without a fork server (Windows: spawn) the workers do import ``__main__``;
:func:`refuse_in_bootstrap` then stops a top-level sweep there with one
clear error instead of a sweep in every worker.
"""
from __future__ import annotations

PRELOAD = __package__ + "._preload"
NAME = "triggering-sweep-worker"     # the prefix of a worker's process name
WITHOUT_MAIN = ("init_main_from_path", "init_main_from_name")   # multiprocessing's preparation keys


def context():
    """The multiprocessing context for local workers: a fork server that
    preloads :mod:`._preload` where there is one (POSIX), else spawn."""
    import multiprocessing as mp
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")
    ctx = _Context()
    ctx.set_forkserver_preload([PRELOAD])
    return ctx


try:
    from multiprocessing.context import ForkServerContext, ForkServerProcess
except ImportError:          # no fork server on this platform
    pass
else:
    class Worker(ForkServerProcess):
        """A fork-server process named for :mod:`._preload` to start without ``__main__``."""

        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.name = f"{NAME}-{self.name}"

    class _Context(ForkServerContext):
        Process = Worker


PRELOAD_METHOD = "TRIGGERING_PRELOAD_METHOD"     # the method whose kernel the server loads


def quiet_if_pool_gone(kind, exc, tb) -> None:
    """``sys.excepthook`` of a worker the fork server is starting: a worker
    forked while its pool shuts down (Ctrl-C as it starts) finds the pool's
    semaphores unlinked when it unpickles them (FileNotFoundError in
    multiprocessing's SemLock ``__setstate__``); nobody waits for it, and
    the sweep has said "interrupted" already, so it ends without a
    traceback.  Anything else is reported as usual."""
    import sys
    import traceback

    if isinstance(exc, FileNotFoundError) and any(
            f.f_code.co_name == "__setstate__" and f.f_code.co_filename.endswith("synchronize.py")
            for f, _ in traceback.walk_tb(tb)):
        return
    sys.__excepthook__(kind, exc, tb)


def start(method: str | None = None) -> None:
    """Start the fork server now, so that it warms up while the caller goes
    on (reading the journal, importing pandas) instead of before the first
    point; a no-op without a fork server or when it runs already."""
    ctx = context()
    if ctx.get_start_method() != "forkserver":
        return
    import os
    import signal
    import threading
    from multiprocessing import forkserver
    from pathlib import Path

    # the server imports this package as the caller did: it starts with its own
    # sys.path (multiprocessing passes it the caller's but does not apply it),
    # where another copy (an install, another checkout) may come first
    root = str(Path(__file__).resolve().parents[2])
    env = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = root + (os.pathsep + env if env else "")
    if method is not None:                  # the points' kernel, not the default method's
        os.environ[PRELOAD_METHOD] = method
    main = threading.current_thread() is threading.main_thread()
    # started ignoring SIGINT, which it keeps through exec: a Ctrl-C (sent to the
    # whole process group) while it still imports and compiles is the parent's
    # to report, not a traceback of the server's (its workers ignore it too)
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        forkserver.ensure_running()
    finally:
        if main:
            signal.signal(signal.SIGINT, old)
        os.environ.pop(PRELOAD_METHOD, None)
        if env is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = env


def refuse_in_bootstrap(what: str) -> None:
    """Raise if this process is a multiprocessing child still importing the
    parent's ``__main__`` (a script's top level, re-run by a spawned worker):
    a sweep started there would start workers of its own, each doing the same."""
    import multiprocessing
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise RuntimeError(
            f"{what} was called while a worker process re-ran the calling script's top level: "
            "this platform starts workers by importing __main__ (no fork server); put the "
            "script's code under `if __name__ == \"__main__\":`")
