# 2000 nucleating rate-and-state faults (Dieterich 1992 initial states) under a shear
# stress step of 2 a sigma at 10 s, then a Gaussian shear pulse at 100 s; each fault's
# circular patch drawn from a Pareto law (alpha = 2), so the catalog's magnitudes follow
# Gutenberg-Richter with b = alpha/2 = 1.
#   triggering run experiments/population/step-magnitudes.yaml -o results/step-magnitudes
#   triggering report results/step-magnitudes
name: step-magnitudes
model: rate-and-state
material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6}
pressure: 10
spring: {stiffness: 1e-3 MPa/um, radiation_damping: 5 MPa*s/m}
loading: [{velocity: 1 um/s, until_time: 200 s}]
stress:
  - {kind: step, component: shear, amplitude: 0.1 MPa, start_time: 10 s}
  - {kind: gaussian, component: shear, amplitude: 0.05 MPa, sigma: 2 s, center_time: 100 s}
events: {on: 100, off: 2}
population:
  size: 2000
  seed: 1
  initial: {kind: dieterich, time_to_failure: {uniform: [0 s, 300 s]}}
  events_per_slider: 1
  patch_radius: {pareto: [100 m, 2]}
  rate: {bins: 40}
