# Fig. 2: the yield-stress parameter mu_0(chi) = mu_1 + mu_2 exp(1/chi)
# (eq:mu_0) with mu_1 = 0.3, mu_2 = 3.7e-3 (the caption), and chi_hat0 =
# 0.3 as the vertical dashed line.  Choice: chi from 0.15 (mu_0 = 3.2) to
# 0.5, linear axes, so the steep fall below chi_hat0 and the levelling-off
# above it are both visible.
figure: 2
title: yield-stress parameter against compactivity
material: angular-quartz-sand
chi: {min: 0.15, max: 0.5, points: 351}
curves:
  - {label: "mu_0", color: black, style: solid}
