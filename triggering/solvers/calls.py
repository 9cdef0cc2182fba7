"""How an integrator calls a law: through C function pointers.

Each law's compiled functions (the contract of :mod:`.base`) are wrapped,
once per law, as C callbacks (``numba.cfunc``) of the fixed signatures
below; an integrator receives their addresses as an int64 array
(``FN_*`` slots) and calls them through the intrinsics of this module.  So
a kernel is compiled once per method for every law, a law once for every
method, and each is cached by numba in its own file: a new law, or an edit
of one, compiles only that law's five callbacks (seconds), never the
integrators (the design numba's cache allows: a jitted function that takes
jitted functions as arguments is compiled anew in every process, and one
that inlines them is compiled once per law and method).

The C signatures (every array a pointer to contiguous float64 data; a
law's own sizes, n unknowns, its parameter row and its workspace, are
constants of its callbacks; the lengths of the parameter row ``nP`` (a
law may pack a variable number of terms: CNS's creep mechanisms) and of
the forcing row ``nF`` are passed)::

    rates(t, y*, P*, nP, F*, nF, ws*, f*, J*, want_jac) -> int64   (1: ok, 0: outside the domain)
    obs(t, y*, P*, nP, F*, nF) -> float64
    sw(t, y*, P*, nP, F*, nF) -> float64
    obsw(t, y*, P*, nP, F*, nF, sw_out*) -> float64                (obs; sw written to sw_out[0])
    jump(y*, P_old*, P_new*, nP) -> int64                          (1: y was mapped)

The cost of a call: an indirect call and no inlining of the law into the
integrator's loop (the law's arithmetic is compiled, and optimised, inside
its callback).  The arrays handed to the intrinsics must be C-contiguous
(rows of C-ordered tables, scratch vectors): checked when a kernel is
typed, so a strided view is a compile error, never a wrong read.
"""
from __future__ import annotations

import functools
import hashlib
import types as pytypes
from pathlib import Path

import numpy as np
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.core import cgutils
from numba.core.registry import CPUDispatcher
from numba.core.extending import _Intrinsic
from numba.extending import intrinsic

# Slots of the address array.
FN_RATES, FN_OBS, FN_SW, FN_OBSW, FN_JUMP, N_FN = range(6)

_F64P = types.CPointer(types.float64)
_I64T = types.int64
RATES_SIG = types.int64(types.float64, _F64P, _F64P, _I64T, _F64P, _I64T, _F64P, _F64P, _F64P, _I64T)
SCALAR_SIG = types.float64(types.float64, _F64P, _F64P, _I64T, _F64P, _I64T)
OBSW_SIG = types.float64(types.float64, _F64P, _F64P, _I64T, _F64P, _I64T, _F64P)
JUMP_SIG = types.int64(_F64P, _F64P, _F64P, _I64T)


# --- the integrator's side: calls through an address -----------------------

def _data(context, builder, ty, value):
    if not (isinstance(ty, types.Array) and ty.dtype == types.float64 and ty.layout == "C"):
        raise TypeError(f"a law's callback takes C-contiguous float64 arrays, got {ty}")
    return context.make_array(ty)(context, builder, value).data


def _length(context, builder, ty, value):
    return builder.extract_value(context.make_array(ty)(context, builder, value).shape, 0)


_DBL = ir.DoubleType()
_I64 = ir.IntType(64)
_PDBL = _DBL.as_pointer()


def _pointer(builder, addr, ret, args):
    return builder.inttoptr(addr, ir.FunctionType(ret, args).as_pointer())


@intrinsic
def rates_at(typingctx, addr, t, y, P, F, ws, f, J, want_jac):
    """``rates`` at ``addr``: fills f (and J if want_jac); True if ok."""
    sig = types.boolean(addr, t, y, P, F, ws, f, J, want_jac)

    def codegen(context, builder, signature, args):
        a, tt, *arrs, wj = args
        tys = signature.args[2:8]
        ptrs = [_data(context, builder, ty, v) for ty, v in zip(tys, arrs)]
        nP = _length(context, builder, tys[1], arrs[1])
        nF = _length(context, builder, tys[2], arrs[2])
        fp = _pointer(builder, a, _I64, [_DBL, _PDBL, _PDBL, _I64, _PDBL, _I64, _PDBL, _PDBL, _PDBL, _I64])
        r = builder.call(fp, [tt, ptrs[0], ptrs[1], nP, ptrs[2], nF, ptrs[3], ptrs[4], ptrs[5],
                              builder.zext(wj, _I64)])
        return builder.icmp_signed("!=", r, ir.Constant(_I64, 0))

    return sig, codegen


