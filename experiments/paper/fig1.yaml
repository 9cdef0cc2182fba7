# Fig. 1: steady-state compactivity chi_ss against the imposed shear rate at
# p = 10 MPa (below the stick-slip threshold), for frictional (solid) and
# frictionless (dashed) grains, unvibrated (blue) and vibrated (red).
# Choices (docs/choices.md, "Figures"): the vibration is the paper's
# rho = 5e-4 with chi_tilde = 0.18 (Sec. V.C, used throughout the paper);
# red is vibrated because the text's "dashed red curve", the frictionless
# one that rises rapidly from below chi_hat0, can only be the vibrated one
# (unvibrated, chi_ss = chi_hat(q) >= chi_hat0 by eq:vft); the rates span
# 1e-2/s (quasi-static: chi_ss = chi_hat0 or chi_tilde) to 1e4/s (chi_ss ~
# 0.5, on its way to diverging as q = tau gdot -> q0 = 2, at 4.5e5/s;
# drawn further, that rise would flatten everything else).
figure: 1
title: steady-state compactivity against shear rate
material: angular-quartz-sand
pressure: 10                       # MPa
shear_rate: {min: 1.0e-2, max: 1.0e+4, points: 121}    # 1/s, logarithmic
curves:
  - {label: "frictional", friction: true, rho: 0, color: blue, style: solid}
  - {label: "frictionless", friction: false, rho: 0, color: blue, style: dashed}
  - {label: "frictional, vibrated", friction: true, rho: 5.0e-4, chi_tilde: 0.18, color: red, style: solid}
  - {label: "frictionless, vibrated", friction: false, rho: 5.0e-4, chi_tilde: 0.18, color: red, style: dashed}
