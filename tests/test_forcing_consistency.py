"""Issue 21: the perturbation a run reports is the perturbation it applied.

For every kind of forcing (analytic pulses: Hann, Tukey, Gaussian, and a
train of them; steps and windows; records; tables; shear and normal; rate
and state and STZ) the run's trajectory columns
``shear_stress_perturbation_MPa`` and ``normal_stress_perturbation_MPa``
(and STZ's ``rho``) are read back as functions of time, by the rule the
docs give for each kind: linear between the samples of a record or a table
(zero outside them, its first and last values jumps), the analytic shapes
written here again (and checked against the columns at every row), a
repeated time a jump (the second row after it).  An independent scipy
integration (scipy's LSODA, rtol 1e-11: Radau agrees
with it to 5e-8 s here, at 20-40 times the cost) driven by those functions, from the run's state just before
the perturbation, must put the next slip onset where the run does.

The reference is not the kernel's formulation: rate and state is written
in (tau_el, phi, slip) with tau_el = tau - S(t) the elastic stress and phi =
ln theta + (alpha/b) ln sigma(t), and STZ in (s_el = mu p - S(t), chi,
plastic strain).  In those variables a stress step, a window's edges and a
record's first and last values leave the state continuous and enter only
through S(t) and sigma(t) by value: the jumps are applied by the forcing
functions themselves, not by a jump map.  V comes from the force balance
through scipy's Lambert W; STZ's plastic rate and d chi/dt are the
package's (:func:`triggering.model.stz.stz_core`, tested against Radau in
tests/test_solver.py): what is checked here is the forcing.

Tolerance: onsets within ONSET_TOL = 1e-6 s, 3e-9 of the time of the
onsets compared.  The run (rodas, rtol 1e-10) and the reference (Radau,
rtol 1e-11) agree to 1e-10 - 4e-8 s here where both apply the same forcing
(3e-7 s for the issue's case, 1,900 s of record to integrate: measured,
printed; the record cases run at rtol 1e-11, see there); a forcing that differs by the end value of a record or a table
moves the onset by 1e-3 s and more (the table case checks that its own
reference, driven without the end jumps, misses by more than 100 x the
tolerance; the issue's case: 6.7e-3 s), so the bound is an order of
magnitude or more from either.
"""
from __future__ import annotations

import bisect
import math
import os
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import lambertw

import triggering
from triggering.experiment.load import read_yaml

from conftest import PAPER, ROOT

DATA = ROOT / "data"
KNET = DATA / "BO.AKT013..EW.1996-08-11.knet"
ULN, ULN_XML = DATA / "IU.ULN.00.LH1.2015-07-18.mseed", DATA / "IU.ULN.00.LH1.xml"
STICK_SLIP = ROOT / "experiments" / "rate-and-state" / "rsf-stick-slip.yaml"
ONSET_TOL = 1e-6          # s (module docstring)
METHOD = "LSODA"
ALPHA = 0.2               # Linker-Dieterich, for the normal cases
GAUSS_CUT = 8.0           # a Gaussian is cut 8 sigma from its centre (docs/choices.md)

COLUMNS = {"shear": "shear_stress_perturbation_MPa", "normal": "normal_stress_perturbation_MPa"}


# --- the forcing, read back from the columns --------------------------------

def _envelope(p: dict, t: float) -> float:
    """One analytic pulse of a spec entry at t (unit peak), written from the
    shapes' definitions: Hann sin^2, Tukey with cosine tapers over the
    fraction ``taper`` (half each end), Gaussian cut at 8 sigma."""
    kind = p["kind"]
    if kind == "gaussian":
        z = (t - p["center_time"]) / p["sigma"]
        return math.exp(-0.5 * z * z) if abs(z) <= GAUSS_CUT else 0.0
    a, b = p["start_time"], p["start_time"] + p["duration"]
    x = (t - a) / (b - a)
    if not 0.0 <= x <= 1.0:
        return 0.0
    if kind == "hann":
        return math.sin(math.pi * x) ** 2
    h = 0.5 * p["taper"]
    if x < h:
        return 0.5 * (1 - math.cos(math.pi * x / h))
    if x > 1 - h:
        return 0.5 * (1 - math.cos(math.pi * (1 - x) / h))
    return 1.0