@intrinsic
def scalar_at(typingctx, addr, t, y, P, F):
    """``obs`` or ``sw`` at ``addr``."""
    sig = types.float64(addr, t, y, P, F)

    def codegen(context, builder, signature, args):
        a, tt, *arrs = args
        ptrs = [_data(context, builder, ty, v) for ty, v in zip(signature.args[2:], arrs)]
        nP = _length(context, builder, signature.args[3], arrs[1])
        nF = _length(context, builder, signature.args[4], arrs[2])
        fp = _pointer(builder, a, _DBL, [_DBL, _PDBL, _PDBL, _I64, _PDBL, _I64])
        return builder.call(fp, [tt, ptrs[0], ptrs[1], nP, ptrs[2], nF])

    return sig, codegen


@intrinsic
def obsw_at(typingctx, addr, t, y, P, F):
    """``obsw`` at ``addr``: the tuple (obs, sw)."""
    sig = types.UniTuple(types.float64, 2)(addr, t, y, P, F)

    def codegen(context, builder, signature, args):
        a, tt, *arrs = args
        ptrs = [_data(context, builder, ty, v) for ty, v in zip(signature.args[2:], arrs)]
        nP = _length(context, builder, signature.args[3], arrs[1])
        nF = _length(context, builder, signature.args[4], arrs[2])
        # the slot lives for the call only (stacksave/stackrestore): an
        # alloca left in a step loop would take stack at every step
        i8p = ir.IntType(8).as_pointer()
        mod = builder.module
        save = cgutils.get_or_insert_function(mod, ir.FunctionType(i8p, []), "llvm.stacksave")
        restore = cgutils.get_or_insert_function(mod, ir.FunctionType(ir.VoidType(), [i8p]),
                                                 "llvm.stackrestore")
        sp = builder.call(save, [])
        out = builder.alloca(_DBL)
        fp = _pointer(builder, a, _DBL, [_DBL, _PDBL, _PDBL, _I64, _PDBL, _I64, _PDBL])
        g = builder.call(fp, [tt, ptrs[0], ptrs[1], nP, ptrs[2], nF, out])
        s = builder.load(out)
        builder.call(restore, [sp])
        return context.make_tuple(builder, signature.return_type, [g, s])

    return sig, codegen


@intrinsic
def jump_at(typingctx, addr, y, P_old, P_new):
    """``jump`` at ``addr``: maps y in place; True if it did."""
    sig = types.boolean(addr, y, P_old, P_new)

    def codegen(context, builder, signature, args):
        a, *arrs = args
        ptrs = [_data(context, builder, ty, v) for ty, v in zip(signature.args[1:], arrs)]
        nP = _length(context, builder, signature.args[2], arrs[1])
        fp = _pointer(builder, a, _I64, [_PDBL, _PDBL, _PDBL, _I64])
        r = builder.call(fp, [*ptrs, nP])
        return builder.icmp_signed("!=", r, ir.Constant(_I64, 0))

    return sig, codegen


# From Python: one compiled function for every law (calling a law's own
# jitted function from Python would compile it once more, for Python's
# argument types).

@njit(cache=True)
def observe(addr, t, y, P, F):
    """The observable of the law whose ``obs`` callback is at ``addr``."""
    return scalar_at(addr, t, y, P, F)


@njit(cache=True)
def jump_state(addr, y, P_old, P_new):
    """The law's ``jump`` (callback at ``addr``): maps y in place."""
    return jump_at(addr, y, P_old, P_new)


# --- the law's side: its functions as callbacks ----------------------------

def compiled_sources(*functions) -> list[Path]:
    """The source files of the jitted functions reachable from ``functions``
    (through the names their code uses), which numba compiles into them:
    a cache keyed on these files is invalidated by an edit of any of them
    (numba's own check reads only the stamp of the defining file)."""
    seen, files = set(), set()
    todo = list(functions)
    while todo:
        fn = todo.pop()
        py = getattr(fn, "py_func", fn)
        if id(py) in seen or not hasattr(py, "__code__"):
            continue
        seen.add(id(py))
        here = Path(py.__code__.co_filename).resolve()
        files.add(here)
        files.update(_imported_modules(here))     # the constants its code freezes in
        codes = [py.__code__]
        while codes:
            code = codes.pop()
            codes.extend(c for c in code.co_consts if isinstance(c, pytypes.CodeType))
            for name in code.co_names:
                obj = py.__globals__.get(name)
                if isinstance(obj, CPUDispatcher):
                    todo.append(obj)
                elif isinstance(obj, _Intrinsic):      # its code generator is compiled in too
                    files.add(Path(obj._defn.__code__.co_filename).resolve())
        for cell in py.__closure__ or ():
            try:
                if isinstance(cell.cell_contents, CPUDispatcher):
                    todo.append(cell.cell_contents)
            except ValueError:      # an empty cell
                pass
    return sorted(files)


