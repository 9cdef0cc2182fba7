# Fig. 7: shear stress against strain at 240/s, with (dashed) and without
# (solid) vibration of fixed intensity (rho = 5e-4, chi_tilde = 0.18): the
# first stress drop comes earlier, at a lower stress, on the dashed curve.
# Choices (docs/choices.md, "Figures"): p = 50 MPa (the caption names no
# pressure; 50 MPa is Fig. 6's stick-slip pressure at this rate, with
# stick-slip with and without vibration); the vibration is on from the
# start of loading (strain 0) to the end; strain 0 to 2.
figure: 7
title: vibration clock-advances the first slip
base:
  pressure: 50                    # MPa
  loading:
    - {shear_rate: 240, until_strain: 2}         # 1/s
  vibration:
    - {kind: window, rho: 5.0e-4, chi_tilde: 0.18, start_strain: 0, end_strain: 2}
  solver: {method: rodas, rtol: 1.0e-6}
curves:
  - {label: "unvibrated", set: {vibration.0.rho: 0}, color: blue, style: solid}
  - {label: 'vibrated ($\rho = 5 \times 10^{-4}$)', color: red, style: dashed}
