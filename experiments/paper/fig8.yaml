# Fig. 8, the phase diagram: where stick-slip occurs in (shear rate,
# pressure) without vibration and at two fixed intensities, rho = 5e-4
# (chi_tilde 0.18) and 2e-3 (chi_tilde 0.16, the paper's Sec. V.D choice;
# both are the defaults of default_chi_tilde).  Frictional angular quartz
# sand of Sec. V.C, from the paper's initial state, vibrated throughout.
# Each point stops as soon as its regime is certain (outputs [regime,
# summary]); strain 20 is the budget for the undecided ones.
#   triggering sweep experiments/paper/fig8.yaml -o results/fig8
name: fig8
material: angular-quartz-sand
friction: true
pressure: 50                      # MPa (swept)
initial: {mu: 1.0e-4, chi: 0.18}
loading:
  - {shear_rate: 100, until_strain: 20}    # 1/s (swept)
vibration:
  - {kind: window, rho: 0, start_strain: 0, end_strain: 20}   # rho swept; 0 = no vibration
solver: {method: rodas, rtol: 1.0e-5}
outputs: [regime, summary]
sweep:
  vibration.0.rho: [0, 5.0e-4, 2.0e-3]
  loading.0.shear_rate: {log: [10, 1.0e4], n: 40}
  pressure: {log: [10, 100], n: 40}
