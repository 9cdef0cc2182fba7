"""Numerical stress tests (issue 6): property-based runs over a wide box.

Every generated experiment is run through :func:`triggering.run` and its
outputs are checked against what must hold for *any* input in the box:

* pressure 1 to 1000 MPa (with optional pressure steps), imposed shear rate
  1e-4 to 1e5 /s (rate steps, ramps, holds), frictional or frictionless
  grains, initial mu 0 to 1 and chi 0.05 to 1, rtol 1e-3 to 1e-12, Rodas4,
  Rodas5P and Radau5 (the compiled methods; scipy-radau has no step budget);
* 0 to 3 vibration pulses (window, hann, tukey, gaussian, some repeated as
  trains), peak rho 1e-10 to 0.1 (no pulse: rho = 0), placed by time or
  strain, as short as one inertial time tau = a sqrt(rho_G / p)
  (a = 350 um, rho_G = 1600 kg/m^3: 1.8 us at 60 MPa, 0.44 us at 1000 MPa).

**Run length.**  The model's strain scale is the elastic strain p/G of a
stress of order p (G = 109 MPa): loading from rest to yield takes ~0.5 p/G
and a stick-slip cycle at 40 MPa ~0.3 (0.8 p/G).  Each case runs to a total
strain k p/G, k from 1e-2 (barely loaded) to 5 (a few cycles): a strain of
1e-4 to 46, i.e. from a nanosecond of model time at 1e5/s to days at
1e-4/s.  The integrator treats both alike; ``solver.max_steps`` = 200,000
bounds the work and each case's time is measured.

**Checks** (:func:`check_run`; each violation carries a code):

1. ``status``: one of success / max_steps / step_underflow / domain_error;
   success reaches the final time and strain; a failure stops before the
   end and its message says where and why (``t =``, ``strain``, ``mu``,
   ``chi``);
2. ``nan``: no NaN or infinity in the trajectory, the summary (final state,
   times, means, solver counters) or the event table, except the documented
   empty cells (first event: ``recurrence_s`` and what derives from it;
   an event still open at the end: ``end_time_s``, ``end_strain`` and what
   is measured onset-to-end);
3. ``budget``: accepted + rejected steps <= max_steps; CPU time of the
   run below ``CPU_LIMIT`` (immune to a busy CI machine) and wall time
   below ``WALL_LIMIT`` (a hang that does not spend CPU);
4. ``chi``: chi > 0 at every row and in the final state;
5. ``mu``: mu >= 0 (the imposed rate is >= 0 and gdot_pl vanishes with mu,
   so the exact flow never crosses mu = 0), to 10 step tolerances (a global
   error);
6. ``plastic``: the plastic strain does not decrease between consecutive
   rows with mu > 0, to the step tolerance (see :func:`_step_tolerance`);
7. ``eqW``: the second law, eq:W (reading in :func:`check_run`);
8. ``invariant``: eq:sdot and eq:v_pl give d/dt [mu + (G/p) gamma_pl] =
   (G/p) gdot, so within a pressure segment mu + (G/p)(gamma_pl - strain)
   is constant.  Rosenbrock methods keep linear invariants exactly (here
   c^T J = 0 with c = (1, 0, G/p)), dense output too, so this checks the
   bookkeeping of every row (strain column, pressure steps, event rows);
9. ``consistency``: time non-decreasing, last row = final state, events
   ordered inside the run, stress drops >= 0.

**Known package bugs.**  A violation whose code is in :data:`KNOWN_BUGS`
does not fail the box: it is counted and printed, and a strict-xfail test
below reproduces it minimally.  When the package is fixed, that xfail test
turns XPASS (a failure under ``strict=True``): delete it and the entry in
:data:`KNOWN_BUGS`, and the box enforces the check again.

Plus: the same case with and without a trajectory gives identical events
and final state, and a long run of more than 1000 stick-slip cycles whose
recurrence must not drift.

CI runs ``N_CI`` generated cases (derandomized: the same ones every run);
``pytest --long`` runs ``N_LONG``.  The distribution of wall times, steps
and outcomes is printed at the end of each property test.
"""
from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import triggering
from triggering.experiment.load import from_dict
from triggering.experiment.schedule import build_timeline

from conftest import SHARED

# with test_radau5 (the Radau5 kernel compiled in one worker, conftest.py)
pytestmark = pytest.mark.xdist_group(SHARED)

# --- the box -------------------------------------------------------------

P_MIN, P_MAX = 1.0, 1000.0          # MPa
RATE_MIN, RATE_MAX = 1e-4, 1e5      # 1/s
RHO_MIN, RHO_MAX = 1e-10, 0.1       # peak rho of a pulse
RTOL_MIN, RTOL_MAX = 1e-12, 1e-3
CHI_MIN, CHI_MAX = 0.05, 1.0
K_MIN, K_MAX = 1e-2, 5.0            # run length in elastic strains p/G
G_MPA = 109.0                       # shear modulus of both presets
GRAIN, RHO_G = 350e-6, 1600.0       # m, kg/m^3
EPS = np.finfo(float).eps

MAX_STEPS = 200_000
CPU_LIMIT = 5.0                     # s per case (quiet machine: median 2 ms, max ~1.1 s)
WALL_LIMIT = 20.0
N_CI = 1000
N_LONG = 5000
STATUSES = ("success", "max_steps", "step_underflow", "domain_error")

TRAJ_COLUMNS = ["time_s", "strain", "shear_stress_MPa", "mu", "chi", "plastic_strain_rate",
                "plastic_strain", "rho"]
# The documented empty cells of the event table.  Every other numeric cell
# (of these columns and of any column added later) must be finite.
FIRST_EVENT_EMPTY = {"recurrence_s", "cycle_phase"}
OPEN_EVENT_EMPTY = {"end_time_s", "end_strain", "duration_s", "plastic_strain_released", "chi_jump"}

# Material constants the eq:W check needs (both presets share them).
EPS0, MU1, MU2, A0 = 1.5, 0.3, 3.7e-3, 0.01

# Violation codes that are known package bugs, each reproduced by the
# strict-xfail test named here.  They are counted, not failed, in the box.
KNOWN_BUGS = {
    # accepted steps with errors of ~10-1000 step tolerances next to the
    # yield kink of eq:m_eq (rho = 0), at slow rates: plastic strain runs
    # backwards (mostly rtol >= 1.4e-5, once at 2.9e-7 in 1000 cases; since
    # spurious branch switches are refused, only at the first yield)
    "plastic": "test_known_bug_first_flowing_step_at_yield_runs_plastic_strain_back",
    # a located crossing written 1 ulp after the end of its interval (and
    # after the row of the interval's end): time runs back by an ulp
    # final strain off by (shear rate) x (round-off of the absolute time):
    # a fast segment after a long one
    "time-resolution": "test_known_bug_final_strain_after_a_long_segment",
}


def inertial_time(p_mpa):
    """tau = a sqrt(rho_G / p), p in Pa (Sec. IV)."""
    return GRAIN * np.sqrt(RHO_G / (np.asarray(p_mpa, dtype=float) * 1e6))


