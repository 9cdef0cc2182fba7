"""What each law calls its quantities, for the readers of result folders
(``triggering report``) that must not load the compiled model: plain data,
no numba.  :mod:`.laws` builds each :class:`.base.Law` from it."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Names:
    drive: str                 # the drive's column: "strain", "load_point_displacement_m"
    drive_rate: str            # what the loading imposes, with its unit
    peak_rate_column: str      # the catalog's peak slip rate
    report_drive: tuple        # (axis label, scale factor) of the drive in figures
    report_lower: tuple        # (column, axis label, log scale) drawn under the stress


NAMES = {
    "stz": Names("strain", "shear rate (1/s)", "peak_plastic_strain_rate",
                 (r"Shear strain $\gamma$", 1.0), ("chi", r"Compactivity $\chi$", False)),
    "rate-and-state": Names("load_point_displacement_m", "load-point velocity (m/s)",
                            "peak_slip_velocity_m_s", (r"Load-point displacement (mm)", 1e3),
                            ("theta_s", r"State $\theta$ (s)", True)),
}
