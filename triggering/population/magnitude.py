"""Magnitudes of a population's events (``population.patch_radius``).

Each fault is a circular patch of radius r (drawn once per fault, seeded
apart from the faults' parameters, so adding a radius changes no fault);
an event's seismic moment is that of a circular crack of stress drop
dtau over the patch, and its magnitude the moment magnitude.

The stress drop is the catalog's ``stress_drop_MPa``: the shear stress at
the event's onset (its peak before the slip) minus the lowest stress after
it, positive when the stress drops.  A fault with magnitudes ends at the
stress minimum after its last kept event (:func:`stop_rule`), so "after
it" ends there, where a single run's catalog reads on to the next onset:
the same number wherever the stress rises from that minimum to the next
onset (constant-rate loading, stress steps up), smaller where a stress
history lowers the stress later (a pulse's falling side after the slip
has stopped, which is the pulse's, not the event's).  An event without one
(cut at its onset, or still slipping at the end of the run) or with
dtau <= 0 has no moment (NaN).

Physics in :func:`seismic_moment` and :func:`moment_magnitude`; the
catalog's columns in :func:`with_magnitudes`, applied to the merged
catalog.
"""
from __future__ import annotations

import numpy as np

MOMENT_COLUMNS = ("patch_radius_m", "seismic_moment_N_m", "magnitude")


def seismic_moment(stress_drop_pa, radius_m):
    """M0 = (16/7) dtau r^3 (N m) of a circular crack of radius r and
    uniform stress drop dtau (Pa): Eshelby (1957, Proc. R. Soc. A 241,
    376), as Kanamori & Anderson (1975, BSSA 65, 1073, eq. 2) use it.
    NaN where dtau <= 0 or is unknown."""
    dtau = np.asarray(stress_drop_pa, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.where(dtau > 0, 16.0 / 7.0 * dtau * np.asarray(radius_m, dtype=float) ** 3, np.nan)


def moment_magnitude(m0_n_m):
    """Mw = (2/3)(log10 M0 - 9.1), M0 in N m (Hanks & Kanamori 1979, JGR
    84, 2348, in SI units as in IASPEI's standard)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return (2.0 / 3.0) * (np.log10(np.asarray(m0_n_m, dtype=float)) - 9.1)


def patch_radii(pop) -> np.ndarray | None:
    """Each fault's patch radius (m), seeded by ``pop.seed`` on a stream
    of its own; None without ``patch_radius``."""
    from .spec import Distribution
    r = pop.patch_radius
    if r is None:
        return None
    if not isinstance(r, Distribution):
        return np.full(pop.size, float(r))
    return r.draw(np.random.default_rng([pop.seed, 1]), pop.size)


def stop_rule(pop) -> tuple[int, int]:
    """The fault's stop as (onsets, rows awaited after the last), the
    carry's ``K_N_STOP`` and ``K_STOP_WAIT``: ``events_per_slider``
    onsets; with magnitudes, then that event's end and the stress minimum
    after it (2 rows), where its stress drop is complete: the stress falls
    until the slip rate is back at the drive rate (ROW_EXT_DOWN), after the
    event's end at ``events.off`` times it.  A fault that meets no such
    minimum (no stress extrema are located where the loading rate varies)
    runs on to its next onset, as :func:`first_events` then trims."""
    return pop.events_per_slider, 2 if pop.patch_radius is not None else 0


def first_events(columns: dict, n_events, n_keep: int) -> tuple[dict, np.ndarray]:
    """The catalog columns (fault by fault, each fault's events in order)
    with each fault's first ``n_keep`` events, and the counts kept."""
    if not columns:
        return columns, n_events
    slider = columns["slider"]
    # the rank of each event within its fault: the columns are grouped by fault, in order
    start = np.r_[0, np.flatnonzero(np.diff(slider)) + 1]
    rank = np.arange(len(slider)) - np.repeat(start, np.diff(np.r_[start, len(slider)]))
    keep = rank < n_keep
    return {c: v[keep] for c, v in columns.items()}, np.minimum(n_events, n_keep)


def with_magnitudes(events, radii):
    """The merged catalog ``events`` (a DataFrame with ``slider`` and
    ``stress_drop_MPa``) with ``patch_radius_m``, ``seismic_moment_N_m``
    and ``magnitude`` (Mw) columns."""
    r = radii[events["slider"].to_numpy()] if len(events) else np.zeros(0)
    m0 = seismic_moment(events["stress_drop_MPa"].to_numpy(dtype=float) * 1e6, r) if len(events) \
        else np.zeros(0)
    return events.assign(patch_radius_m=r, seismic_moment_N_m=m0, magnitude=moment_magnitude(m0))
