# The 6 < strain < 8 window of Fig. 6 with cosine ramps over 20 % of its
# length (10 % at each end) instead of a sudden switch.
name: tukey-window
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 10}
vibration:
  - {kind: tukey, rho: 5.0e-4, taper: 0.2, start_strain: 6, end_strain: 8}
