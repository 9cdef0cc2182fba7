# Stick-slip of a rate-and-state spring-slider below the critical stiffness:
# K_c = sigma (b - a)/Dc = 10 MPa x 0.005 / 10 um = 5e-3 MPa/um, K = K_c / 2.
# Radiation damping eta = G/(2 c_s) = 30 GPa / (2 x 3 km/s) = 5 MPa s/m
# (Rice 1993) bounds the slip velocity during each event.
name: rsf-stick-slip
model: rate-and-state
material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}
pressure: 10                     # normal stress sigma, MPa
spring: {stiffness: 2.5e-3 MPa/um, radiation_damping: 5 MPa*s/m}
initial: {velocity: 1 um/s, theta: 20}   # a healed start (steady state: 10 s) sets off the instability
loading:
  - {velocity: 1 um/s, until_time: 3000}
events: {on: 100, off: 2}
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
