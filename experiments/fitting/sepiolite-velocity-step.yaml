# A velocity step, 0.2 -> 2 um/s, on sepiolite gouge at 30 MPa effective normal
# stress (Giacomel et al. 2024; data/README.md), fitted with rate and state.
# The record's own load-point displacement drives the model (no loading:).
name: sepiolite-velocity-step
model: rate-and-state
material: {a: 0.015, b: -0.004, dc: 50 um, v0: 0.2 um/s, mu0: 0.455, state_law: aging}
pressure: 30                          # MPa
spring: {stiffness: 0.05 MPa/um}      # the machine's stiffness, fitted
fit:
  data:
    file: ../../data/velstep3_TR2_exp013_sepiolite.txt
    time: Time(s)
    mu: Friction
    load_point_displacement: Displ(microns)
    units: {load_point_displacement: um}
    drive_tolerance: 3 um             # segments follow the rate changes, not the LVDT's jitter
  parameters:
    material.a: [1.0e-4, 0.1]
    material.b: [-0.05, 0.05]
    material.dc: [0.5 um, 1000 um]
    material.mu0: [0.4, 0.5]
    spring.stiffness: [0.001 MPa/um, 10 MPa/um]
  detrend: linear
  method: least-squares
  mcmc: {walkers: 32, steps: 400, burn: 100, seed: 1, noise: estimate}
