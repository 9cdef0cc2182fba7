"""ln of int_a^b exp(u(t)) dt over the pieces of a stress history, without
overflow or cancellation.

On a piece where u is linear (steps, records, tables and the background
stressing: everything but the analytic pulses) the integral is exact:

    int_a^b e^u = e^{u(a)} h (e^z - 1)/z,   h = b - a,  z = u(b) - u(a),

taken in logs through :func:`log_exprel` (expm1; the large-z branch
without overflow).  On a piece with a Hann, Tukey or Gaussian pulse u is
not linear: there QUADPACK's adaptive Gauss-Kronrod (``scipy.integrate.
quad``, QAGS) integrates e^{u - m}, m the largest of u at 65 points of the
piece, to a relative error ``rtol``; its error estimate is checked and a
piece it cannot bring within 100 rtol is an :class:`IntegralError` naming
the piece.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["IntegralError", "log_exprel", "log_piece_integrals", "QUAD_RTOL"]

QUAD_RTOL = 1e-12
_PROBES = 65


class IntegralError(ArithmeticError):
    """A piece the adaptive quadrature could not integrate to its tolerance."""


def log_exprel(z):
    """ln((e^z - 1)/z): for z > 1 as z + ln(1 - e^-z) - ln z (no
    overflow); for |z| < 1e-3 its series z/2 + z^2/24 - z^4/2880 (to 1e-24;
    the log of a ratio within an ulp of 1 would be only absolutely exact);
    else ln(expm1(z)/z)."""
    z = np.asarray(z, dtype=float)
    out = np.empty(z.shape)
    big, tiny = z > 1.0, np.abs(z) < 1e-3
    zb, zt = z[big], z[tiny]
    out[big] = zb + np.log(-np.expm1(-zb)) - np.log(zb)
    out[tiny] = zt / 2 + zt * zt / 24 - zt ** 4 / 2880
    rest = ~big & ~tiny
    zr = z[rest]
    out[rest] = np.log(np.expm1(zr) / zr)
    return out


def log_piece_integrals(a, b, u_a, u_b, linear, u_at=None, *, rtol: float = QUAD_RTOL) -> tuple:
    """ln int_{a_i}^{b_i} e^{u(t)} dt for every piece i, and the largest
    relative error estimate of the quadrature (0 if none was needed).

    ``u_a``, ``u_b``: u at each piece's ends (its own one-sided limits:
    a jump of u at a breakpoint belongs to neither piece); ``linear``: the
    pieces where u is linear between them; ``u_at(i, t)``: u on piece i at
    the float t, for the others."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    u_a, u_b = np.asarray(u_a, dtype=float), np.asarray(u_b, dtype=float)
    linear = np.asarray(linear, dtype=bool)
    h = b - a
    with np.errstate(divide="ignore"):
        out = u_a + np.log(h) + log_exprel(u_b - u_a)       # h = 0: -inf, no contribution
    worst = 0.0
    for i in np.flatnonzero(~linear & (h > 0)):
        out[i], err = _log_quad(u_at, int(i), float(a[i]), float(b[i]), rtol)
        worst = max(worst, err)
    return out, worst


def _log_quad(u_at, i: int, a: float, b: float, rtol: float) -> tuple[float, float]:
    from scipy.integrate import quad

    m = max(u_at(i, t) for t in np.linspace(a, b, _PROBES))
    val, err, info = quad(lambda t: math.exp(u_at(i, t) - m), a, b, epsabs=0.0, epsrel=rtol,
                          limit=500, full_output=True)[:3]
    rel = err / val if val > 0 else math.inf
    if not rel <= 100.0 * rtol:
        raise IntegralError(f"the integral of K over [{a:.9g}, {b:.9g}] s (a stress pulse) did not "
                            f"converge: QUADPACK's error estimate is {rel:.3g} of the value, "
                            f"expected <= {100 * rtol:g} after {info['last']} subintervals")
    return m + math.log(val), rel
