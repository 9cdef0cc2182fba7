# Fig. 6: vibration (rho = 5e-4, chi_tilde = 0.18) switched on for
# 6 < strain < 8 and off otherwise, angular sand sheared at 240/s, at
# p = 45 MPa (green) and 50 MPa (red, offset by 10 MPa in (a)).
# (a) shear stress against strain; (b) shear stress against plastic strain
# rate for 4 < strain < 8, dashed under vibration, lighter shades for
# transients, the fixed point under vibration at 45 MPa as a filled circle.
# Choices (docs/choices.md, "Figures"): the run goes to strain 10, so the
# return after the vibration shows in (a); "transient" is the first 0.5 of
# strain after the vibration is switched on (at 240/s, 2 ms: about two
# cycles at 50 MPa, or 0.4 of the 1/e decay time of the spiral at 45 MPa);
# the fixed points are solved directly and drawn where stable.
figure: 6
title: vibration suppresses or amplifies stick-slip
base:
  pressure: 45                    # MPa
  loading:
    - {shear_rate: 240, until_strain: 10}        # 1/s
  vibration:
    - {kind: window, rho: 5.0e-4, chi_tilde: 0.18, start_strain: 6, end_strain: 8}
  solver: {method: rodas, rtol: 1.0e-6}
phase_window: [4, 8]
transient: 0.5                    # strain after the switch drawn lighter in (b)
min_rate: 2                       # 1/s: the left edge of (b), room for the key
curves:
  - {label: "45 MPa", set: {pressure: 45}, color: green}
  - {label: "50 MPa", set: {pressure: 50}, color: red, offset: 10}
