# Static triggering on a rate-and-state stick-slip cycle (Gomberg, Beeler,
# Blanpied & Bodin 1998): a permanent shear-stress step of 0.05 MPa at
# phases 0.05 ... 0.99 of cycle 2 of rsf-stick-slip (K = K_c/2, stressing
# rate K V_lp = 2.5e-3 MPa/s, recurrence 310 s, stress drop 0.73 MPa).
# It advances the next slip by about amplitude / stressing rate (20-23 s) at
# any phase but the last few percent of the cycle.  The threshold search
# finds the smallest step that starts the slip at the step itself.
name: rsf-static-step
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
  stress: {kind: step, component: shear}
  amplitude: [0.05 MPa]
  cycle: 2
  phase: [0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.97, 0.99]
  events_after: 1
  threshold: {max: 2 MPa, rtol: 0.01}
