# The paper's claim that friction is needed for stick-slip (Sec. V, Figs. 3
# and 4), over the whole Fig. 8 plane: frictionless grains (xi0 = 0),
# otherwise the parameters and grid of fig8.yaml, without vibration.
# Expected: no stick-slip anywhere.
#   triggering sweep experiments/paper/fig8-frictionless.yaml -o results/fig8-frictionless
name: fig8-frictionless
material: angular-quartz-sand
friction: false
pressure: 50                      # MPa (swept)
initial: {mu: 1.0e-4, chi: 0.18}
loading:
  - {shear_rate: 100, until_strain: 20}    # 1/s (swept)
solver: {method: rodas, rtol: 1.0e-5}
outputs: [regime, summary]
sweep:
  loading.0.shear_rate: {log: [10, 1.0e4], n: 40}
  pressure: {log: [10, 100], n: 40}
