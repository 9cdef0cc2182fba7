# Fig. 3: shear stress (a) and compactivity (b) against strain, with
# (solid) and without (dashed) interparticle friction, p = 40 MPa (blue)
# and 60 MPa (red), 100/s, no vibration.  The curves are the per-run specs
# of this folder (fig3-*.yaml), cut at strain 4.
# Choice (docs/choices.md, "Figures"): strain 0 to 4 -- the first loading
# and 6 more slips at 60 MPa (11 at 40 MPa): enough to see the limit cycle,
# few enough to see each cycle.
figure: 3
title: stress and compactivity against strain, with and without friction
set: {loading.0.until_strain: 4}
curves:
  - {base: fig3-frictional-40MPa.yaml, label: "40 MPa, frictional", color: blue, style: solid}
  - {base: fig3-frictional-60MPa.yaml, label: "60 MPa, frictional", color: red, style: solid}
  - {base: fig3-frictionless-40MPa.yaml, label: "40 MPa, frictionless", color: blue, style: dashed}
  - {base: fig3-frictionless-60MPa.yaml, label: "60 MPa, frictionless", color: red, style: dashed}