class Forcing:
    """S(t), N(t) (MPa) and rho(t) of a run, as functions that the
    reference integrates (scalar, in plain Python: the reference calls
    them at every evaluation), with the times where they jump."""

    def __init__(self):
        self.parts = {"shear": [], "normal": [], "rho": []}
        self.jumps: list[float] = []

    def at(self, which: str, t: float, right: bool = True) -> float:
        """The sum of the parts at t; at a jump the value after it
        (``right``) or before it."""
        parts = self.parts[which]
        if not parts:
            return 0.0
        return parts[0](t, right) if len(parts) == 1 else sum(f(t, right) for f in parts)

    def value(self, which: str, t, right: bool = True) -> np.ndarray:
        """:meth:`at` at each time of the array ``t``."""
        return np.array([self.at(which, float(x), right) for x in np.atleast_1d(t)])

    def analytic(self, p: dict):
        comp, amp = p["component"], p["amplitude"]
        count, period = p.get("count", 1), p.get("period", 0.0)
        for k in range(count):
            q = dict(p, **({"center_time": p["center_time"] + k * period} if "center_time" in p
                           else {"start_time": p["start_time"] + k * period}))
            if q["kind"] == "step":
                a = q["start_time"]
                self.parts[comp].append(lambda t, r, a=a: amp if (t >= a if r else t > a) else 0.0)
                self.jumps.append(a)
            elif q["kind"] == "window":
                a, b = q["start_time"], q["start_time"] + q["duration"]
                self.parts[comp].append(lambda t, r, a=a, b=b: amp if ((a <= t < b) if r else (a < t <= b))
                                        else 0.0)
                self.jumps += [a, b]
            else:
                self.parts[comp].append(lambda t, r, q=q: amp * _envelope(q, t))

    def sampled(self, which: str, times: np.ndarray, values: np.ndarray):
        """Linear between the samples, zero outside; the first and last
        values are jumps."""
        self.parts[which].append(self._linear(times, values))
        self.jumps += [float(times[0]), float(times[-1])]

    @staticmethod
    def _linear(times, values, tail: bool = True):
        """Linear between the samples, zero before the first; zero after the
        last (``tail``), or not defined there (a record cut by the run's end)."""
        tl, vl = [float(x) for x in times], [float(x) for x in values]
        t0, t1, n = tl[0], tl[-1], len(tl)

        def f(t, right):
            if not tail and t > t1:
                raise AssertionError(f"the forcing is not known after {t1} s")
            if not ((t0 <= t < t1) if right and tail else (t0 < t <= t1) if tail
                    else ((t0 <= t <= t1) if right else (t0 < t <= t1))):
                return 0.0
            i = min(bisect.bisect_right(tl, t) - 1, n - 2)
            return vl[i] + (vl[i + 1] - vl[i]) * ((t - tl[i]) / (tl[i + 1] - tl[i]))
        return f


def _row_values(tr, column: str, times: np.ndarray) -> np.ndarray:
    """The reported column at the sample ``times`` (each a trajectory row):
    the first sample's value after its jump (the second of two rows at one
    time), the last's before it (the first)."""
    ts = tr.time_s.to_numpy()
    i = np.searchsorted(ts, times, side="right") - 1
    i[-1] = np.searchsorted(ts, times[-1], side="left")
    assert np.all(ts[i] == times), "a sample time without its trajectory row"
    return tr[column].to_numpy()[i]


def check_columns(tr, forcing: Forcing, which: str, column: str):
    """The reported column is the forcing at every row: where a time
    repeats, the first row before the jump and the second after."""
    ts = tr.time_s.to_numpy()
    first = np.r_[True, ts[1:] != ts[:-1]]
    second = np.r_[False, ts[1:] == ts[:-1]]
    # a lone row at a jump's time is the end of the interval before it (the
    # state before); the run's start is after any jump at t = 0
    right = second | (ts == ts[0])
    want = np.where(right, forcing.value(which, ts, True), forcing.value(which, ts, False))
    got = tr[column].to_numpy()
    scale = max(1e-12, float(np.max(np.abs(want))))
    err = float(np.max(np.abs(got - want)))
    assert err <= 1e-12 * scale + 1e-15, (column, err)
    assert np.all(first | second)
    return err


# --- rate and state ----------------------------------------------------------

