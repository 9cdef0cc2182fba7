# Fig. 5: shear stress (a), plastic strain rate (b, log scale, the imposed
# rate dotted) and accumulated plastic strain (c) against total strain, in
# sheared, unvibrated frictional sand.
# Choice (docs/choices.md, "Figures"): the caption names no pressure or
# rate; we take the stick-slip scene of Fig. 3 at 60 MPa and 100/s (red),
# strain 0 to 3 (the first loading and 4 more slips).
figure: 5
title: stress, plastic strain rate and plastic strain against strain
base: fig3-frictional-60MPa.yaml
set: {loading.0.until_strain: 3}
curves:
  - {label: "60 MPa, 100 s$^{-1}$", color: red, style: solid}
