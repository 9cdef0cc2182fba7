# The paper's on/off vibration (Sec. V.C, Fig. 6): rho = 5e-4 with
# chi_tilde = 0.18 for 6 < strain < 8, at 50 MPa and 240/s.
name: window-6-8
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 10}
vibration:
  - {kind: window, rho: 5.0e-4, chi_tilde: 0.18, start_strain: 6, end_strain: 8}
