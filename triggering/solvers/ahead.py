"""Compiling a kernel ahead, in a child process, while the run compiles the rest.

A first run (an empty numba cache) spends most of its time compiling: the
method's kernel (:mod:`.bound`, half of it), the law's callbacks, the
schedule's and the catalog's compiled helpers.  The kernel depends on none
of the others (the law reaches it as an array of callback addresses,
:mod:`.calls`), so it can be compiled by another process at the same time,
on the machine's second core: :func:`start` launches ``python -m
triggering.solvers.ahead kernel METHOD``, which compiles the kernel for
the one signature a run calls it with (:func:`.bound.kernel_signature`)
into numba's on-disk cache, and :meth:`.bound.KernelCache.kernel` waits
for it before the first call, which then loads the kernel from the cache.
A population's kernel (:mod:`triggering.population.kernel`) is compiled
ahead the same way.

A child holds a lock beside its kernel's cache files while it compiles,
so that processes started together (a test suite's workers) compile a
kernel once, the second finding it cached.  numba rewrites a function's
cache index whole at each save, so two processes saving different
signatures of one function at the same moment can lose an entry or pair
it with the other's data file: the single-run kernels compile the callees
they share (:mod:`.step`) for the same signatures and may compile at once,
a population's kernel adds signatures of them and compiles alone (a common
lock, shared by the former, exclusive for the latter).  A child ends when
its parent does (its stdin closes), ignores no Ctrl-C, and gives up after
:data:`LOCK_WAIT_S` behind another's lock.  Anything that goes wrong in
the child (no second core, no ``fcntl``, numba's internals moved, the child
killed) leaves the parent to compile the kernel itself, as it did before:
this module changes when a kernel is compiled, never what is computed.
``TRIGGERING_COMPILE_AHEAD=0`` keeps compiling in one process; ``=debug``
shows the child's stderr.
"""
from __future__ import annotations

import importlib
import os
import subprocess
import sys
import threading
from pathlib import Path

ENV_SWITCH = "TRIGGERING_COMPILE_AHEAD"
LOCK_WAIT_S = 600.0         # behind a stopped holder (Ctrl-Z, a debugger): then the parent compiles

# what can be compiled ahead: the module whose ahead_target(method) gives
# (numba dispatcher, the one signature runs call it with)
TARGETS = {"kernel": "triggering.solvers.bound", "population": "triggering.population.kernel"}
ROOT = Path(__file__).resolve().parents[2]       # the folder holding this triggering package


def wanted() -> bool:
    """Whether to compile ahead at all: a second core for this process, a
    Python to start, file locks (POSIX), and not switched off."""
    if os.environ.get(ENV_SWITCH, "1") == "0" or not sys.executable:
        return False
    try:
        import fcntl  # noqa: F401
    except ImportError:
        return False
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return (cores or 1) > 1


def signature(*args) -> tuple:
    """numba's signature of a call with ``args`` (arrays stand for their
    dtype, dimensions and layout): what a child compiles without a run."""
    from numba import typeof
    return tuple(typeof(a) for a in args)


def target(what: str, method):
    """(dispatcher, signature) of ``what`` (a key of :data:`TARGETS`) for ``method``."""
    return importlib.import_module(TARGETS[what]).ahead_target(method)