# --- strategies ----------------------------------------------------------

def log_uniform(lo: float, hi: float):
    """Log-uniform in [lo, hi]; the ends themselves are drawn often."""
    inner = st.floats(math.log10(lo), math.log10(hi)).map(lambda e: min(hi, max(lo, 10.0 ** e)))
    return st.one_of(st.sampled_from([lo, hi]), inner)


# built once: a strategy made inside a draw is made again for every case, and
# hypothesis digests each new one's lambda from its source (a third of the
# box's generation time); the same strategies, so the same cases
PRESSURES = log_uniform(P_MIN, P_MAX)
RATES = log_uniform(RATE_MIN, RATE_MAX)
RUN_LENGTHS = log_uniform(K_MIN, K_MAX)
HOLDS = log_uniform(1e-3, 10.0)
RHOS = log_uniform(RHO_MIN, RHO_MAX)
RTOLS = log_uniform(RTOL_MIN, RTOL_MAX)


@st.composite
def loading_histories(draw, p: float):
    """(loading list, total strain, total time, pressures used)."""
    rate = draw(RATES)
    total = draw(RUN_LENGTHS) * p / G_MPA
    shape = draw(st.sampled_from(["constant", "constant", "rate-step", "ramp", "hold", "pressure-step"]))
    if shape == "constant":
        return [dict(shear_rate=rate, until_strain=total)], total, total / rate, (p,)
    s1 = draw(st.floats(0.1, 0.9)) * total
    t1 = s1 / rate
    if shape == "rate-step":
        r2 = draw(RATES)
        return ([dict(shear_rate=rate, until_strain=s1), dict(shear_rate=r2, until_strain=total)],
                total, t1 + (total - s1) / r2, (p,))
    if shape == "ramp":
        r2 = draw(RATES)
        return ([dict(shear_rate=rate, shear_rate_end=r2, until_strain=total)],
                total, 2.0 * total / (rate + r2), (p,))
    if shape == "hold":
        hold = t1 * draw(HOLDS)
        return ([dict(shear_rate=rate, until_strain=s1), dict(shear_rate=0.0, duration=hold),
                 dict(shear_rate=rate, until_strain=total)],
                total, t1 + hold + (total - s1) / rate, (p,))
    p2 = draw(PRESSURES)
    return ([dict(shear_rate=rate, until_strain=s1), dict(shear_rate=rate, until_strain=total, pressure=p2)],
            total, total / rate, (p, p2))


@st.composite
def pulses(draw, total_strain: float, total_time: float, tau: float):
    """One vibration pulse (or train) somewhere in the run, as short as tau."""
    kind = draw(st.sampled_from(["window", "hann", "tukey", "gaussian"]))
    d: dict = dict(kind=kind, rho=draw(RHOS))
    ct = draw(st.one_of(st.none(), st.floats(CHI_MIN, CHI_MAX)))
    if ct is not None:
        d["chi_tilde"] = ct
    # length from one inertial time up to the whole run
    length = tau * 10.0 ** draw(st.floats(0.0, math.log10(max(total_time / tau, 1.0))))
    u = draw(st.floats(0.0, 0.95))
    if kind == "gaussian":
        d["sigma"] = length
        d["center_time"] = u * total_time
        if draw(st.booleans()) and 16.0 * length < 0.5 * total_time:
            d["count"] = draw(st.integers(2, 3))
            d["period"] = 16.0 * length * draw(st.floats(1.0, 2.0))
        return d
    if draw(st.booleans()):
        d["start_time"] = u * total_time
    else:
        d["start_strain"] = u * total_strain
    d["duration"] = length
    if kind == "tukey":
        d["taper"] = draw(st.floats(0.0, 1.0))
    if draw(st.integers(0, 3)) == 0 and length < 0.3 * total_time:
        d["count"] = draw(st.integers(2, 3))
        d["period"] = length * draw(st.floats(1.0, 3.0))
    return d


@st.composite
def experiments(draw) -> dict:
    p = draw(PRESSURES)
    loading, total, t_end, pressures = draw(loading_histories(p))
    tau = float(inertial_time(max(pressures)))
    n_pulses = draw(st.sampled_from([0, 0, 1, 1, 2, 3]))
    vibration = [draw(pulses(total, t_end, tau)) for _ in range(n_pulses)]
    solver = dict(method=draw(st.sampled_from(["rodas", "rodas", "rodas5p", "radau5"])),
                  rtol=draw(RTOLS), max_steps=MAX_STEPS)
    if draw(st.integers(0, 4)) == 0:
        solver["max_step"] = t_end * 10.0 ** -draw(st.floats(0.0, 3.0))
    return dict(
        name="stress", pressure=p, friction=draw(st.booleans()),
        initial=dict(mu=draw(st.floats(0.0, 1.0)), chi=draw(st.floats(CHI_MIN, CHI_MAX))),
        loading=loading, vibration=vibration, solver=solver,
        outputs=["trajectory", "events", "summary"])


# --- the checks ----------------------------------------------------------

def _finite(x) -> bool:
    return x is not None and math.isfinite(float(x))


def _step_tolerance(y, rtol, atol):
    """What one step may get wrong in a component of size |y|.

    The error norm is the RMS over the 3 components of the error estimate
    scaled by atol + rtol |y|, so one component may carry sqrt(3) of its
    weight; allow 10 weights.  Plus round-off: the linear solves mix the
    components (mu, chi ~ 0.1-1) into each other, so every component
    carries a few eps absolute; allow 100 eps (1 + |y|).  (At rtol 1e-12,
    atol = 1e-15 is itself only ~5 eps.)"""
    y = np.abs(y)
    return 10.0 * (atol + rtol * y) + 100.0 * EPS * (1.0 + y)


def _time_resolution(tl, t):
    """Strain error that rounding the absolute time to t's ulp causes: the
    fastest rate times a few ulps of the time."""
    return 4.0 * float(np.max(np.abs(np.r_[tl.rate0, tl.rate0 + tl.slope * np.diff(tl.t)]))) \
        * np.spacing(np.abs(t))


