"""Populations of faults: many faults of one law through one stress history (issue 18)."""
