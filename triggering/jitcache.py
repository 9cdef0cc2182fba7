"""Whether numba's on-disk cache already holds a compiled function, so that
the command line can say, before a first run spends minutes compiling the
integrator, what it is doing (``triggering.cli.compile_notice``).

numba keeps, beside a module's ``__pycache__``, an index file (``*.nbi``)
per cached function: the source file's stamp and one key per compiled
signature, each with a hash of the function's bytecode and closure.  The
kernels of :mod:`triggering.solvers.bound` carry a digest of the sources
they inline in their closure, so an index whose keys hold another closure
hash is as cold as a missing one.  This reads numba's private cache API;
if that changes, :func:`is_cached` answers None (unknown) and no notice is
printed.
"""
from __future__ import annotations


def is_cached(dispatcher) -> bool | None:
    """True if numba's cache holds ``dispatcher`` compiled from its current
    source and closure (for some signature), False if calling it will
    compile, None if that cannot be told."""
    try:
        cache = dispatcher._cache
        index = cache._cache_file._load_index()        # {} if missing or stale
        if not index:
            return False
        probe = cache._index_key(None, dispatcher.targetctx.codegen())
        return any(key[1:] == probe[1:] for key in index)
    except Exception:       # numba's internals moved: don't guess
        return None
