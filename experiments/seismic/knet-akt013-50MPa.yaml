# A real strong-motion record shakes a stick-slipping gouge layer.
# Frictional angular quartz sand at p = 50 MPa, sheared at 240/s (the
# stick-slip regime of the paper's Figs. 6-7).  The K-NET record
# BO.AKT013..EW (M 5.9, 1996-08-11, 81 km; see data/README.md) is squeezed
# onto the model's clock: 1 s of record = 0.1 ms of model time (the
# 59 s record lasts 5.9 ms, about 1.4 strain), and scaled to the paper's
# lower vibration intensity at its peak.  It arrives at strain 6.
name: knet-akt013-50MPa
material: angular-quartz-sand
pressure: 50                      # MPa
loading:
  - {shear_rate: 240, until_strain: 10}
vibration:
  - kind: waveform
    file: ../../data/BO.AKT013..EW.1996-08-11.knet
    seed_id: BO.AKT013..EW
    units: acceleration
    bandpass: [0.1, 20]             # Hz, record time
    rho_peak: 5.0e-4
    chi_tilde: 0.18
    time_scale: 1.0e-4              # model s per record s
    start_strain: 6
solver: {method: rodas, rtol: 1.0e-6}
outputs: [trajectory, events, summary]
