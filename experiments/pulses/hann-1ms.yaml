# A single smooth 1 ms pulse (sin^2 envelope) of peak rho = 2e-3 at
# strain 6.  chi_tilde defaults to 0.16, the paper's value at 2e-3.
name: hann-1ms
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 10}
vibration:
  - {kind: hann, rho: 2.0e-3, start_strain: 6, duration: 1 ms}