def check_run(spec: dict, r, wall: float, metrics: dict | None = None,
              cpu: float | None = None) -> list[tuple[str, str]]:
    """Every invariant of the module docstring; returns (code, message) pairs.

    **eq:W, the second law.**  Sec. II: W = V s gdot_pl - p sum_alpha
    (dV/dLambda_alpha) Lambda_alpha_dot + p V Y / tau >= 0, and (Coleman-
    Noll) each independently variable term must be non-negative on its own.
    Sec. IV: with the STZ internal variables at their quasistationary
    values (Lambda = Lambda_eq = 2 e^{-1/chi}, m = m_eq) the Pechenik
    hypothesis eq:Gamma identifies the plastic work dissipated per STZ,
    tau mu gdot_pl = eps0 mu0 Lambda_eq Gamma, and Gamma, a noise strength,
    must be >= 0; the vibrational work Y = A0 rho is >= 0.  Per unit
    p V0 / tau the checkable statements at every trajectory row are

    * (a) tau mu gdot_pl >= 0: plastic flow is in the direction of the
      stress (the shear work is dissipated, never returned);
    * (b) Gamma = tau mu gdot_pl / (eps0 mu0 Lambda_eq) >= 0 and finite, with
      mu0 Lambda_eq = 2 (mu1 e^{-1/chi} + mu2) (eq:mu_0) from the row's chi;
      by the second form of eq:Gamma, 2 (mu/mu0) R0 (T - m_eq) >= 0: the
      quasistationary bias m_eq never exceeds T in the direction of mu;
    * (c) the total, tau mu gdot_pl + A0 rho >= 0, rho >= 0.

    The package computes T - m_eq as T (B + S - 2)/(B + S) with a numerator
    that is non-negative in every branch (docs/choices.md), so the sign of
    gdot_pl is the sign of mu *exactly* in floating point: (a)-(c) are
    checked with zero tolerance.  A negative value is a sign error, not
    round-off.
    """
    bad: list[tuple[str, str]] = []
    s = r.summary
    exp = r.experiment
    tl = build_timeline(exp)
    rtol, atol = s["solver"]["rtol"], s["solver"]["atol"]

    # 1. status and message
    status = s["status"]
    if status not in STATUSES:
        bad.append(("status", f"unknown status {status!r}"))
    if status == "success":
        if s["final_time_s"] != tl.t_end:
            bad.append(("status", f"success but final time {s['final_time_s']!r} != t_end {tl.t_end!r}"))
        miss = abs(s["final_strain"] - tl.final_strain)
        if miss > 1e-12 * tl.final_strain:
            code = "time-resolution" if miss <= _time_resolution(tl, tl.t_end) else "status"
            bad.append((code, f"success but final strain {s['final_strain']!r} != {tl.final_strain!r}"))
    else:
        msg = s["message"]
        for word in ("t =", "strain", "chi", "mu"):
            if word not in msg:
                bad.append(("status", f"failure message lacks {word!r}: {msg!r}"))
        if not s["final_time_s"] < tl.t_end:
            bad.append(("status", f"failure {status} but final time {s['final_time_s']!r} is the end"))

    # 2. finiteness
    fs = s["final_state"]
    for k in ("mu", "chi", "plastic_strain"):
        if not _finite(fs[k]):
            bad.append(("nan", f"final_state.{k} = {fs[k]!r}"))
    for k in ("final_time_s", "final_strain"):
        if not _finite(s[k]):
            bad.append(("nan", f"summary.{k} = {s[k]!r}"))
    for k in ("mean_recurrence_s", "mean_stress_drop_MPa"):
        if s.get(k) is not None and not _finite(s[k]):
            bad.append(("nan", f"summary.{k} = {s[k]!r}"))
    for k, v in s["solver"].items():
        if isinstance(v, (int, float)) and not isinstance(v, bool) and not _finite(v):
            bad.append(("nan", f"summary.solver.{k} = {v!r}"))
    tr = r.trajectory
    if tr is None or len(tr) == 0:
        bad.append(("consistency", "no trajectory"))
        return bad
    arr = tr[TRAJ_COLUMNS].to_numpy(dtype=float)
    nonfinite = ~np.isfinite(arr)
    if nonfinite.any():
        i, j = np.argwhere(nonfinite)[0]
        bad.append(("nan", f"trajectory has {int(nonfinite.sum())} non-finite values, first "
                           f"{TRAJ_COLUMNS[j]} = {arr[i, j]!r} at row {i} (t = {arr[i, 0]!r})"))
        arr = np.where(nonfinite, 0.0, arr)     # carry on with the other checks
    ev = r.events
    n_ev = len(ev)
    open_last = bool(n_ev) and not np.isfinite(float(ev["end_time_s"].iloc[-1]))
    for c in ev.columns:
        if not np.issubdtype(ev[c].dtype, np.number):
            continue
        v = ev[c].to_numpy(dtype=float)
        ok = np.isfinite(v)
        if c in FIRST_EVENT_EMPTY and n_ev:
            ok[0] = np.isnan(v[0])          # empty by definition
        if c in OPEN_EVENT_EMPTY and open_last:
            ok[-1] = np.isnan(v[-1])
        if not ok.all():
            bad.append(("nan", f"events.{c}: unexpected value at events "
                               f"{list(np.flatnonzero(~ok)[:5] + 1)}: {v[~ok][:5]}"))

    # 3. bounded work and time
    steps = s["solver"]["steps_accepted"] + s["solver"]["steps_rejected"]
    if steps > spec["solver"]["max_steps"]:
        bad.append(("budget", f"{steps} steps > max_steps {spec['solver']['max_steps']}"))
    if cpu is not None and cpu > CPU_LIMIT:
        bad.append(("budget", f"CPU time {cpu:.2f} s > {CPU_LIMIT} s ({steps} steps)"))
    if wall > WALL_LIMIT:
        bad.append(("budget", f"wall time {wall:.2f} s > {WALL_LIMIT} s ({steps} steps)"))

    t, strain, _, mu, chi, g, gpl, rho = arr.T      # TRAJ_COLUMNS, non-finite cells zeroed
    p = tl.pressure_at(t)
    # a state jump is two rows at one time, the second after it (Schedule.pressure_at)
    after = np.r_[False, t[1:] == t[:-1]]
    p = np.where(after, tl.pressure_at(t, ends=False), p)
    tau = inertial_time(p)

    # 4. chi > 0
    if not (np.all(chi > 0) and fs["chi"] > 0):
        i = int(np.argmin(chi))
        bad.append(("chi", f"chi = {chi[i]!r} <= 0 at t = {t[i]!r}"))

    # 5. mu >= 0: a property of the state, so its global error counts, not
    # one step's: allow 10 step tolerances (at rtol 1e-3, scipy Radau
    # undershoots mu = 0 by 65 atol on a vibrated layer at rest)
    tol_mu = 10.0 * _step_tolerance(max(float(mu.max()), 0.0), rtol, atol)   # the run's stress scale
    low = mu < -tol_mu
    if low.any():
        i = int(np.flatnonzero(low)[0])
        bad.append(("mu", f"mu = {mu[i]!r} < 0 at t = {t[i]!r} (tolerance {tol_mu!r})"))

    # 6. plastic strain non-decreasing under positive stress
    dg = np.diff(gpl)
    tol_g = _step_tolerance(gpl[1:], rtol, atol)
    back = (mu[:-1] > 0) & (mu[1:] > 0) & (dg < -tol_g)
    if back.any():
        i = int(np.flatnonzero(back)[0])
        bad.append(("plastic", f"plastic strain decreases by {-dg[i]!r} between t = {t[i]!r} and {t[i + 1]!r} "
                          f"under mu = {mu[i]!r}, {mu[i + 1]!r} (tolerance {tol_g[i]!r}, "
                          f"{-dg[i] / tol_g[i] * 10:.0f} step weights)"))

    # 7. eq:W (see the docstring): exact signs
    work = tau * mu * g
    neg = work < 0
    if neg.any():
        i = int(np.flatnonzero(neg)[0])
        bad.append(("eqW", f"tau mu gdot_pl = {work[i]!r} < 0 at t = {t[i]!r} (mu = {mu[i]!r}, "
                           f"gdot_pl = {g[i]!r})"))
    with np.errstate(over="ignore", under="ignore"):
        gamma = work / (EPS0 * 2.0 * (MU1 * np.exp(-1.0 / chi) + MU2))
    badg = ~(np.isfinite(gamma) & (gamma >= 0))
    if badg.any():
        i = int(np.flatnonzero(badg)[0])
        bad.append(("eqW", f"Gamma = {gamma[i]!r} at t = {t[i]!r}"))
    total = work + A0 * rho
    negw = (total < 0) | (rho < 0)
    if negw.any():
        i = int(np.flatnonzero(negw)[0])
        bad.append(("eqW", f"W = {total[i]!r} (rho = {rho[i]!r}) < 0 at t = {t[i]!r}"))

    # 8. the linear invariant mu + (G/p)(gamma_pl - strain), per pressure segment
    gp = G_MPA / p
    inv = mu + gp * (gpl - strain)
    worst_inv = 0.0
    for pv in np.unique(p):
        m = np.flatnonzero(p == pv)
        drift = np.abs(inv[m] - inv[m[0]])
        scale = np.abs(mu[m]) + gp[m] * (np.abs(gpl[m]) + np.abs(strain[m]))
        # the step tolerance of mu and (G/p) gamma_pl, accumulated over the
        # rows as a random walk, plus the time resolution of the strain column
        allowed = (_step_tolerance(scale, rtol, atol) * np.sqrt(np.arange(1, len(m) + 1))
                   + gp[m] * _time_resolution(tl, t[m]) * np.arange(1, len(m) + 1))
        ratio = drift / allowed
        j = int(np.argmax(ratio))
        worst_inv = max(worst_inv, float(ratio[j]))
        if ratio[j] > 1.0:
            bad.append(("invariant", f"mu + (G/p)(gamma_pl - strain) drifts by {drift[j]!r} "
                                     f"(allowed {allowed[j]!r}) at t = {t[m[j]]!r}, p = {pv!r}"))

    # 9. consistency
    if np.any(np.diff(t) < 0):
        i = int(np.flatnonzero(np.diff(t) < 0)[0])
        code = "time-ulp" if np.all(np.diff(t) >= -2.0 * np.spacing(np.abs(t[1:]))) else "consistency"
        bad.append((code, f"trajectory time goes back from {t[i]!r} to {t[i + 1]!r}"))
    last_stress = mu[-1] * tl.pressure_at(t[-1])
    # a run that fails on the first step after a pressure step reports the
    # state after the jump, the trajectory's last row the one before it
    final_stress = fs["mu"] * tl.pressure_at(s["final_time_s"], ends=False)
    if not (chi[-1] == fs["chi"] and gpl[-1] == fs["plastic_strain"] and t[-1] == s["final_time_s"]
            and (mu[-1] == fs["mu"] or math.isclose(last_stress, final_stress, rel_tol=1e-14))):
        bad.append(("consistency", f"last trajectory row ({mu[-1]!r}, {chi[-1]!r}, {gpl[-1]!r}) at "
                                   f"{t[-1]!r} != final state {fs} at {s['final_time_s']!r}"))
    if n_ev:
        on = ev.onset_time_s.to_numpy()
        if np.any(np.diff(on) <= 0) or on[0] < 0 or on[-1] > s["final_time_s"]:
            bad.append(("consistency", f"event onsets out of order or outside the run: {on[:5]}"))
        end = ev.end_time_s.to_numpy()
        closed = np.isfinite(end)
        if np.any(end[closed] < on[closed]):
            bad.append(("consistency", "an event ends before its onset"))
        if np.any((end[:-1] > on[1:]) & closed[:-1]):
            bad.append(("consistency", "an event ends after the next onset"))
        drop = ev.stress_drop_MPa.to_numpy()
        if np.any(drop < -1e-12 * ev.peak_stress_MPa.abs().to_numpy()):
            bad.append(("consistency", f"negative stress drop {drop.min()!r}"))

    if metrics is not None:
        metrics["plastic_ratio"] = float(np.max(np.where((mu[:-1] > 0) & (mu[1:] > 0), -dg / tol_g, 0.0),
                                                initial=0.0))
        metrics["invariant_ratio"] = worst_inv
        metrics["rows"] = len(t)
    return bad


