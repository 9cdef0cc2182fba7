"""``model: seismicity-rate``: the rate of earthquakes of a population of
nucleating rate-and-state faults under a stress history (Dieterich 1994;
Heimisson & Segall 2018), computed from the same ``stress:`` entries a
single-fault run takes.  spec.py: its schema; integral.py: the integral of
K (numerics); run.py: the run and its result.  The physics:
:mod:`triggering.model.seismicity_rate`."""
