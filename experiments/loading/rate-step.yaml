# A velocity step, as in rate-and-state experiments: 100/s to strain 5,
# then 240/s.  Frictional sand at 60 MPa.
name: rate-step
pressure: 60
loading:
  - {shear_rate: 100, until_strain: 5}
  - {shear_rate: 240, until_strain: 10}
