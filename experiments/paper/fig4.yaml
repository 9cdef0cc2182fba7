# Fig. 4: phase plots of shear stress (a) and compactivity (b) against the
# plastic strain rate, for the runs of Fig. 3 (40 MPa blue, 60 MPa red,
# 100/s, frictional solid, frictionless dashed), the imposed rate dotted,
# the frictionless fixed points as filled circles (solved directly).
# Choices (docs/choices.md, "Figures"): the whole run from strain 0 to 4,
# so the convergence to the limit cycle / fixed point shows; the elastic
# first loading (gdot_pl = 0, not shown in the paper) is cut by drawing
# only gdot_pl > min_rate = 1/s (the creep of the stick phase stays above
# 30/s).
figure: 4
title: stress and compactivity against plastic strain rate
set: {loading.0.until_strain: 4}
min_rate: 1.0                     # 1/s: the left edge of the log axis
curves:
  - {base: fig3-frictional-40MPa.yaml, label: "40 MPa, frictional", color: blue, style: solid}
  - {base: fig3-frictional-60MPa.yaml, label: "60 MPa, frictional", color: red, style: solid}
  - {base: fig3-frictionless-40MPa.yaml, label: "40 MPa, frictionless", color: blue, style: dashed}
  - {base: fig3-frictionless-60MPa.yaml, label: "60 MPa, frictionless", color: red, style: dashed}
