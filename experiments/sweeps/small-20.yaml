# A small sweep (20 points) for timing a sweep's start-up: benchmarks/first_run.py.
# Frictional sand at 100/s, with and without vibration, ten pressures; each
# point stops once its regime is certain.
name: small-20
loading: [{shear_rate: 100, until_strain: 20}]
pressure: 50
vibration: [{kind: window, rho: 0, start_strain: 0, end_strain: 20}]
outputs: [regime, summary]
sweep:
  vibration.0.rho: [0, 5.0e-4]
  pressure: {log: [10, 100], n: 10}
