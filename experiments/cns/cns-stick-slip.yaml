# QDYN's CNS stick-slip example (examples/CNS/stick-slip, stick-slip.py;
# van den Ende et al. 2018): the layer of cns-velocity-step.yaml with one
# creep mechanism (A = 1e-10 /Pa/s, n = m = 1) on a soft spring (MU/L =
# 2e10 Pa / 10 m = 2e9 Pa/m), loaded at 1 um/s for 1e4 s.  QDYN's radiation
# damping is left at pyqdyn's default shear-wave speed VS = 3000 m/s: eta =
# MU/(2 VS) = 2e10 Pa / 6000 m/s = 3.333 MPa s/m.  About ten stick-slip
# cycles of ~920 s; QDYN's output is in data/qdyn/cns_stick_slip.csv.
name: cns-stick-slip
model: cns
material:
  a_tilde: 0.02
  mu_star: 0.4
  gamma_dot_star: 1e-6 /s
  dilatancy_factor: 0.577
  phi_c: 0.32
  phi_0: 0.03
  thickness: 0.1 mm
  creep: [{A: 1e-10 /Pa/s, n: 1, m: 1}]
pressure: 5                      # normal stress sigma, MPa
spring: {stiffness: 2e9 Pa/m, radiation_damping: 3.3333333333333335 MPa*s/m}
initial: {shear_stress: 3 MPa, porosity: 0.25}
loading:
  - {velocity: 1 um/s, until_time: 1e4}
events: {on: 100, off: 2}
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