def _imported_modules(path: Path) -> set[Path]:
    """The package's own modules that ``path`` imports names from
    (relative imports): where the constants its compiled code reads are.
    Each file is parsed once per process while it is unchanged (a kernel
    and a law's callbacks reach ~8 files through ~40 functions)."""
    st = path.stat()
    return _imported_by(path, st.st_mtime_ns, st.st_size)


@functools.lru_cache(maxsize=256)
def _imported_by(path: Path, mtime_ns: int, size: int) -> frozenset[Path]:
    import ast

    out = set()
    todo = ast.parse(path.read_bytes()).body
    while todo:          # statements only: an import is never inside an expression
        node = todo.pop()
        if isinstance(node, ast.ImportFrom) and node.level > 0 and node.module:
            base = path.parent
            for _ in range(node.level - 1):
                base = base.parent
            f = base.joinpath(*node.module.split(".")).with_suffix(".py")
            if f.exists():
                out.add(f.resolve())
        for name in ("body", "orelse", "finalbody", "handlers", "cases"):
            block = getattr(node, name, None)
            if isinstance(block, list):
                todo.extend(block)
    return frozenset(out)


def sources_digest(files) -> str:
    h = hashlib.sha256()
    for f in files:
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


# What the templates' globals name, bound per law in Callbacks.cfuncs (these
# placeholders are never compiled).
RATES = OBS = SW = OBSW = JUMP = None
N = NWS = 0


def _templates(key):
    """The five callbacks, as plain functions: the law's functions and
    sizes come in through their globals (RATES, OBS, SW, OBSW, JUMP, N,
    NWS), ``key`` (the law's name and sources digest) through the closure,
    which numba's cache index hashes, so one law's cache entry is never
    taken for another's."""

    def rates(t, y, P, nP, F, nF, ws, f, J, want_jac):
        if len(key) == 0:               # never true: puts the key in the cache index
            return 0
        ok = RATES(t, carray(y, (N,)), carray(P, (nP,)), carray(F, (nF,)), carray(ws, (NWS,)),
                   carray(f, (N,)), carray(J, (N, N)), want_jac != 0)
        return 1 if ok else 0

    def obs(t, y, P, nP, F, nF):
        if len(key) == 0:
            return 0.0
        return OBS(t, carray(y, (N,)), carray(P, (nP,)), carray(F, (nF,)))

    def sw(t, y, P, nP, F, nF):
        if len(key) == 0:
            return 0.0
        return SW(t, carray(y, (N,)), carray(P, (nP,)), carray(F, (nF,)))

    def obsw(t, y, P, nP, F, nF, out):
        if len(key) == 0:
            return 0.0
        g, s = OBSW(t, carray(y, (N,)), carray(P, (nP,)), carray(F, (nF,)))
        out[0] = s
        return g

    def jump(y, P_old, P_new, nP):
        if len(key) == 0:
            return 0
        return 1 if JUMP(carray(y, (N,)), carray(P_old, (nP,)), carray(P_new, (nP,))) else 0

    return (rates, RATES_SIG), (obs, SCALAR_SIG), (sw, SCALAR_SIG), (obsw, OBSW_SIG), (jump, JUMP_SIG)


class Callbacks:
    """A law's five callbacks, compiled (or loaded from numba's cache) on
    first use; :attr:`addresses` is the array an integrator takes."""

    def __init__(self, name, rates, obs, sw, obsw, jump, n, n_ws):
        self.name = name
        self._functions = (rates, obs, sw, obsw, jump)
        self._sizes = (n, n_ws)
        self._cfuncs = None
        self._addresses = None

    def sources(self) -> list[Path]:
        return compiled_sources(*self._functions, _templates)

    @property
    def cfuncs(self):
        if self._cfuncs is None:
            rates, obs, sw, obsw, jump = self._functions
            n, n_ws = self._sizes
            key = f"{self.name}:{sources_digest(self.sources())}"
            scope = dict(globals(), RATES=rates, OBS=obs, SW=sw, OBSW=obsw, JUMP=jump, N=n,
                         NWS=n_ws)
            made = []
            ident = self.name.replace("-", "_")
            for fn, sig in _templates(key):
                g = pytypes.FunctionType(fn.__code__, scope, f"{ident}_{fn.__name__}", None,
                                         fn.__closure__)
                g.__qualname__ = f"{ident}_{fn.__name__}"
                # error_model numpy: a division by zero is inf/nan (a rejected step), not an exception
                made.append(cfunc(sig, cache=True, error_model="numpy", nogil=True)(g))
            self._cfuncs = tuple(made)
        return self._cfuncs

    @property
    def addresses(self) -> np.ndarray:
        if self._addresses is None:
            self._addresses = np.array([c.address for c in self.cfuncs], dtype=np.int64)
        return self._addresses
