# A transient Coulomb stress (Heimisson & Segall 2018): a Gaussian shear
# pulse of 3 A sigma, sigma 2 h, centred at 24 h, and a normal-stress
# unclamping step of 0.5 MPa at 60 h weighed by the friction 0.4 (a Coulomb
# step of +0.2 MPa).  The rate rises 20-fold (e^3) with the pulse and falls
# back with it: a transient far shorter than t_a leaves almost no lasting
# change (the faults it advanced leave a deficit of 7e-5 of the rate), while
# the step raises the rate by e^2 for as long as t_a.
name: seismicity-gaussian
model: seismicity-rate
seismicity: {a_sigma: 0.1 MPa, stressing_rate: 1 kPa/yr, background_rate: 10 /day, friction: 0.4}
stress:
  - {kind: gaussian, component: shear, amplitude: 0.3 MPa, sigma: 2 h, center_time: 24 h}
  - {kind: step, component: normal, amplitude: -0.5 MPa, start_time: 60 h}
until_time: 100 h
trajectory: {every: 30 min}
