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

The child holds a lock beside the kernel's cache files while it compiles,
so that processes started together (a test suite's workers) compile a
kernel once: the second finds it cached.  Anything that goes wrong in the
child (no second core, numba's internals moved, the child killed) leaves
the parent to compile the kernel itself, as it did before: this module
changes when a kernel is compiled, never what is computed.  Set
``TRIGGERING_COMPILE_AHEAD=0`` to keep compiling in one process.
"""
from __future__ import annotations

import importlib
import os
import subprocess
import sys
from pathlib import Path

ENV_SWITCH = "TRIGGERING_COMPILE_AHEAD"

# what can be compiled ahead: the module whose ahead_target(method) gives
# (numba dispatcher, the one signature runs call it with)
TARGETS = {"kernel": "triggering.solvers.bound", "population": "triggering.population.kernel"}


def wanted() -> bool:
    """Whether to compile ahead at all: a second core, and not switched off."""
    return os.environ.get(ENV_SWITCH, "1") != "0" and (os.cpu_count() or 1) > 1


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
    package_root = str(Path(__file__).resolve().parents[2])      # the same triggering in the child
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([package_root, os.environ.get("PYTHONPATH", "")]))
    try:
        return subprocess.Popen([sys.executable, "-m", "triggering.solvers.ahead", what, method.name],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, env=env, close_fds=True)
    except OSError:
        return None


class Children:
    """The children of one process compiling ahead, by (what, integrator)."""

    def __init__(self):
        self._running: dict = {}

    def start(self, what: str, method) -> None:
        """:func:`start`, once per (what, integrator) in a process."""
        key = (what, method.integrator)
        if method.compiled and key not in self._running:
            self._running[key] = start(what, method)

    def running(self, what: str, method) -> bool:
        return bool(self._running.get((what, method.integrator)))

    def wait(self, what: str, method) -> None:
        """Until the child compiling ``what`` of ``method`` (if any) is
        done; whatever it did, the caller's dispatcher then loads from the
        cache or compiles."""
        key = (what, method.integrator)
        child = self._running.get(key)
        if child:
            child.wait()
            self._running[key] = False          # done: never started again


CHILDREN = Children()


def _compile(what: str, name: str) -> int:
    """The child: compile ``what`` of method ``name`` into numba's cache,
    under a lock so that one process compiles it."""
    import fcntl

    from ..jitcache import is_cached
    from .methods import method

    dispatcher, signature = target(what, method(name))
    lock_dir = Path(dispatcher._cache._cache_path)
    lock_dir.mkdir(parents=True, exist_ok=True)
    with open(lock_dir / f".{dispatcher.__qualname__}.ahead.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)            # another child at it: wait, then find it cached
        if is_cached(dispatcher) is False:
            dispatcher.compile(signature)           # saves to the on-disk cache
    return 0


if __name__ == "__main__":
    sys.exit(_compile(sys.argv[1], sys.argv[2]))
