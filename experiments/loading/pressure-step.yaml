# A normal-stress step: 40 MPa to strain 5, then 60 MPa (the shear stress
# carries over, so mu = s/p jumps; see docs/choices.md).
name: pressure-step
pressure: 40
loading:
  - {shear_rate: 100, until_strain: 5}
  - {shear_rate: 100, until_strain: 10, pressure: 60}
