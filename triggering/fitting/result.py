"""The outcome of a fit, and writing it: ``fit.csv`` (the parameters),
``fit.json`` (everything else: rms, n, correlations, starts, chain
diagnostics, the forward model's cost), ``best_fit.parquet`` (the record
beside the model), ``fit.png`` (data, model, residuals) and, for MCMC,
``samples.parquet`` and ``corner.png``; staged and committed whole by
:func:`triggering.outdir.publish`."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

FIT_SLOT = "fit"


@dataclass
class FitResult:
    """``parameters``: a DataFrame indexed by the parameter key (canonical
    units, column ``unit``): ``value``, ``std_error`` (least squares, from
    the Jacobian at the optimum) or ``median``, ``std``, ``ci_low``,
    ``ci_high`` (MCMC; ``value`` is then the sample of highest posterior
    density, the model drawn).  ``best``: the record beside the model.
    ``correlation``: of the parameters (least squares: from the
    covariance; MCMC: of the samples)."""
    name: str
    method: str
    model: str
    parameters: "pd.DataFrame"
    correlation: "pd.DataFrame"
    best: "pd.DataFrame"
    rms: float
    n: int
    summary: dict
    samples: "pd.DataFrame | None" = None
    warnings: list[str] = field(default_factory=list)

    def output_names(self) -> list[str]:
        names = ["fit.csv", "fit.json", "best_fit.parquet", "fit.png"]
        return names + (["samples.parquet", "corner.png"] if self.samples is not None else [])

    def write(self, outdir: str | Path, dpi: int = 150) -> list[Path]:
        from ..outdir import publish
        with publish(outdir, FIT_SLOT) as st:
            self.parameters.to_csv(st.file("fit.csv"), index_label="key")
            st.file("fit.json").write_text(json.dumps(_jsonable(self.summary), indent=2) + "\n")
            self.best.to_parquet(st.file("best_fit.parquet"), index=False)
            plot_fit(self, st.file("fit.png"), dpi)
            if self.samples is not None:
                self.samples.to_parquet(st.file("samples.parquet"), index=False)
                plot_corner(self, st.file("corner.png"), dpi)
        return [st.final_path(n) for n in st.names]

    def __repr__(self) -> str:
        return f"<FitResult {self.name!r}: {self.method}, {self.n} rows, rms {self.rms:.4g}>"


def _jsonable(v):
    """NaN and infinity as null (JSON has neither)."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    return v


def plot_fit(res: FitResult, path, dpi: int = 150) -> None:
    # a Figure of its own, not pyplot's: no backend is switched, nothing is left open
    from matplotlib.figure import Figure

    b = res.best
    fig = Figure(figsize=(8, 6))
    ax, ax_r = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    ax.plot(b.time_s, b.mu, ".", ms=1.5, color="0.55", label="data", rasterized=True)
    ax.plot(b.time_s, b.mu_model, "-", lw=1.2, color="C3",
            label=f"{res.model} ({res.summary.get('state_law') or ''})".replace(" ()", ""))
    ax.set_ylabel("friction mu")
    ax.legend(loc="best", frameon=False)
    ax.set_title(f"{res.name}: {res.method}, rms {res.rms:.3g} ({res.n} rows)")
    ax_r.plot(b.time_s, b.residual, ".", ms=1.5, color="0.3", rasterized=True)
    ax_r.axhline(0.0, color="C3", lw=0.8)
    ax_r.set_ylabel("data - model")
    ax_r.set_xlabel("time (s, from the record's offset)")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)


def plot_corner(res: FitResult, path, dpi: int = 150) -> None:
    import corner
    from matplotlib.figure import Figure

    cols = [c for c in res.samples.columns if c not in ("walker", "step", "log_prob")]
    data = res.samples[cols].to_numpy()
    k = len(cols)
    fig = Figure(figsize=(1.6 * k + 1, 1.6 * k + 1))
    corner.corner(data, fig=fig, labels=cols, quantiles=[0.16, 0.5, 0.84], show_titles=True,
                  title_fmt=".3g", label_kwargs={"fontsize": 8}, title_kwargs={"fontsize": 7})
    fig.savefig(path, dpi=dpi)
