"""How much a spec may expand to, checked while it is read and before
anything is allocated for it.

A few hundred bytes of YAML can ask for gigabytes: aliases that nest
(``a: &a [*b, *b, ...]``), a train of ``count: 1000000000`` pulses, a sweep
axis of ``n: 100000000`` values.  Each cap below is far above what an
experiment of the paper needs and far below what exhausts a laptop; a spec
beyond one is refused with the key, the cap and how to raise it.  The caps
come from the caller, never from the spec itself (a spec that could raise
its own caps would not be bounded): ``--limit NAME=N`` on the command line,
``limits=Limits(NAME=N)`` from Python.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

__all__ = ["Limits", "DEFAULT", "parse_limits"]


@dataclass(frozen=True)
class Limits:
    spec_bytes: int = 5_000_000        # size of a spec file
    yaml_nodes: int = 100_000          # values in a spec, aliases expanded
    yaml_depth: int = 64               # nesting of mappings and lists
    pulses: int = 5_000                # pulses of all trains of a run
    overlapping_pulses: int = 8        # analytic pulses (hann, tukey, gaussian) at one moment
    breakpoints: int = 200_000         # of the integrator: segment ends, pulse joints, record samples, chunks
    sweep_points: int = 20_000         # points of a sweep
    clock_points: int = 2_000          # perturbed runs of a clock advance (phases x rhos)
    population: int = 1_000_000        # faults of a population

    def exceeded(self, name: str, what: str, got) -> str:
        """The message for ``got`` beyond cap ``name``."""
        cap = getattr(self, name)
        return (f"expected at most {cap:,} {what}, got {got:,} (the cap limits.{name}; raise it with "
                f"--limit {name}=N on the command line, or limits=Limits({name}=N) from Python)")


DEFAULT = Limits()


def parse_limits(items: list[str] | None) -> Limits:
    """``["pulses=1e5", ...]`` (the ``--limit`` options) as Limits; ValueError
    naming the bad item."""
    names = [f.name for f in dataclasses.fields(Limits)]
    changes = {}
    for item in items or ():
        name, _, value = item.partition("=")
        name = name.strip().replace("-", "_")
        if name not in names:
            raise ValueError(f"--limit {item}: expected NAME=N with NAME one of {', '.join(names)}")
        try:
            n = float(value)
        except ValueError:
            n = float("nan")
        if not (n >= 1 and n.is_integer() and n <= 2 ** 62):
            raise ValueError(f"--limit {item}: expected a whole number >= 1 after '=', got {value!r}")
        changes[name] = int(n)
    return dataclasses.replace(DEFAULT, **changes)
