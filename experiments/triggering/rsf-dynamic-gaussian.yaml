# Dynamic triggering on a rate-and-state stick-slip cycle (Gomberg, Beeler,
# Blanpied & Bodin 1998): a transient shear stress, a Gaussian of sigma 2 s
# and the 0.05 MPa peak of rsf-static-step.yaml's step, starting at phases
# 0.05 ... 0.99 of cycle 2 of rsf-stick-slip (it peaks 8 sigma = 16 s after
# its start).  It advances the next slip only late in the cycle (4.5 s at
# phase 0.9, against the step's 15 s; a few ms or less before 0.5).  The
# threshold search finds the smallest peak that starts the slip while the
# pulse lasts (none where the baseline itself slips within it).
name: rsf-dynamic-gaussian
model: rate-and-state
material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}
pressure: 10
spring: {stiffness: 2.5e-3 MPa/um, radiation_damping: 5 MPa*s/m}
initial: {velocity: 1 um/s, theta: 20}
loading:
  - {velocity: 1 um/s, until_time: 1300}
events: {on: 100, off: 2}
solver: {method: rodas, rtol: 1.0e-6}
clock_advance:
  stress: {kind: gaussian, component: shear, sigma: 2 s}
  amplitude: [0.05 MPa]
  cycle: 2
  phase: [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.97, 0.99]
  events_after: 1
  threshold: {max: 2 MPa, rtol: 0.01}
