"""Compiling a kernel ahead, in a child process, while the run compiles the rest.

A first run (an empty numba cache) spends most of its time compiling: the
method's kernel (:mod:`.bound`, half of it), the law's callbacks, the
schedule's and the catalog's compiled helpers.  The kernel depends on none
of the others (the law reaches it as an array of callback addresses,
:mod:`.calls`), so it can be compiled by another process at the same time,
on the machine's second core: :func:`start` launches ``python -m
triggering.solvers.ahead METHOD``, which compiles the kernel for the one
signature a run calls it with (:func:`.bound.kernel_signature`) into
numba's on-disk cache, and :meth:`.bound.KernelCache.kernel` waits for it
before the first call, which then loads the kernel from the cache.

The child holds a lock beside the kernel's cache files while it compiles,
so that processes started together (a test suite's workers) compile a
kernel once: the second finds it cached.  Anything that goes wrong in the
child (no second core, numba's internals moved, the child killed) leaves
the parent to compile the kernel itself, as it did before: this module
changes when a kernel is compiled, never what is computed.  Set
``TRIGGERING_COMPILE_AHEAD=0`` to keep compiling in one process.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ENV_SWITCH = "TRIGGERING_COMPILE_AHEAD"


def wanted() -> bool:
    """Whether to compile ahead at all: a second core, and not switched off."""
    return os.environ.get(ENV_SWITCH, "1") != "0" and (os.cpu_count() or 1) > 1


def start(cache, method) -> subprocess.Popen | None:
    """The child compiling ``method``'s kernel (``cache``: the process's
    :class:`.bound.KernelCache`), or None if the kernel is cached, a
    child is already at it, or compiling ahead is not wanted."""
    from ..jitcache import is_cached

    if not wanted() or not method.compiled:
        return None
    dispatcher = cache.dispatcher(method)
    if dispatcher.signatures or is_cached(dispatcher) is not False:
        return None
    package_root = str(Path(__file__).resolve().parents[2])      # the same triggering in the child
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([package_root, os.environ.get("PYTHONPATH", "")]))
    try:
        return subprocess.Popen([sys.executable, "-m", "triggering.solvers.ahead", method.name],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, env=env, close_fds=True)
    except OSError:
        return None


def _compile(name: str) -> int:
    """The child: compile the kernel of method ``name`` into numba's cache,
    under a lock so that one process compiles it."""
    import fcntl

    from ..jitcache import is_cached
    from .bound import KERNELS, kernel_signature
    from .methods import method

    m = method(name)
    dispatcher = KERNELS.dispatcher(m)
    lock_dir = Path(dispatcher._cache._cache_path)
    lock_dir.mkdir(parents=True, exist_ok=True)
    with open(lock_dir / f".{dispatcher.__qualname__}.ahead.lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)            # another child at it: wait, then find it cached
        if is_cached(dispatcher) is False:
            dispatcher.compile(kernel_signature(m))  # saves to the on-disk cache
    return 0


if __name__ == "__main__":
    sys.exit(_compile(sys.argv[1]))
