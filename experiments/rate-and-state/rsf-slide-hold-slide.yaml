# Slide-hold-slide (Dieterich 1972; Marone 1998): slide at 10 um/s, hold the
# load point for 100 s, slide again.  With the aging law the state heals
# during the hold (theta grows ~ the hold time) and the friction peak on
# reloading grows ~ b ln(hold time).  K = 1e-3 MPa/um > K_c: stable sliding.
name: rsf-slide-hold-slide
model: rate-and-state
material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}
pressure: 1
spring: {stiffness: 1.0e-3 MPa/um}
initial: {velocity: 10 um/s}
loading:
  - {velocity: 10 um/s, until_time: 20}
  - {velocity: 0, duration: 100}           # the hold
  - {velocity: 10 um/s, duration: 30}
events: {on: 100, off: 2}
solver: {method: rodas, rtol: 1.0e-8}
outputs: [trajectory, events, summary]
