# QDYN's CNS velocity-step example (examples/CNS/velocity-step, v-step.py;
# van den Ende et al. 2018, Tectonophysics, doi:10.1016/j.tecto.2017.11.040):
# a 0.1 mm gouge layer with one pressure-solution mechanism (QDYN's
# A = [5e-11, 5e-11, 0] /Pa/s: the third is off, the first two add, so A = 1e-10
# /Pa/s with n = m = 1), 500 um of load-point travel at 10, then 15, then
# 10 um/s, a stiff spring (MU/L = 2e10 Pa/m) and no radiation damping.
# QDYN's output is in data/qdyn/cns_velocity_step.csv (tests/test_cns.py).
name: cns-velocity-step
model: cns
material:
  a_tilde: 0.02
  mu_star: 0.4
  gamma_dot_star: 1e-6 /s
  dilatancy_factor: 0.577
  phi_c: 0.32
  phi_0: 0.03
  thickness: 0.1 mm
  creep: [{A: 5e-11 /Pa/s, n: 1, m: 1}, {A: 5e-11 /Pa/s, n: 1, m: 1}]
pressure: 5                      # normal stress sigma, MPa
spring: {stiffness: 2e10 Pa/m, radiation_damping: 0}
initial: {shear_stress: 3 MPa, porosity: 0.25}
loading:
  - {velocity: 10 um/s, until_displacement: 500 um}
  - {velocity: 15 um/s, until_displacement: 1000 um}
  - {velocity: 10 um/s, until_displacement: 1500 um}
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
