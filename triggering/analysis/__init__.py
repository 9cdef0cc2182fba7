"""Tables built from a run: slip-event catalogs and trajectories; and
statistics of any earthquake catalog (:mod:`.catalog`: rate change,
Omori-Utsu fit, b-value, binned rates)."""

_CATALOG = ("read_catalog", "rate_change", "omori_fit", "b_value", "rate_table", "garwood_interval")


def __getattr__(name):
    # Lazy: scipy loads with the first catalog statistic, not with the package
    if name in _CATALOG:
        from . import catalog
        return getattr(catalog, name)
    raise AttributeError(f"module 'triggering.analysis' has no attribute {name!r}")