class RateState:
    """The spring-slider of rsf-stick-slip in (tau_el, phi, slip), driven
    by a :class:`Forcing` (module docstring)."""

    horizon = 50.0          # s past the run's onset that the reference may look (a cycle is ~300 s)

    def __init__(self, exp, forcing: Forcing):
        m, s = exp.material, exp.spring
        self.m, self.f = m, forcing
        self.sigma_p, self.K, self.eta = exp.pressure, s.stiffness, s.radiation_damping
        self.vlp = exp.loading[0].rate
        self.ab = m.alpha / m.b

    def unpack(self, t, y):
        """(V, theta, sigma) at t."""
        m = self.m
        sig = self.sigma_p + self.f.at("normal", t)
        tau = y[0] + self.f.at("shear", t)
        theta = math.exp(y[1] - self.ab * math.log(sig))
        # a x + (eta V0/sigma) e^x = tau/sigma - mu0 - b ln(V0 theta/Dc), x = ln(V/V0)
        s = (tau / sig - m.mu0 - m.b * math.log(m.v0 * theta / m.dc)) / m.a
        z = self.eta * m.v0 / (sig * m.a) * math.exp(s)
        # x = s - W(z); W by its Taylor series where z is small (the stick,
        # most evaluations: the first term left out, 8/3 z^4, is below 3e-17 z)
        w = z * (1.0 - z * (1.0 - 1.5 * z)) if z < 1e-5 else lambertw(z).real
        return m.v0 * math.exp(s - w), theta, sig

    def rhs(self, t, y):
        v, theta, _ = self.unpack(t, y)
        dth = 1.0 / theta - v / self.m.dc if self.m.state_law == "aging" \
            else -(v / self.m.dc) * math.log(v * theta / self.m.dc)
        return [self.K * (self.vlp - v), dth, v]

    def state(self, row):
        """(tau_el, phi, slip) from a trajectory row (before any jump there)."""
        t = float(row.time_s)
        sig = self.sigma_p + self.f.at("normal", t, right=False)
        tau = float(row.mu) * sig
        return [tau - self.f.at("shear", t, right=False),
                math.log(float(row.theta_s)) + self.ab * math.log(sig), float(row.slip_m)]

    def speed(self, t, y):
        return self.unpack(t, y)[0]


def reference_onset(model, y0, t0: float, t1: float, threshold: float, after: float = -math.inf) -> float:
    """The first time after t0 (and after ``after``) the slip rate rises
    through ``threshold``: LSODA (rtol 1e-11) between the forcing's jumps,
    with the rate checked just after each jump (a jump may cross the
    threshold by itself)."""
    cuts = sorted({t for t in model.f.jumps if t0 < t < t1})
    y, a = np.array(y0, dtype=float), t0
    if model.speed(t0, y) >= threshold and t0 > after:
        return t0

    def ev(t, y):
        return model.speed(t, y) - threshold
    ev.direction = 1.0
    for b in [*cuts, t1]:
        sol = solve_ivp(model.rhs, (a, b), y, method=METHOD, rtol=1e-11, atol=[1e-13, 1e-11, 1e-15],
                        events=[ev])
        assert sol.success, sol.message
        late = sol.t_events[0][sol.t_events[0] > after]
        if late.size:
            return float(late[0])
        y, a = sol.y[:, -1], b
        if model.speed(a, y) >= threshold and a > after:      # the jump at b crossed it
            return a
    raise AssertionError(f"no onset between {t0} and {t1} s")


def _rs_spec(stress, until: float, alpha: float = 0.0, rtol: float = 1e-10) -> dict:
    d = read_yaml(STICK_SLIP.read_text())[0]
    d["material"] = dict(d["material"], alpha=alpha)
    d["loading"] = [{"velocity": "1 um/s", "until_time": until}]
    d["solver"] = {"method": "rodas", "rtol": rtol}
    d["outputs"] = ["trajectory", "events", "summary"]
    d["stress"] = stress
    return d


def _table(tmp_path, name, times, values) -> str:
    path = tmp_path / name
    path.write_text("time_s,stress_MPa\n" + "".join(f"{t!r},{v!r}\n" for t, v in zip(times, values)))
    return str(path)


