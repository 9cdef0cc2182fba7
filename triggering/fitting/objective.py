"""Residuals of a fit and the coordinates the optimisers work in.

The model compared with the data is the law's mu plus, with ``detrend:
linear``, a trend in the drive fitted with the rest::

    mu_model(t) = mu_law(t; theta) + slope (x(t) - x(t_0))

and the residuals are sqrt(w) (mu_data - mu_model), w the window weights.
The optimisers see each bounded parameter on [0, 1], logarithmically where
its bounds span more than a decade (``Parameter.log``), and the slope in
units of (range of mu) / (range of the drive), so that every coordinate is
of order one (least squares' ``x_scale`` then needs no tuning).
"""
from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from .forward import Forward, Trial
from .spec import SLOPE, FitSpec


class Objective:
    """Residuals of ``fs`` at parameter values, through ``forward``;
    forward runs are memoised on the law's parameters (the trend's column
    of a finite-difference Jacobian then costs no run)."""

    def __init__(self, fs: FitSpec, forward: Forward | None = None):
        self.fs = fs
        self.forward = forward or Forward(fs)
        self.params = fs.parameters
        self.p = len(self.params)
        self.m = len(self.forward.keys)          # the law's parameters come first
        self.sqrt_w = np.sqrt(fs.weights())
        self.data = fs.record.mu
        self.n = len(self.data)
        span_mu = float(np.ptp(self.data)) or 1.0
        self.penalty = 10.0 * span_mu          # residual of a run that failed
        self._cache: OrderedDict = OrderedDict()
        self.last_failure = ""
        self.failures = 0
        d = self.drive_offset()
        span_x = float(np.ptp(d)) or 1.0
        self.slope_scale = span_mu / span_x

    def drive_offset(self) -> np.ndarray:
        """x(t) - x(t_0) at the data times (the trend's column)."""
        d = self.forward.fixed_drive
        if d is None:                     # the loading is fitted: the drive at the start
            d = self.forward(self.start_values()[:self.m]).drive
        return d - d[0]

    # --- coordinates --------------------------------------------------------

    def start_values(self) -> np.ndarray:
        return np.array([p.start for p in self.params])

    def to_u(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return np.array([x[j] / self.slope_scale if p.key == SLOPE else float(p.to_unit(x[j]))
                         for j, p in enumerate(self.params)])

    def from_u(self, u) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return np.array([u[j] * self.slope_scale if p.key == SLOPE else float(p.from_unit(u[j]))
                         for j, p in enumerate(self.params)])

    def dx_du(self, x) -> np.ndarray:
        return np.array([self.slope_scale if p.key == SLOPE else float(p.dx_du(x[j]))
                         for j, p in enumerate(self.params)])

    def u_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.array([-np.inf if p.key == SLOPE else 0.0 for p in self.params])
        hi = np.array([np.inf if p.key == SLOPE else 1.0 for p in self.params])
        return lo, hi

    # --- the model ----------------------------------------------------------

    def trial(self, x) -> Trial:
        key = tuple(float(v) for v in np.asarray(x)[:self.m])
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        t = self.forward(key)
        self._cache[key] = t
        if len(self._cache) > 16:
            self._cache.popitem(last=False)
        return t

    def model(self, x, trial: Trial | None = None) -> np.ndarray | None:
        """mu of the model (law and trend) at the data times; None if the run failed."""
        trial = trial or self.trial(x)
        if not trial.ok:
            return None
        mu = trial.mu
        if self.fs.detrend == "linear":
            d = trial.drive - trial.drive[0]
            mu = mu + float(np.asarray(x)[self.m]) * d
        return mu

    def residuals(self, x) -> np.ndarray:
        mu = self.model(x)
        if mu is None:
            self.failures += 1
            self.last_failure = self.trial(x).message
            return np.full(self.n, self.penalty) * self.sqrt_w
        return self.sqrt_w * (self.data - mu)

    def residuals_u(self, u) -> np.ndarray:
        return self.residuals(self.from_u(u))

    def jacobian_x(self, x, h: float = 1e-4) -> np.ndarray:
        """d residuals / d x at x: central differences of step h in the
        optimiser's coordinates (one-sided at a bound), the trend's column
        exact."""
        u = self.to_u(x)
        lo, hi = self.u_bounds()
        J = np.empty((self.n, self.p))
        r0 = None
        for j, par in enumerate(self.params):
            if par.key == SLOPE:
                trial = self.trial(x)
                J[:, j] = -self.sqrt_w * (trial.drive - trial.drive[0])
                continue
            up, dn = u.copy(), u.copy()
            up[j] = min(u[j] + h, hi[j])
            dn[j] = max(u[j] - h, lo[j])
            if up[j] == u[j] or dn[j] == u[j]:
                r0 = self.residuals(x) if r0 is None else r0
            ru = self.residuals_u(up) if up[j] != u[j] else r0
            rd = self.residuals_u(dn) if dn[j] != u[j] else r0
            J[:, j] = (ru - rd) / (up[j] - dn[j])
        return J / self.dx_du(x)


def covariance(J: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, float, int]:
    """The parameters' covariance s^2 (J^T J)^-1 (J of the weighted
    residuals r, s^2 = r.r / (n - p)), from the SVD (a direction the data
    do not constrain has an infinite variance, not a wrong finite one);
    returns it, s and the rank."""
    n, p = J.shape
    s2 = float(np.sum(r * r)) / max(n - p, 1)
    # scale the columns first: parameters differ by many decades
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    U, S, Vt = np.linalg.svd(J / scale, full_matrices=False)
    tol = S.max() * max(n, p) * np.finfo(float).eps * 1e3 if S.size else 0.0
    rank = int(np.sum(S > tol))
    inv = np.where(S > tol, 1.0 / np.where(S > tol, S, 1.0) ** 2, np.inf)
    with np.errstate(invalid="ignore"):
        cov = (Vt.T * inv) @ Vt if rank == p else np.full((p, p), np.inf)
    cov = cov / np.outer(scale, scale)
    return s2 * cov, math.sqrt(s2), rank