def run_case(spec: dict):
    """Validate, run and time one case; returns (result, wall s, CPU s)."""
    exp = from_dict(spec)
    t0, c0 = time.perf_counter(), time.process_time()
    r = triggering.run(exp)
    return r, time.perf_counter() - t0, time.process_time() - c0


def _warm():
    """Compile (or load) every kernel the box uses before its time budget is
    checked: run alone, the first case of a method would pay its compilation."""
    for method in ("rodas", "rodas5p", "radau5"):
        triggering.run(dict(pressure=60, loading=[dict(shear_rate=100, until_strain=1e-3)],
                            solver=dict(method=method)))


# --- the property tests --------------------------------------------------

@pytest.fixture(scope="module")
def n_examples(request) -> int:
    return N_LONG if request.config.getoption("--long", default=False) else N_CI


def _settings(n: int):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                    print_blob=True)


def _report(name: str, walls, steps, outcomes, known, total: float) -> str:
    w = np.array(walls)
    q = np.percentile(w, [50, 90, 99, 100]) * 1e3
    return (f"\n{name}: {len(w)} cases in {total:.1f} s ({w.sum():.1f} s in runs); wall per case (ms): "
            f"median {q[0]:.1f}, p90 {q[1]:.1f}, p99 {q[2]:.1f}, max {q[3]:.1f}; steps: median "
            f"{int(np.median(steps))}, max {int(np.max(steps))}; outcomes {dict(outcomes)}; "
            f"known-bug hits {dict(known) or 0}")


def test_stress_box(n_examples, capsys):
    """Every check of :func:`check_run` on every generated case."""
    _warm()
    walls, steps, outcomes, known = [], [], Counter(), Counter()

    @_settings(n_examples)
    @given(experiments())
    def case(spec):
        r, wall, cpu = run_case(spec)   # an exception is a failure: results or a status, always
        walls.append(wall)
        steps.append(r.summary["solver"]["steps_accepted"] + r.summary["solver"]["steps_rejected"])
        outcomes[r.summary["status"]] += 1
        bad = check_run(spec, r, wall, cpu=cpu)
        for code, _ in bad:
            if code in KNOWN_BUGS:
                known[code] += 1
        bad = [m for code, m in bad if code not in KNOWN_BUGS]
        assert not bad, "\n".join([repr(spec), r.summary["message"], *bad])

    t0 = time.perf_counter()
    case()
    with capsys.disabled():
        print(_report("stress box", walls, steps, outcomes, known, time.perf_counter() - t0))