# the slips of rsf-stick-slip: 9.6, 319.3, 629.0 s; perturbations from
# 300 s (phase 0.94 of the cycle), the reference from 299 s
T_P = 300.0
TABLE_T = [300.0, 302.0, 305.5, 309.0]
TABLE_S = [0.02, 0.05, -0.01, 0.03]        # MPa: a jump up at the start, down at the end
RS_CASES = {
    "shear step": (dict(kind="step", component="shear", amplitude=0.02, start_time=T_P), 0.0),
    "normal step": (dict(kind="step", component="normal", amplitude=-0.1, start_time=T_P), ALPHA),
    "shear window": (dict(kind="window", component="shear", amplitude=0.03, start_time=T_P,
                          duration=6.0), 0.0),
    "normal window": (dict(kind="window", component="normal", amplitude=0.2, start_time=T_P,
                           duration=6.0), ALPHA),
    "shear hann": (dict(kind="hann", component="shear", amplitude=0.05, start_time=T_P, duration=8.0), 0.0),
    "normal tukey": (dict(kind="tukey", component="normal", amplitude=-0.3, start_time=T_P, duration=8.0,
                          taper=0.5), ALPHA),
    "shear gaussian train": (dict(kind="gaussian", component="shear", amplitude=0.03, sigma=0.25,
                                  center_time=T_P + 2.0, count=3, period=5.0), 0.0),
    "normal gaussian": (dict(kind="gaussian", component="normal", amplitude=-0.3, sigma=1.0,
                             center_time=T_P + 8.0), ALPHA),
    "shear table": ("table", 0.0),
    "normal table": ("table", ALPHA),
}


def _rs_case(name, tmp_path):
    entry, alpha = RS_CASES[name]
    comp = name.split()[0]
    if entry == "table":
        scale = 1.0 if comp == "shear" else -4.0
        entry = dict(kind="table", component=comp,
                     file=_table(tmp_path, f"{comp}.csv", TABLE_T, [scale * s for s in TABLE_S]))
    return entry, alpha


def _compare(model, tr, events, t_from: float, threshold: float, label: str) -> tuple[float, float]:
    """The run's first onset after ``t_from`` against the reference's from
    the trajectory row at (or just before) ``t_from``."""
    ts = tr.time_s.to_numpy()
    k = int(np.searchsorted(ts, t_from, side="left"))
    k = k if k < len(ts) and ts[k] == t_from else k - 1       # the first row at t_from: before a jump
    row = tr.iloc[k]
    on = events.onset_time_s.to_numpy()
    ours = float(on[on >= row.time_s][0])
    # not past the next slip (STZ: ms; a missed onset fails at once, not after 50 s of cycles)
    theirs = reference_onset(model, model.state(row), float(row.time_s), ours + model.horizon, threshold)
    print(f"{label}: onset {ours:.12g} s, reference {theirs:.12g} s, difference {ours - theirs:+.2e} s")
    return ours, theirs


@pytest.mark.parametrize("name", list(RS_CASES))
def test_rate_and_state_applies_what_it_reports(name, tmp_path):
    entry, alpha = _rs_case(name, tmp_path)
    r = triggering.run(_rs_spec([entry], 400.0, alpha))
    assert r.ok
    tr, f = r.trajectory, Forcing()
    comp = entry["component"]
    if entry["kind"] == "table":
        f.sampled(comp, np.array(TABLE_T), _row_values(tr, COLUMNS[comp], np.array(TABLE_T)))
        # what was read is what the file holds
        assert np.allclose(f.value(comp, np.array(TABLE_T[:-1])), np.loadtxt(entry["file"], delimiter=",",
                                                                            skiprows=1)[:-1, 1], rtol=0,
                           atol=1e-15)
    else:
        f.analytic(entry)
    check_columns(tr, f, comp, COLUMNS[comp])
    model = RateState(r.experiment, f)
    ours, theirs = _compare(model, tr, r.events, T_P - 1.0, 100 * model.vlp, name)
    assert abs(ours - theirs) < ONSET_TOL
    if name == "shear table":
        # the test can fail: driven by what the kernel applied before issue 21
        # (the rate only: S - S(first) in the table, S(last) - S(first) after it)
        # the reference misses the run's onset by far more than the tolerance
        old = Forcing()
        tt = np.array(TABLE_T)
        vv = np.r_[f.value("shear", tt[:-1]), f.value("shear", tt[-1:], False)]
        old.parts["shear"].append(lambda t, right: float(np.interp(t, tt, vv - vv[0], left=0.0,
                                                                   right=vv[-1] - vv[0])))
        old.jumps = list(tt[[0, -1]])
        model_old = RateState(r.experiment, old)
        k = int(np.searchsorted(tr.time_s.to_numpy(), T_P - 1.0)) - 1
        wrong = reference_onset(model_old, model_old.state(tr.iloc[k]), float(tr.time_s.iloc[k]), ours + 50,
                                100 * model.vlp)
        print(f"without the end jumps: onset {wrong:.9f} s, {ours - wrong:+.3g} s from the run's")
        assert abs(ours - wrong) > 100 * ONSET_TOL


