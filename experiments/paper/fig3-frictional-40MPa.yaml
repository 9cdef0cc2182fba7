# Fig. 3 (solid blue): frictional angular quartz sand, p = 40 MPa, sheared at
# 100/s without vibration.  The paper: stick-slip, chi falls below 0.3 in stick.
name: fig3-frictional-40MPa
material: angular-quartz-sand
friction: true
pressure: 40                      # MPa
initial: {mu: 1.0e-4, chi: 0.18}  # paper Sec. V.C
loading:
  - {shear_rate: 100, until_strain: 10}   # 1/s
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
