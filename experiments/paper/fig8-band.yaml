# A closer look at the Fig. 8 boundaries around the Fig. 6 scenes (45 and
# 50 MPa at 240/s): 1 MPa steps in pressure, 16 rates from 120 to 500/s,
# the three intensities of fig8.yaml.  The paper's "narrow range ... for
# which stick-slip is possible ... for only one, but not both, of the two
# vibration intensities" lies here, narrower than a cell of the 40 x 40 grid.
#   triggering sweep experiments/paper/fig8-band.yaml -o results/fig8-band
name: fig8-band
material: angular-quartz-sand
friction: true
pressure: 50                      # MPa (swept)
initial: {mu: 1.0e-4, chi: 0.18}
loading:
  - {shear_rate: 240, until_strain: 20}    # 1/s (swept)
vibration:
  - {kind: window, rho: 0, start_strain: 0, end_strain: 20}   # rho swept; 0 = no vibration
solver: {method: rodas, rtol: 1.0e-5}
outputs: [regime, summary]
sweep:
  vibration.0.rho: [0, 5.0e-4, 2.0e-3]
  loading.0.shear_rate: {log: [120, 500], n: 16}
  pressure: {lin: [28, 52], n: 25}