def _record_times(start: float, time_scale: float, n: int, fs: float) -> np.ndarray:
    """The model times of a record's samples, as the schedule places them."""
    return start + time_scale * (np.arange(n) / fs)


# K-NET AKT013 unfiltered: its processed velocity ends at 4.3 % of its peak,
# at both ends; stretched 5.25 times (310 s), from phase 0.94 of the cycle
# to phase 0.9 of the next; the reference from before it starts, and from
# 5 s before it ends (the run's state there)
KNET_SCALE, KNET_N, KNET_FS = 5.25, 5900, 100.0


@pytest.mark.parametrize("component, peak, alpha", [("shear", 0.1, 0.0), ("normal", -0.4, ALPHA)])
def test_rate_and_state_applies_a_record_as_reported(component, peak, alpha):
    entry = dict(kind="waveform", component=component, file=str(KNET), amplitude_peak=peak,
                 time_scale=KNET_SCALE, start_time=T_P)
    # rtol 1e-11: the reference from the end starts from the run's state 300 s
    # into the record, 20 s before a slip that amplifies its error (at 1e-10:
    # 1.7e-6 s off, the run's onset itself the same to 2e-12 s)
    r = triggering.run(_rs_spec([entry], 700.0, alpha, rtol=1e-11))
    assert r.ok
    tr, f = r.trajectory, Forcing()
    times = _record_times(T_P, KNET_SCALE, KNET_N, KNET_FS)
    values = _row_values(tr, COLUMNS[component], times)
    assert abs(values[0]) > 0.04 * abs(peak) and abs(values[-1]) > 0.04 * abs(peak)
    f.sampled(component, times, values)
    check_columns(tr, f, component, COLUMNS[component])
    model = RateState(r.experiment, f)
    for t_from, what in ((T_P - 1.0, "start"), (times[-1] - 5.0, "end")):
        ours, theirs = _compare(model, tr, r.events, t_from, 100 * model.vlp,
                                f"{component} record, its {what}")
        assert abs(ours - theirs) < ONSET_TOL


# --- STZ ---------------------------------------------------------------------

class Stz:
    """The sheared layer of Fig. 3 in (s_el, chi, plastic strain), s_el =
    mu p - S(t), p = p_P + N(t), driven by a :class:`Forcing`; the plastic
    rate and d chi/dt from :func:`triggering.model.stz.stz_core` at the
    forcing's mu, rho and p (module docstring)."""

    horizon = 2e-3          # s (a cycle is 5 ms)

    def __init__(self, exp, forcing: Forcing):
        from triggering.model import stz
        from triggering.model.parameters import pack
        self.core, self.f = stz.stz_core, forcing
        self.p, self.G = exp.pressure, exp.material.shear_modulus
        self.P = pack(exp.material, exp.pressure)
        self.gdot = exp.loading[0].rate
        self.inv_ct = 1.0 / exp.vibration[0].chi_tilde if exp.vibration else 0.0
        self.ws, self.out, self.J = stz.new_workspace(), np.empty(3), np.empty((3, 3))

    def _core(self, t, y):
        p = self.p + self.f.at("normal", t)
        rho = self.f.at("rho", t)
        mu = (y[0] + self.f.at("shear", t)) / p
        self.core(np.array([mu, y[1], y[2]]), self.P, self.gdot, rho, rho * self.inv_ct, self.ws, self.out,
                  self.J, False, self.p / p, 0.0, 0.0)
        return self.out[1], self.out[2]

    def rhs(self, t, y):
        chidot, g = self._core(t, y)
        return [self.G * (self.gdot - g), chidot, g]

    def state(self, row):
        t = float(row.time_s)
        return [float(row.shear_stress_MPa) - self.f.at("shear", t, right=False), float(row.chi),
                float(row.plastic_strain)]

    def speed(self, t, y):
        return self._core(t, y)[1]


