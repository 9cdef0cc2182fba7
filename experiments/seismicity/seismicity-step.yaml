# The seismicity rate after a Coulomb stress step of 2 A sigma (Dieterich
# 1994): a population loaded at 1 kPa/yr with A sigma = 1 MPa (t_a = 1000
# years) and one earthquake a day in the background.  The rate jumps by
# e^2 = 7.39 and stays there: hours are nothing against t_a.
name: seismicity-step
model: seismicity-rate
seismicity: {a_sigma: 1 MPa, stressing_rate: 3.171e-5 Pa/s, background_rate: 1 /day}
stress:
  - {kind: step, component: shear, amplitude: 2 MPa, start_time: 10 h}
until_time: 100 h
trajectory: {every: 1 h}