def test_outputs_do_not_change_the_run(n_examples):
    """Asking for events and summary only (no trajectory stored) integrates
    the same way: identical event table and final state, bit for bit."""
    _warm()

    @_settings(max(20, n_examples // 10))
    @given(experiments())
    def case(spec):
        spec = dict(spec, solver=dict(spec["solver"], max_steps=20_000))
        full = triggering.run(spec)
        lean = triggering.run(dict(spec, outputs=["events", "summary"]))
        assert lean.trajectory is None
        assert full.summary["final_state"] == lean.summary["final_state"]
        assert full.summary["status"] == lean.summary["status"]
        assert full.summary["solver"]["steps_accepted"] == lean.summary["solver"]["steps_accepted"]
        assert full.events.equals(lean.events), (full.events, lean.events)

    case()


# --- a long stick-slip run -------------------------------------------------

LONG_RTOL = 1e-8


def test_thousand_cycles_do_not_drift(capsys):
    """Frictional sand, 40 MPa, 100/s, to strain 310: ~1040 stick-slip
    cycles of ~2.97 ms (strain ~0.3 each), events and summary only.

    The cycle is a limit cycle, an attractor: a perturbation of the state
    decays within a cycle or two, so the local errors (~rtol per step) do
    not accumulate in the *period*, only in the phase (onset times).  Each
    recurrence is therefore the exact period up to an error of the order
    of the global error over one cycle, tolerance-proportional and the same
    in every cycle.  A secular drift (late cycles longer or shorter than
    early ones) would mean an error that grows with the run: the solver's
    state drifting off the limit cycle.  Bounds, after a transient of 10
    cycles:

    * the mean recurrence of the last 100 cycles equals that of the first
      100 to within 100 rtol (relative; measured: 3e-11 at rtol 1e-8);
    * every single recurrence lies within 100 rtol of the median (the
      per-cycle error does not wander; measured: 2e-9 spread);
    * a linear trend fitted to the recurrence against the cycle number
      changes it by less than 10 rtol over the whole run.
    """
    _warm()
    spec = dict(name="long", pressure=40, loading=[dict(shear_rate=100, until_strain=310)],
                solver=dict(rtol=LONG_RTOL), outputs=["events", "summary"])
    t0 = time.perf_counter()
    r = triggering.run(spec)
    wall = time.perf_counter() - t0
    assert r.ok, r.summary["message"]
    rec = r.events.recurrence_s.to_numpy()[1:]
    assert len(rec) >= 1000, len(rec)
    assert np.all(np.isfinite(rec))
    rec = rec[10:]
    med = np.median(rec)
    early, late = rec[:100].mean(), rec[-100:].mean()
    drift = late / early - 1.0
    spread = np.max(np.abs(rec / med - 1.0))
    slope = np.polyfit(np.arange(len(rec)), rec / med, 1)[0] * len(rec)
    with capsys.disabled():
        print(f"\nlong run: {len(rec) + 11} events, period {med * 1e3:.6f} ms, drift late/early "
              f"{drift:.2e}, max deviation {spread:.2e}, trend {slope:.2e} (rtol {LONG_RTOL:g}); "
              f"{r.summary['solver']['steps_accepted']} steps, {wall:.2f} s")
    assert 2.9e-3 < med < 3.05e-3
    assert abs(drift) < 100 * LONG_RTOL
    assert spread < 100 * LONG_RTOL
    assert abs(slope) < 10 * LONG_RTOL
    assert wall < 30.0


# --- failures the box found: minimal reproducers as regression tests -------


@pytest.mark.parametrize("method", ["rodas", "rodas5p", "radau5"])
def test_root_finder_survives_a_step_ending_on_a_threshold(method):
    """Found by the box (HEAD 28cca23 raised ZeroDivisionError out of
    triggering.run).  A step that ends with gdot_pl exactly equal to the
    extremum threshold gdot gives gb = 0 in Illinois root finding
    (solvers/rodas.py:_locate): the secant point theta = 1 is outside
    (0, 1), bisection takes 0.5, where obs - thr happens to equal ga; the
    bracket update counts fb = 0 as 'same side', sets fb = fa, and the next
    secant divides by zero.  Reproduced in pure Python by
    ``_locate.py_func`` on an observable that is flat and reaches the
    threshold exactly at theta = 1."""
    r = triggering.run({"pressure": 1000.0, "initial": {"mu": 1.192092896e-07, "chi": 0.9265652670460682},
                        "loading": [{"shear_rate": 1e5, "until_strain": 35.578825661516966}],
                        "solver": {"method": method, "rtol": 1.8929767345284685e-11,
                                   "max_step": 9.118958675487548e-07},
                        "outputs": ["events", "summary"]})
    assert r.ok, r.summary["message"]


@pytest.mark.parametrize("taper, duration, start", [(1e-310, 1e-9, 2e-5), (5e-51, 5e-6, 1e-7)])
def test_subresolution_taper_is_a_window(taper, duration, start):
    """Found by the box (HEAD 28cca23: ZeroDivisionError, resp.
    domain_error).  df/dt is a central difference in absolute time with
    dt = 1e-5 tscale; for a Tukey taper shorter than the resolution of t,
    dt underflows to 0 (0/0) or t +- dt == t and the difference is pure
    round-off (chi_hat's warm start differs between the two calls)
    divided by a sub-ulp dt (1e50 in d chi/dt).  Such a pulse is, to the
    integrator, a window: the same result as taper = 0."""
    base = dict(pressure=11.07, initial=dict(mu=0.3556, chi=0.869),
                loading=[dict(shear_rate=1.05, until_strain=0.001)], solver=dict(rtol=1e-10),
                outputs=["events", "summary"])
    pulse = dict(kind="tukey", rho=0.1, start_time=start, duration=duration)
    window = triggering.run(dict(base, vibration=[dict(pulse, taper=0.0)]))
    r = triggering.run(dict(base, vibration=[dict(pulse, taper=taper)]))
    assert window.ok and r.ok, r.summary["message"]
    for k, v in window.summary["final_state"].items():
        assert r.summary["final_state"][k] == pytest.approx(v, rel=1e-6, abs=1e-12)


def test_short_smooth_pulse_late_in_a_slow_run():
    """Found by the box (HEAD 28cca23: step_underflow after 8 steps at
    rtol <= 1e-8).  A Hann pulse of one inertial time (0.44 us at 1000
    MPa) at t = 5e4 s of a 1e-4/s run: dt = 1e-5 x 0.22 us = 2.2e-12 s is
    below ulp(5e4 s) = 7.3e-12 s, so the central difference for df/dt is
    round-off / dt.  The same pulse as a window integrates in 9 steps."""
    tau = float(inertial_time(1000.0))
    spec = dict(pressure=1000, loading=[dict(shear_rate=1e-4, until_strain=5.05)],
                vibration=[dict(kind="hann", rho=1e-3, start_time=5e4, duration=tau)],
                solver=dict(rtol=1e-8), outputs=["events", "summary"])
    window = triggering.run(dict(spec, vibration=[dict(spec["vibration"][0], kind="window")]))
    r = triggering.run(spec)
    assert window.ok and r.ok, r.summary["message"]


@pytest.mark.parametrize("method", ["rodas", "rodas5p", "radau5"])
def test_first_slip_at_high_pressure_is_passed(method):
    """Frictionless beads, 1000 MPa, 1/s: elastic loading to the yield
    point mu = mu0(0.18) = 1.257 at strain 11.53, one big slip, steady
    sliding to strain 46.  HEAD 28cca23 integrates it in 722 (Rodas4) /
    1387 (Rodas5P) accepted steps at rtol 1e-6 with one event; the
    working tree's first version of the yield-branch switching got stuck
    at the yield point (t = 11.5319 s, every step cut at the switching
    root: the step budget ran out with plastic strain -2e-12)."""
    r = triggering.run(dict(pressure=1000, friction=False, loading=[dict(shear_rate=1.0, until_strain=46)],
                            solver=dict(method=method, rtol=1e-6, max_steps=20_000),
                            outputs=["events", "summary"]))
    assert r.ok, r.summary["message"]
    assert r.summary["n_events"] >= 1
    assert r.summary["final_state"]["plastic_strain"] > 30


@pytest.mark.parametrize("method", ["rodas", "rodas5p", "radau5"])
def test_jamming_step_keeps_plastic_strain_monotone(method):
    """Found by the box (HEAD 28cca23; passes at b13d5db, which integrates
    the yield kink branch by branch).  1000 MPa, 1.7/s, mu = chi = 0.56,
    rtol 1e-4: while the layer jams (flowing -> no flow below yield), an
    accepted step of ~0.01 s moved the plastic strain backwards by ~250
    (Rodas4) / ~400 (Rodas5P) step weights; scipy Radau: no decrease."""
    r = triggering.run(dict(pressure=1000, initial=dict(mu=0.56, chi=0.56),
                            loading=[dict(shear_rate=1.7, until_strain=3)],
                            solver=dict(method=method, rtol=1e-4)))
    tr = r.trajectory
    mu, gpl = tr.mu.to_numpy(), tr.plastic_strain.to_numpy()
    tol = _step_tolerance(gpl[1:], r.summary["solver"]["rtol"], r.summary["solver"]["atol"])
    back = (mu[:-1] > 0) & (mu[1:] > 0) & (np.diff(gpl) < -tol)
    assert not back.any(), float(np.max(-np.diff(gpl) / tol))


@pytest.mark.parametrize("friction", [False, True])
def test_rodas5p_after_a_short_pulse_at_loose_tolerance(friction):
    """Found by the box (HEAD 28cca23; passes at b13d5db).  1000 MPa, 1/s,
    steady sliding; a window of rho = 4.3e-3 lasting one
    inertial time at t = 43 s.  After the pulse Rodas5P at rtol 1e-3 takes
    single steps of ~2.6 s and accepts them: frictionless, it ends at
    mu = 0.002 (Rodas4 and Radau: 0.40) and the located stress-extremum
    row inside that step has chi = -0.197 and gdot_pl = NaN in the
    trajectory; frictional, it ends at mu = -0.061 (a negative stress
    under positive loading), plastic strain 50.0 > total strain 45.9.
    Status: success in both.  Rodas4 on the same scenes: no violation."""
    r = triggering.run({"pressure": 1000.0, "friction": friction,
                        "initial": {"mu": 0.39156444790788114, "chi": 0.2811900562834695},
                        "loading": [{"shear_rate": 1.0, "until_strain": 45.87155963302752}],
                        "vibration": [{"kind": "window", "rho": 0.004336649244610881,
                                       "chi_tilde": 0.5112896622734824, "start_time": 43.017698203484365,
                                       "duration": 4.427188724235731e-07}],
                        "solver": {"method": "rodas5p", "rtol": 0.001}})
    tr = r.trajectory
    assert np.isfinite(tr[TRAJ_COLUMNS].to_numpy()).all()
    assert (tr.chi > 0).all()
    assert (tr.mu > -_step_tolerance(tr.mu, 1e-3, 1e-6)).all()
    # rtol 1e-10 (Rodas4): mu = 0.40184 frictionless, 0.44834 frictional
    assert r.summary["final_state"]["mu"] == pytest.approx(0.44834 if friction else 0.40184, abs=0.01)


@pytest.mark.parametrize("spec", [
    {"pressure": 1000.0, "initial": {"mu": 0.3, "chi": 0.15},
     "loading": [{"shear_rate": 0.06, "until_strain": 10.0},
                 {"shear_rate": 0.06, "until_strain": 46, "pressure": 170.0}],
     "solver": {"method": "rodas5p", "rtol": 1e-3}, "outputs": ["events", "summary"]},
    {"pressure": 1000.0, "initial": {"mu": 0.31538213366205065, "chi": 0.1530653461049522},
     "loading": [{"shear_rate": 0.06155965176888797, "until_strain": 10.24134824314892},
                 {"shear_rate": 0.06155965176888797, "until_strain": 45.87155963302752,
                  "pressure": 172.6222357109096}],
     "vibration": [{"kind": "hann", "rho": 6.922147566669396e-07, "start_time": 4.4414773941291e-05,
                    "duration": 4.16637568039791e-06}],
     "solver": {"method": "rodas5p", "rtol": 1e-3}, "outputs": ["events", "summary"]},
], ids=["step_underflow", "success"])
def test_pressure_drop_does_not_run_away(spec):
    """Found by the box at 1fafe2b (commit e5a1608, the error estimate
    filtered through (I - gamma h J)^-1; reverted in 40002a3).
    1000 MPa, 0.06/s, mu = 0.3, chi = 0.15, to strain 10; then the
    pressure drops to 170 MPa (mu jumps to 1.7 x 1000/170 = 10: a layer far
    above yield) and loading goes on to strain 46.  At b13d5db Rodas5P at
    rtol 1e-3 integrates it, final mu = 0.40, like Rodas4 and rtol 1e-6.
    With e5a1608 it accepted ~20 steps, the last ones hundreds of seconds
    long, into mu = -1.3e8, chi = 1.1e9, and then stopped with
    step_underflow; the box's case (second parameter: a tiny Hann pulse
    at the start, pressure 1000 -> 172.6 MPa) ended in 'success' at
    mu = -2.0e8, chi = 2.0e5, plastic strain 3.2e8 after 18 steps, the
    last one 579 s long.  The filtered estimate (I - gamma h J)^-1 err
    goes to 0 for the stiff components as h grows, whatever the step
    really did, when J at the step start no longer describes the step.
    (Radau5 guards this: on the first step and after a rejection, if the
    filtered err > 1 it is recomputed from f(t, y + err); Hairer & Wanner,
    Sec. IV.8.)  The same filter let Rodas5P at rtol 1e-3 dip to
    mu = -0.35 while creeping at 1000 MPa, 1e-4/s (frictional, mu = 0,
    chi = 0.9375, strain 45.9)."""
    r = triggering.run(spec)
    assert r.ok, r.summary["message"]
    assert 0.0 < r.summary["final_state"]["mu"] < 50.0


# --- known package bugs: minimal reproducers, expected to fail until fixed --
#
# Each encodes the right behaviour; ``strict=True`` turns a fix into a
# failure (XPASS) that says: delete the xfail mark and the KNOWN_BUGS entry.

def test_kink_step_accepted_with_large_error():
    """Regression (a strict xfail until spurious branch switches were
    refused): 1000 MPa, 1e-4/s, mu = chi = 0.5, rtol 1e-3, to strain 0.2:
    after the first slip the layer creeps along the yield surface
    (mu/mu0) T = 1, and Rodas4 accepted steps that moved the plastic strain
    *backwards* by ~300 step weights (b13d5db; 31 at 28cca23, 73 at
    0fa90f9), i.e. mu up faster than pure elastic loading allows.  The
    cause: each numerical dip below yield switched to the jammed branch
    (21 switches), which set off the sliding fallback, the kinked formula
    integrated as written.  The layer never jams here (at the surface
    d mu/dt = (G/p) gdot > 0 on both branches): now 0 switches, at most
    ~0.2 step weights back."""
    r = triggering.run(dict(pressure=1000, initial=dict(mu=0.5, chi=0.5),
                            loading=[dict(shear_rate=1e-4, until_strain=0.2)],
                            solver=dict(method="rodas", rtol=1e-3)))
    tr = r.trajectory
    mu, gpl = tr.mu.to_numpy(), tr.plastic_strain.to_numpy()
    tol = _step_tolerance(gpl[1:], r.summary["solver"]["rtol"], r.summary["solver"]["atol"])
    back = (mu[:-1] > 0) & (mu[1:] > 0) & (np.diff(gpl) < -tol)
    assert not back.any(), float(np.max(-np.diff(gpl) / tol))
    assert r.summary["solver"]["branch_switches"] == 0


@pytest.mark.xfail(strict=True,
                   reason="Rodas4's first step on the flowing branch after the first yield at a "
                          "slow rate runs the plastic strain back by ~17 step weights")
def test_known_bug_first_flowing_step_at_yield_runs_plastic_strain_back():
    """Found by the box (0fa90f9 and after the fix of spurious branch
    switches alike): frictional sand, 29 MPa, 1e-4/s, mu = 0.834, chi =
    0.2, rtol 1e-3.  Elastic loading reaches yield at t = 39.8 s (mu =
    0.8491); the first accepted step on the flowing branch (0.44 s, ending
    above yield, so not cut) takes the plastic strain from there down by
    1.7e-5, 17 step weights: its stages lie below yield, where the flowing
    branch, continued analytically, flows backwards."""
    r = triggering.run({"pressure": 29.17566390320763, "friction": True,
                        "initial": {"mu": 0.8342508107206745, "chi": 0.2},
                        "loading": [{"shear_rate": 1e-4, "until_strain": 0.01}],
                        "solver": {"method": "rodas", "rtol": 1e-3}})
    tr = r.trajectory
    mu, gpl = tr.mu.to_numpy(), tr.plastic_strain.to_numpy()
    tol = _step_tolerance(gpl[1:], r.summary["solver"]["rtol"], r.summary["solver"]["atol"])
    back = (mu[:-1] > 0) & (mu[1:] > 0) & (np.diff(gpl) < -tol)
    assert not back.any(), float(np.max(-np.diff(gpl) / tol))


def test_slow_creep_on_the_yield_kink():
    """Regression (a strict xfail until the step size restarted small after
    each branch switch): frictional sand, 60 MPa, 1e-4/s, default rtol
    1e-6, to strain 1.1: one slip event (at strain 0.69), then steady creep
    with mu a mere ~1.7e-10 (relative) above the yield surface
    (mu/mu0) T = 1, where gdot_pl leaves 0 with a slope of ~1e5/s per unit
    of (mu/mu0) T - 1.  The solution slides along the kink.  Before, each
    switch kept the step size of the step that crossed it: every excursion
    up gave gdot_pl ~ 0.1/s (1000 x the imposed rate: an 'event'), every
    one down jammed the layer; 100,000 steps (the budget) reached strain
    ~0.5 with ~8,000 'slip events' and chi drifted to 0.60.  Now ~4,400
    steps and 1 event, chi 0.368 at the end (scipy-radau at rtol 1e-6:
    0.368, 1 event)."""
    r = triggering.run(dict(pressure=60, loading=[dict(shear_rate=1e-4, until_strain=1.1)],
                            solver=dict(max_steps=100_000), outputs=["events", "summary"]))
    assert r.ok, r.summary["message"]
    assert 1 <= r.summary["n_events"] <= 3      # the slip at strain 0.69 is real


def test_creep_just_above_yield_is_not_taken_for_sliding():
    """Regression (7b10191 to 0fa90f9): frictionless, 9.7 MPa, 4e-4/s,
    rtol 1e-3 (a stress-box case).  After the first relaxation the layer
    creeps ~2e-9 above the yield surface (mu/mu0) T = 1 to strain 0.44,
    chi falling from 0.50 to 0.34; scipy-radau at rtol 1e-10 and 1e-12: no
    event, final mu = 0.3730435, chi = 0.3367702.  The flowing side never
    reaches the surface (there d mu/dt = (G/p) gdot > 0, and d chi/dt = 0,
    on both branches), but at rtol 1e-3 a step's end dips below it now and
    then.  Each dip switched to the jammed branch, whose first step left it
    again at once; with the step restarted small after each switch
    (7b10191) the dips came every ~12 steps, and at 28 switches (more
    than one per 10 steps) the sliding fallback integrated the kinked
    formula as written for the rest of the run: 194,297 accepted and
    121,440 rejected steps, 18,861 'slip events' of ~1e-3 MPa, final chi
    0.303.  Now a switch is made only where the other branch's field
    leads into its side: no switch, ~1,100 steps.  The remaining ~80 events
    at rtol 1e-3 are spurious too (the plastic rate, with a slope of
    ~2e5/s per unit of (mu/mu0) T - 1 there, follows errors of 1e-7 in
    mu, far below the tolerance); at rtol 1e-5 there is none, as in the
    reference."""
    spec = {"pressure": 9.693554282531776, "friction": False,
            "initial": {"mu": 0.4020822310919959, "chi": 0.5},
            "loading": [{"shear_rate": 0.0003924189758484536, "until_strain": 0.4446584533271457}],
            "solver": {"method": "rodas", "rtol": 1e-3}, "outputs": ["events", "summary"]}
    reference = {"mu": 0.3730435213156938, "chi": 0.33677016543430466}   # scipy-radau, rtol 1e-10
    r = triggering.run(spec)
    s = r.summary
    assert r.ok, s["message"]
    sv = s["solver"]
    assert sv["steps_accepted"] + sv["steps_rejected"] < 3_000, sv
    assert sv["branch_switches"] == 0, sv
    assert s["n_events"] <= 150, s["n_events"]
    for k, v in reference.items():
        assert s["final_state"][k] == pytest.approx(v, rel=2e-3), (k, s["final_state"])
    tight = triggering.run(dict(spec, solver={"method": "rodas", "rtol": 1e-5}))
    assert tight.ok and tight.summary["n_events"] == 0, tight.summary["n_events"]


def test_crossing_row_stays_in_its_interval():
    """Regression (found by --long, fixed by ts = min(t + theta h, t1)): a Tukey
    pulse with taper 1e-9 ends a breakpoint interval at t1 = 1.5040177332306859
    s; the last step of that interval is h = t1 - t, a threshold crossing
    is located at theta ~ 1 and written at ts = t + theta h =
    1.5040177332306861, one ulp past t1, with rho evaluated past the
    interval's end (0.09999999999996778, in the taper); the step's own row
    follows at t1.  Time in the trajectory must not decrease (and a
    crossing belongs to its interval: ts = min(t + theta h, t1))."""
    spec = {"pressure": 237.2740029864954, "friction": False,
            "initial": {"mu": 0.7845207838884043, "chi": 0.594059971305383},
            "loading": [{"shear_rate": 0.002605568075372064, "until_strain": 0.004549225616319346},
                        {"shear_rate": 0.0, "duration": 0.001745963062457977},
                        {"shear_rate": 0.002605568075372064, "until_strain": 0.021768257154724347}],
            "vibration": [{"kind": "tukey", "rho": 0.1, "chi_tilde": 0.9477843244723615,
                           "start_time": 1.1461073493281397e-18, "duration": 1.5040177339826948,
                           "taper": 1e-09}],
            "solver": {"method": "rodas", "rtol": 1.229826225655732e-11}}
    t = triggering.run(spec).trajectory.time_s.to_numpy()
    assert np.all(np.diff(t) >= 0), t[np.flatnonzero(np.diff(t) < 0)[0]:][:3]


@pytest.mark.xfail(strict=True,
                   reason="a Tukey taper shorter than the breakpoint resolution at t = 41 s: its "
                          "joints are merged away, the envelope jumps inside a 'smooth' interval")
def test_known_bug_subresolution_taper_late_in_a_run():
    """Found by the box (b13d5db; also 40002a3): 1 MPa, 1e-4/s; a Tukey
    pulse of 14 us at t = 41.4 s with taper 1e-10 (joints 7e-16 s long)
    stops with step_underflow after 133 steps; taper 0 and taper 1e-6 run
    to the end.  build_schedule drops breakpoints closer than 4 eps
    max(1, t) (3.6e-14 s here), so the joints a + half and b - half merge
    into a and b, and the envelope's rise of 0 -> rho now lies inside an
    interval integrated as smooth (df/dt by central differences across
    the jump).  Either keep the joints or treat such a taper as 0.  (Rodas4
    named: ``auto`` runs it on DOP853, which takes no df/dt, and passes.)"""
    base = {"pressure": 1.0, "friction": False, "initial": {"mu": 0.0387, "chi": 0.857},
            "loading": [{"shear_rate": 1e-4, "until_strain": 0.0228}],
            "solver": {"method": "rodas", "rtol": 1.5e-7}, "outputs": ["events", "summary"]}
    pulse = {"kind": "tukey", "rho": 1.056e-4, "chi_tilde": 0.58, "start_time": 41.39843004843541,
             "duration": 1.4e-5}
    window = triggering.run(dict(base, vibration=[dict(pulse, taper=0.0)]))
    r = triggering.run(dict(base, vibration=[dict(pulse, taper=1e-10)]))
    assert window.ok and r.ok, r.summary["message"]
    for k, v in window.summary["final_state"].items():
        assert r.summary["final_state"][k] == pytest.approx(v, rel=1e-5)


@pytest.mark.xfail(strict=True,
                   reason="initial mu ~1e-307: g_mu / g overflows in the Jacobian, every step is "
                          "rejected, step_underflow at t = 0")
@pytest.mark.parametrize("mu", [1e-307, 2.2e-308, 1.1125369292536007e-308])
def test_known_bug_tiny_initial_stress_with_vibration(mu):
    """Found by the box (b13d5db; also 40002a3): 1000 MPa, 1/s, chi = 0.05,
    a window of rho = 0.1 from t = 0; initial mu between ~2e-308 and
    1e-307 stops at t = 0 after 0 accepted steps (step_underflow), while
    mu = 0, 1e-300 and 5e-324 run (14 steps).  stz_core forms
    d ln q / d mu = g_mu / g, ~1/mu: for mu ~1e-307 that is ~1e307, and
    its products overflow to inf in the Jacobian, so every LU fails and
    the step shrinks to nothing (for 5e-324, g underflows to 0 and the
    g != 0 guard skips the division).  The products that use it
    (r q^2/rho d ln q, (chi/chi_hat^2) q dchi_hat/dq d ln q) can be
    written with tau g_mu in place of q g_mu / g, without dividing.
    (Rodas4 named: the Jacobian is its.)"""
    r = triggering.run({"pressure": 1000.0, "initial": {"mu": mu, "chi": 0.05},
                        "loading": [{"shear_rate": 1.0, "until_strain": 1.0}],
                        "solver": {"method": "rodas"},
                        "vibration": [{"kind": "window", "rho": 0.1, "start_time": 0.0, "duration": 4.427e-07}],
                        "outputs": ["events", "summary"]})
    assert r.ok, r.summary["message"]


@pytest.mark.xfail(strict=True,
                   reason="strain is recomputed from the absolute time, whose round-off times a "
                          "fast rate after a long segment exceeds the tolerance")
def test_known_bug_final_strain_after_a_long_segment():
    """1 MPa: 1e-4/s to strain 0.01 (100 s), then 1e5/s to 0.02 (0.1 us).
    A successful run must end at strain 0.02; it reports 0.0199999994
    (relative error 3e-8), in the summary and the trajectory: t_end =
    fl(100 + 1e-7) carries an error of up to ulp(100)/2 = 7e-15 s, times
    1e5/s.  The integration itself covers that rounded duration, and its
    steps (t + h rounded) leave the imposed strain off by the same order,
    so mu + (G/p)(gamma_pl - strain) drifts by ~1e-9 (a segment-relative
    time, or at least snapping strain_at to the segment's until_strain and
    h = (t + h) - t, would fix it)."""
    r = triggering.run(dict(pressure=1, loading=[dict(shear_rate=1e-4, until_strain=0.01),
                                                 dict(shear_rate=1e5, until_strain=0.02)]))
    assert r.ok
    assert r.summary["final_strain"] == pytest.approx(0.02, rel=1e-12)
    assert r.trajectory.strain.iloc[-1] == pytest.approx(0.02, rel=1e-12)
