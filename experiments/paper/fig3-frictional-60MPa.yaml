# Fig. 3 (solid red): frictional angular quartz sand, p = 60 MPa, sheared at
# 100/s without vibration.  The paper: stick-slip, chi falls below 0.3 in stick.
name: fig3-frictional-60MPa
material: angular-quartz-sand
friction: true
pressure: 60                      # MPa
initial: {mu: 1.0e-4, chi: 0.18}  # paper Sec. V.C
loading:
  - {shear_rate: 100, until_strain: 10}   # 1/s
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