def start(what: str, method) -> subprocess.Popen | None:
    """The child compiling ``what`` of ``method``, or None if it is cached,
    compiled in this process, or compiling ahead is not wanted."""
    from ..jitcache import is_cached

    if not wanted() or not method.compiled:
        return None
    dispatcher, _ = target(what, method)
    if dispatcher.signatures or is_cached(dispatcher) is not False:
        return None
    # this package first (-P: not the working folder, which may hold another checkout)
    path = [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
    debug = os.environ.get(ENV_SWITCH) == "debug"
    try:
        return subprocess.Popen([sys.executable, "-P", "-m", "triggering.solvers.ahead", what, method.name],
                                stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                stderr=None if debug else subprocess.DEVNULL, env=env, close_fds=True)
    except (OSError, ValueError):
        return None


class Children:
    """The children of one process compiling ahead, by (what, integrator);
    a forked copy of the process inherits none of them."""

    def __init__(self):
        self._running: dict = {}
        self._lock = threading.Lock()       # threads of one process (Dask workers) start one child
        if hasattr(os, "register_at_fork"):
            os.register_at_fork(after_in_child=self._forget)

    def _forget(self) -> None:
        self._running = {}                  # not this process's children: wait() would not wait
        self._lock = threading.Lock()

    def start(self, what: str, method) -> None:
        """:func:`start`, once per (what, integrator) in a process."""
        key = (what, method.integrator)
        with self._lock:
            if method.compiled and key not in self._running:
                self._running[key] = start(what, method)

    def running(self, what: str, method) -> bool:
        return bool(self._running.get((what, method.integrator)))

    def wait(self, what: str, method) -> None:
        """Until the child compiling ``what`` of ``method`` (if any) is
        done; whatever it did, the caller's dispatcher then loads from the
        cache or compiles."""
        key = (what, method.integrator)
        if not self._running.get(key):          # every run asks: no lock when nothing is compiling
            return
        with self._lock:
            child = self._running.get(key)
            if child:
                try:
                    child.wait()
                finally:
                    child.stdin.close()
                self._running[key] = False      # done: never started again


CHILDREN = Children()


def _orphaned() -> None:
    """The child's watch: its stdin is its parent's pipe, closed when the
    parent ends (a failed run, Ctrl-C, a kill): nobody then waits for it."""
    try:
        while os.read(0, 4096):         # the fd, not sys.stdin: its buffer's lock would block exit
            pass
    except OSError:
        pass
    os._exit(1)


def _lock(path: Path, mode: int, deadline: float):
    """``path`` opened and flock-ed in ``mode`` (LOCK_SH, LOCK_EX), or None
    at ``deadline``."""
    import fcntl
    import time

    f = open(path, "a")
    while True:
        try:
            fcntl.flock(f, mode | fcntl.LOCK_NB)
            return f
        except BlockingIOError:
            if time.monotonic() > deadline:
                f.close()
                return None
            time.sleep(0.2)


def _compile(what: str, name: str) -> int:
    """The child: compile ``what`` of method ``name`` into numba's cache,
    under its locks, unless another process cached it meanwhile."""
    import fcntl
    import signal
    import time

    signal.signal(signal.SIGINT, signal.default_int_handler)     # not the parent's SIG_IGN
    threading.Thread(target=_orphaned, daemon=True).start()
    import triggering
    if not Path(triggering.__file__).resolve().is_relative_to(ROOT):
        return 1                                # another copy came first: the parent compiles

    from ..jitcache import is_cached
    from .bound import KERNELS
    from .methods import method

    m = method(name)
    dispatcher, signature = target(what, m)
    deadline = time.monotonic() + LOCK_WAIT_S
    shared = Path(KERNELS.dispatcher(m)._cache._cache_path)
    shared.mkdir(parents=True, exist_ok=True)
    # single-run kernels compile .step's callees for the same signatures, so two
    # at once are safe and take the common lock shared; a population kernel adds
    # signatures of them (numba's index race above), so it takes it alone
    common = _lock(shared / ".triggering-ahead.lock",
                   fcntl.LOCK_SH if what == "kernel" else fcntl.LOCK_EX, deadline)
    if common is None:
        return 1
    with common:
        own_dir = Path(dispatcher._cache._cache_path)
        own_dir.mkdir(parents=True, exist_ok=True)
        own = _lock(own_dir / f".{dispatcher.__qualname__}.ahead.lock", fcntl.LOCK_EX, deadline)
        if own is None:
            return 1
        with own:                                   # one process compiles this kernel
            if is_cached(dispatcher) is False:
                dispatcher.compile(signature)       # saves to the on-disk cache
    return 0


if __name__ == "__main__":
    sys.exit(_compile(sys.argv[1], sys.argv[2]))
