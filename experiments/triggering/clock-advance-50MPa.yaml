# The clock advance of slip by a short pulse, against the pulse's phase in
# the stick-slip cycle and its amplitude (Gomberg et al. 1998).  Frictional
# sand at 50 MPa, 240/s (stick-slip, Fig. 6); a 0.1 ms Hann pulse starts at
# phases 0.1 ... 0.9 of cycle 3, at two peak intensities.
name: clock-advance-50MPa
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 6}
clock_advance:
  pulse: {kind: hann, duration: 0.1 ms, chi_tilde: 0.17}
  cycle: 3
  phase: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95]
  rho: [5.0e-4, 2.0e-3]
  events_after: 3
# Rodas4, as the paper's scenes: at rtol 1e-6 its clock advances are within
# 2.7e-8 s of Rodas4 at 1e-10, auto's (DOP853 in the slips) within 1.5e-7
solver: {method: rodas, rtol: 1.0e-6}
