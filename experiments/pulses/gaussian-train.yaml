# A train of five Gaussian pulses (sigma 50 us), one every 2 ms, the first
# centred at strain 5.
name: gaussian-train
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 10}
vibration:
  - {kind: gaussian, rho: 2.0e-3, sigma: 50 us, center_strain: 5, count: 5, period: 2 ms}
