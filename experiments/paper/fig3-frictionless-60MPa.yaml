# Fig. 3 (dashed): frictionless grains (xi0 = 0, otherwise the parameters of
# angular quartz sand), p = 60 MPa, sheared at 100/s without vibration.
# The paper: one slip on first loading, then steady sliding (a fixed point
# in Fig. 4).
name: fig3-frictionless-60MPa
material: angular-quartz-sand
friction: false
pressure: 60                      # MPa
initial: {mu: 1.0e-4, chi: 0.18}  # paper Sec. V.C
loading:
  - {shear_rate: 100, until_strain: 10}   # 1/s
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