# Fig. 3's frictional sand at 60 MPa, 100/s: slips at 12.22, 17.27, 22.32 ms;
# perturbations from 16.5 ms (phase 0.85), the reference from 16.4 ms
STZ_T = 0.0165
STZ_TABLE_T = [STZ_T, STZ_T + 1e-4, STZ_T + 2e-4, STZ_T + 3.5e-4]
STZ_CASES = {
    "shear window": dict(kind="window", component="shear", amplitude=1.0, start_time=STZ_T, duration=2e-4),
    "normal gaussian": dict(kind="gaussian", component="normal", amplitude=-3.0, sigma=2e-5,
                            center_time=STZ_T + 2e-4),
    "shear hann train": dict(kind="hann", component="shear", amplitude=1.5, start_time=STZ_T, duration=1e-4,
                             count=2, period=1.5e-4),
    "shear table": "table",
    "normal table": "table",
    "rho record": dict(kind="waveform", file=str(KNET), rho_peak=5e-4, time_scale=1e-5, start_time=STZ_T),
    "shear record": dict(kind="waveform", component="shear", file=str(KNET), amplitude_peak=2.0,
                         time_scale=1e-5, start_time=STZ_T),
}
STZ_TOL = 2e-10     # s, 1e-8 of the onsets' times: measured up to 6e-11 (printed), 4 ms from the end of a record


@pytest.mark.parametrize("name", list(STZ_CASES))
def test_stz_applies_what_it_reports(name, tmp_path):
    entry = STZ_CASES[name]
    comp = name.split()[0]
    if entry == "table":
        entry = dict(kind="table", component=comp,
                     file=_table(tmp_path, f"{comp}.csv", STZ_TABLE_T,
                                 [(20.0 if comp == "shear" else -60.0) * s for s in TABLE_S]))
    d = read_yaml((PAPER / "fig3-frictional-60MPa.yaml").read_text())[0]
    d["loading"] = [{"shear_rate": 100, "until_strain": 2.5}]
    d["solver"] = {"method": "rodas", "rtol": 1e-10}
    d["vibration" if comp == "rho" else "stress"] = [entry]
    r = triggering.run(d)
    assert r.ok
    tr, f = r.trajectory, Forcing()
    column = "rho" if comp == "rho" else COLUMNS[comp]
    if entry["kind"] == "table":
        times = np.array(STZ_TABLE_T)
    elif entry["kind"] == "waveform":
        times = _record_times(STZ_T, 1e-5, KNET_N, KNET_FS)
    if entry["kind"] in ("table", "waveform"):
        f.sampled(comp, times, _row_values(tr, column, times))
        assert f.at(comp, times[0]) != 0 and f.at(comp, times[-1], right=False) != 0
    else:
        f.analytic(entry)
    check_columns(tr, f, comp, column)
    model = Stz(r.experiment, f)
    starts = [(STZ_T - 1e-4, name)]
    if entry["kind"] == "waveform":       # its end comes after the slip it sets off: the next one
        starts.append((times[-1] - 2e-5, f"{name}, its end"))
    for t_from, label in starts:
        ours, theirs = _compare(model, tr, r.events, t_from, r.experiment.events.on * model.gdot, label)
        assert abs(ours - theirs) < STZ_TOL


# --- the case of the issue -----------------------------------------------------

