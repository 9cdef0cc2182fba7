"""Tables built from a run: slip-event catalogs and trajectories."""
