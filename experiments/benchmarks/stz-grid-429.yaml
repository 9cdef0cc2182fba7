# The held-out STZ grid of the benchmarks (issue 17: "the held-out 429-point
# STZ grid >= 100x LSODA"): the Fig. 8 plane of experiments/paper/fig8.yaml,
# 3 rho x 11 shear rates x 13 pressures = 429 points, on log grids placed
# between the nodes of Fig. 8's 40 x 40 grid (the rates a quarter of a
# Fig. 8 cell off its nodes, the pressures half a cell), so that no point
# is one the solvers were tuned or checked on.  Frictional angular quartz
# sand of Sec. V.C from the paper's initial state, vibrated throughout,
# every point to strain 5 (5 to 26 slip events where there is stick-slip),
# the whole window (outputs [summary]: no early stop; the benchmark asks
# for the event catalog too); no solver named: the default method and rtol.
#   triggering sweep experiments/benchmarks/stz-grid-429.yaml -o results/stz-grid
#   python benchmarks/bench_grid.py          (against scipy's LSODA)
name: stz-grid-429
material: angular-quartz-sand
friction: true
pressure: 50                      # MPa (swept)
initial: {mu: 1.0e-4, chi: 0.18}
loading:
  - {shear_rate: 100, until_strain: 5}    # 1/s (swept)
vibration:
  - {kind: window, rho: 0, start_strain: 0, end_strain: 5}   # rho swept; 0 = no vibration
outputs: [summary]
sweep:
  vibration.0.rho: [0, 5.0e-4, 2.0e-3]
  # 10^(1 + 3 (2.25 + 3.5 k)/39), k = 0..10: 14.9 to 7335 /s
  loading.0.shear_rate: {log: [14.896248995834394, 7334.738170816792], n: 11}
  # 10^(1 + (1.5 + 3 k)/39), k = 0..12: 10.9 to 91.5 MPa
  pressure: {log: [10.926008611173785, 91.52473108773893], n: 13}