def test_the_issue_case_uln_record_late_in_a_cycle():
    """IU.ULN LH1, response removed, 0.01-0.1 Hz, amplitude_peak 0.1 MPa, on
    rsf-stick-slip from t = 150 s (real time: its surface waves peak at
    2,120 s, phase 0.81 of the cycle from 1,873.8 s).  Its processed
    velocity starts at 4.3e-4 of its peak (4.3e-5 MPa here) and ends at
    2e-5.  The first slip after the peak against the reference driven by
    the reported column over the 1,970 s from the record's start: measured
    2177.299370655 s against 2177.299370329 s (3.3e-7 s); before issue 21
    (the record's first value reported but not applied) 2177.306105672 s
    against 2177.299370372 s, 6.7e-3 s.  The issue asks for 1e-3 s."""
    t0 = 150.0
    entry = dict(kind="waveform", component="shear", file=str(ULN), response=str(ULN_XML),
                 bandpass=[0.01, 0.1], amplitude_peak="0.1 MPa", start_time=t0)
    r = triggering.run(_rs_spec([entry], 2600.0))
    assert r.ok
    tr, f = r.trajectory, Forcing()
    times = _record_times(t0, 1.0, 10800, 1.0)
    times = times[times <= 2600.0]
    values = _row_values(tr, COLUMNS["shear"], times)
    assert values[0] == pytest.approx(4.26683e-5, rel=1e-5)       # the jump at the record's start
    f.parts["shear"].append(Forcing._linear(times, values, tail=False))
    f.jumps.append(t0)
    check_columns(tr, f, "shear", COLUMNS["shear"])
    model = RateState(r.experiment, f)
    s = tr.shear_stress_perturbation_MPa.to_numpy()
    t_peak = float(tr.time_s.to_numpy()[np.argmax(np.abs(s))])
    assert t_peak == 2120.0
    ts = tr.time_s.to_numpy()
    k = int(np.flatnonzero(ts == t0)[0])             # the row before the jump
    on = r.events.onset_time_s.to_numpy()
    ours = float(on[on > t_peak][0])
    y, a = model.state(tr.iloc[k]), t0
    theirs = reference_onset(model, y, a, ours + 50.0, 100 * model.vlp, after=t_peak)
    print(f"ULN, 0.1 MPa: first slip after the surface waves' peak ({t_peak:g} s) {ours:.9f} s, "
          f"reference {theirs:.9f} s, difference {ours - theirs:+.2e} s")
    assert abs(ours - theirs) < ONSET_TOL


# --- kind: table, at the edge ------------------------------------------------

def _spec_with_table(tmp_path, model: str, csv: str) -> Path:
    """A spec in its own folder with ``file: coulomb.csv`` beside it."""
    import yaml
    folder = tmp_path / model
    folder.mkdir()
    (folder / "coulomb.csv").write_text(csv)
    if model == "stz":
        d = read_yaml((PAPER / "fig3-frictional-60MPa.yaml").read_text())[0]
        d["loading"] = [{"shear_rate": 100, "until_strain": 0.5}]
    else:
        d = _rs_spec([], 50.0)
    d["stress"] = [{"kind": "table", "component": "shear", "file": "coulomb.csv"}]
    d["outputs"] = ["trajectory", "events", "summary"]
    path = folder / "spec.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


@pytest.mark.parametrize("model", ["rate-and-state", "stz"])
def test_a_table_beside_the_spec_is_read_by_both_laws(model, tmp_path, monkeypatch):
    """``file:`` relative to the spec's folder, whatever the working
    directory; the reported column is the table, linear between its rows."""
    t = [0.001, 0.002, 0.004] if model == "stz" else [10.0, 20.0, 40.0]
    path = _spec_with_table(tmp_path, model, "time_s,stress_MPa,comment\n"
                            + "".join(f"{a},{b},x\n" for a, b in zip(t, [0.0, 0.05, 0.02])))
    monkeypatch.chdir(tmp_path)
    r = triggering.run(path)
    assert r.ok
    tr = r.trajectory
    mid = 0.5 * (t[1] + t[2])
    got = np.interp(mid, tr.time_s, tr.shear_stress_perturbation_MPa)
    assert got == pytest.approx(0.035, rel=1e-12)
    assert tr.shear_stress_perturbation_MPa.iloc[-1] == 0.0       # zero after its last row


BAD_TABLES = [
    ("no stress column", "time_s,stress\n0,0\n10,1\n", "no column stress_MPa"),
    ("no columns at all", "", "could not read"),
    ("unsorted times", "time_s,stress_MPa\n0,0\n20,1\n10,0\n", "row 3 goes back to 10"),
    ("repeated time", "time_s,stress_MPa\n0,0\n10,1\n10,2\n", "row 3 repeats 10"),
    ("a NaN", "time_s,stress_MPa\n0,0\n10,nan\n", "finite numbers in column stress_MPa, row 2"),
    ("an infinite time", "time_s,stress_MPa\n0,0\ninf,1\n", "finite numbers in column time_s, row 2"),
    ("text", "time_s,stress_MPa\n0,0\n10,high\n", "row 2 holds 'high'"),
    ("one row", "time_s,stress_MPa\n0,0\n", "at least 2 rows"),
]


