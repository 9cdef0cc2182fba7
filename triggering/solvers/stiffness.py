"""The two tests of ``solver.method: auto`` (:mod:`.auto`): is the explicit
method's step bounded by stability (switch to the stiff method), is the
stiff method's step well inside the explicit method's stability bound
(switch back).

Explicit to stiff: Hairer's test of ``dop853.f`` (Hairer, Norsett & Wanner,
*Solving ODEs I*, 2nd ed., 1993, Sec. II.10 and the code; the idea in
Hairer & Wanner, *Solving ODEs II*, 2nd ed., 1996, Sec. IV.2, "Automatic
stiffness detection").  After an accepted step, two stage points at the
step's end, the 12th stage's argument Y12 and the new solution y1 (both at
t + h), give h |lambda| ~ h ||f(y1) - f(Y12)|| / ||y1 - Y12||: their
difference is the step's error, which along a stiff direction is what
stability amplifies.  A step with h |lambda| > 6.1 (DOP853's stability
region reaches about -6.1 on the real axis) is a stiff vote; 5 votes,
counted until 15 non-stiff steps in a row reset them, make the problem
stiff (the counters IASTI and NONSTI of dop853.f, which asks 15 votes and
resets after 6: a stability-limited DOP853 run has runs of 6 calm steps
after each rejection, and on the paper's Fig. 3 the reset after 6 kept
DOP853 in stick for thousands of steps).  dop853.f only warns, so it can
wait for 15; here each vote is a stability-bounded step of 12 stages where
Rodas would take a longer one, and a wrong hand-over costs at most the 15
calm Rodas steps of the way back: with 5 the STZ grid of
benchmarks/bench_grid.py takes 12 % fewer right-hand-side evaluations
(Fig. 3: 16 %), and a smooth scene (rsfmodel's velocity step) still never
switches (with 3 it does).  Unlike dop853.f the
norms are weighted by the error tolerances (atol + rtol |y|), as the
error estimate is: the state's components here differ by many orders of
magnitude (a stress ratio, a slip in metres, a state variable in
seconds), and an unweighted norm would measure the largest of them only.

Stiff to explicit: the stiff method already has the Jacobian J at each
step's start; LSODA switches back to its explicit method where the step
its stability would allow (a bound over ||J||) beats the step it takes
(Petzold, SIAM J. Sci. Stat. Comput. 4 (1983) 136-148).  Here the spectral
radius rho(J) is estimated by four power iterations on the weighted
Jacobian D^-1 J D (D = diag(atol + rtol |y|), a similarity: the same
eigenvalues, and a start vector of ones means every component at its
tolerance), which, unlike a matrix norm, is not inflated by the pure
integrators of the state (slip and load-point displacement have zero
columns).  A step with h rho <= 3 (half of 6.1: a DOP853 step costs about
twice a Rodas step, and its eighth order lets its accuracy ask for longer
steps) is a calm vote, 15 in a row switch back; any other step resets the
count.  The two thresholds leave a factor two between them, so a scene at
the border does not switch at every step.
"""
from __future__ import annotations

import math

from numba import njit

from .base import K_CALM_N, K_STIFF_N

STIFF_HLAMBDA = 6.1        # dop853.f: h |lambda| beyond DOP853's stability on the real axis
CALM_HRHO = 3.0            # h rho(J) under which the explicit method would do better
N_STIFF_VOTES = 5          # stiff votes that hand over (dop853.f's IASTI limit: 15; see above)
N_CALM_VOTES = 15          # calm steps in a row that hand back
N_RESET = 15               # non-stiff steps in a row that clear the stiff votes (dop853.f: 6)
N_POWER = 4                # power iterations for rho(J)


@njit(inline="always")
def stiff_vote(h, y, y1, y12, f1, f12, atol, rtol, carry):
    """Hairer's test after an accepted explicit step (y the step's start,
    y1 its end, y12 the 12th stage's argument, f1 and f12 f there).
    Counts in ``carry``; True once the problem is stiff (the counters are
    then cleared)."""
    num = 0.0
    den = 0.0
    for i in range(y.shape[0]):
        sk = atol[i] + rtol * max(abs(y[i]), abs(y1[i]))
        num += ((f1[i] - f12[i]) / sk) ** 2
        den += ((y1[i] - y12[i]) / sk) ** 2
    hlamb = h * math.sqrt(num / den) if den > 0.0 else 0.0
    if hlamb > STIFF_HLAMBDA:
        carry[K_CALM_N] = 0.0
        carry[K_STIFF_N] += 1.0
        if carry[K_STIFF_N] >= N_STIFF_VOTES:
            carry[K_STIFF_N] = 0.0       # K_CALM_N is 0: the stiff method's count starts there
            return True
    else:
        carry[K_CALM_N] += 1.0
        if carry[K_CALM_N] >= N_RESET:
            carry[K_STIFF_N] = 0.0
    return False


@njit(inline="always")
def calm_vote(h, y, J, atol, rtol, v, w, carry):
    """The way back after an accepted stiff step from ``y`` with the
    Jacobian ``J`` there: h rho(J) by :data:`N_POWER` power iterations on
    the weighted Jacobian (``v``, ``w``: scratch vectors).  Counts in
    ``carry``; True once 15 steps in a row were calm (the count is then
    cleared)."""
    n = y.shape[0]
    for i in range(n):
        v[i] = 1.0
    vnorm = math.sqrt(n)
    rho = 0.0
    for _ in range(N_POWER):
        wnorm = 0.0
        for i in range(n):
            si = atol[i] + rtol * abs(y[i])
            acc = 0.0
            for j in range(n):
                acc += J[i, j] * (atol[j] + rtol * abs(y[j])) * v[j]
            w[i] = acc / si
            wnorm += w[i] * w[i]
        wnorm = math.sqrt(wnorm)
        rho = wnorm / vnorm
        if not (wnorm > 0.0 and math.isfinite(wnorm)):
            break
        for i in range(n):
            v[i] = w[i] / wnorm
        vnorm = 1.0
    if h * rho <= CALM_HRHO:     # NaN (a non-finite J) is not calm
        carry[K_CALM_N] += 1.0
        if carry[K_CALM_N] >= N_CALM_VOTES:
            carry[K_CALM_N] = 0.0
            return True
    else:
        carry[K_CALM_N] = 0.0
    return False
