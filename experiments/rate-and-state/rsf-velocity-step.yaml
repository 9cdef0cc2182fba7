# The velocity-step test of rsfmodel (Leeman et al., tests/rsf_tests.py):
# Dieterich (aging) law, a = 0.005, b = 0.01, Dc = 10 um, V0 = 1 um/s,
# k = K/sigma = 1e-3 /um; the load point steps from 1 to 10 um/s at t = 10 s.
# K = 1e-3 MPa/um is above K_c = sigma (b - a)/Dc = 5e-4 MPa/um: the
# friction oscillates and settles at the new steady state.
name: rsf-velocity-step
model: rate-and-state
material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}
pressure: 1                      # normal stress sigma, MPa
spring: {stiffness: 1.0e-3 MPa/um, radiation_damping: 0}
initial: {velocity: 1 um/s}      # theta = dc/velocity: steady state
loading:
  - {velocity: 1 um/s, until_time: 10}
  - {velocity: 10 um/s, until_time: 40}
events: {on: 100, off: 2}
solver: {method: rodas, rtol: 1.0e-8}
outputs: [trajectory, events, summary]
trajectory: {every: 1}           # mu at t = 0, 1, ..., 40 s (each a breakpoint the solver steps to)