def test_a_table_that_would_unclamp_the_fault_names_its_file(tmp_path, capsys):
    """A normal-stress table reaching -sigma: refused before running, with
    the table's key (rate and state at 10 MPa, STZ at 60)."""
    from triggering.cli import main
    for model, low in (("rate-and-state", -10.0), ("stz", -60.0)):
        path = _spec_with_table(tmp_path, model, f"time_s,stress_MPa\n0,0\n1e-3,{low}\n")
        path.write_text(path.read_text().replace("component: shear", "component: normal"))
        assert main(["validate", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and ": stress[0].file: " in err[0] and "could fall to" in err[0], err


@pytest.mark.parametrize("case, csv, words", BAD_TABLES, ids=[b[0] for b in BAD_TABLES])
def test_a_bad_table_is_one_line_naming_the_file_and_the_key(case, csv, words, tmp_path, capsys):
    from triggering.cli import main
    for model in ("rate-and-state", "stz"):
        path = _spec_with_table(tmp_path, model, csv)
        assert main(["validate", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: "), err
        assert ": stress[0].file: " in err[0] and "coulomb.csv" in err[0] and words in err[0], err


# --- what the ensemble table calls the peaks ----------------------------------

def test_ensemble_peaks_are_those_of_the_samples_applied():
    """A record cut by the loading's end: its PGV, peak stress and peak rho
    are those of the samples inside the run (the ones it applies, the ends
    being jumps), not of the whole record.  IU.ULN (1 Hz, 0.01-0.1 Hz) at
    t = 0 on a 1,500 s run: its surface waves, the peak at 1,970 s, are
    after the end."""
    from triggering.experiment.load import from_dict
    from triggering.experiment.schedule import build_timeline
    from triggering.experiment.stress import read_velocity_record, record_stress
    from triggering.sweeps.ensemble import forcing

    src = dict(file=str(ULN), response=str(ULN_XML), bandpass=[0.01, 0.1], start_time=0.0)
    d = _rs_spec([dict(kind="waveform", component="shear", amplitude_peak=0.1, **src)], 1500.0)
    exp = from_dict(d)
    tl = build_timeline(exp)
    f = forcing(exp, tl)
    pgv, stress, rho = f.applied_peaks(0.0, tl.t_end)
    v = read_velocity_record(str(ULN), None, str(ULN_XML), (0.01, 0.1), None).velocity
    t, s = record_stress(exp.stress[0], 0.0)
    inside = t <= 1500.0
    assert pgv == np.max(np.abs(v[inside])) and stress == np.max(np.abs(s[inside])) and math.isnan(rho)
    # the whole record's peak, 0.1 MPa, is not applied
    assert f.peak_stress_MPa == pytest.approx(0.1, rel=1e-12) and stress < 0.5 * f.peak_stress_MPa
    # the run reports the same peak
    r = triggering.run(d)
    assert float(np.max(np.abs(r.trajectory.shear_stress_perturbation_MPa))) == pytest.approx(stress, rel=1e-12)
    # placed earlier, its peak is inside; earlier still, before the run's start
    assert f.applied_peaks(-1000.0, tl.t_end)[1] == pytest.approx(0.1, rel=1e-12)
    assert f.applied_peaks(-2100.0, tl.t_end)[1] < 0.1


def test_a_table_rewritten_in_the_same_process_is_read_anew(tmp_path):
    """The memo of a table is keyed on its time stamp and size, not its
    path alone: a notebook that rewrites the file between runs gets the
    new history."""
    from triggering.experiment.stress import read_stress_table

    f = tmp_path / "coulomb.csv"
    f.write_text("time_s,stress_MPa\n0,0\n10,1\n")
    assert read_stress_table(str(f))[1][-1] == 1.0
    f.write_text("time_s,stress_MPa\n0,0\n10,2.5\n")
    os.utime(f, ns=(1, 1))               # a new stamp even where the clock is coarse
    assert read_stress_table(str(f))[1][-1] == 2.5
