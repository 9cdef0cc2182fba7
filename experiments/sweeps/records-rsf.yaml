# An ensemble of records on a rate-and-state fault: the stick-slip slider of
# experiments/rate-and-state/rsf-stick-slip.yaml (recurrence 310 s, stress drop 0.73 MPa) shaken by
# the two shipped records (data/README.md) as a shear or a normal stress
# perturbation, scaled to a peak amplitude, with their strong motion
# arriving at three phases of the third cycle.  Each record is mapped onto
# the model's clock so that its strong motion lasts about a tenth of a cycle
# (time_scale, model s per record s).  `triggering sweep` it, then
# `triggering report` the folder: triggering probability and clock advance
# against the peak stress and the records' PGV, per mechanism
# (triggering/sweeps/ensemble.py has the definitions).
name: records-rsf
model: rate-and-state
material: {a: 0.005, b: 0.01, dc: 10 um, v0: 1 um/s, mu0: 0.6, state_law: aging}
pressure: 10                     # normal stress sigma, MPa
spring: {stiffness: 2.5e-3 MPa/um, radiation_damping: 5 MPa*s/m}
initial: {velocity: 1 um/s, theta: 20}
loading:
  - {velocity: 1 um/s, until_time: 1800}
events: {on: 100, off: 2}
solver: {method: rodas, rtol: 1.0e-6}
stress:
  - kind: waveform
    component: shear
    file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed
    seed_id: IU.ULN.00.LH1
    response: ../../data/IU.ULN.00.LH1.xml
    bandpass: [0.01, 0.1]
    amplitude_peak: 0.1 MPa
    time_scale: 0.0125
ensemble: {cycle: 3}
sweep:
  stress.0:                      # the records, each with what goes with its file
    - {file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed, seed_id: IU.ULN.00.LH1,
       response: ../../data/IU.ULN.00.LH1.xml, bandpass: [0.01, 0.1], time_scale: 0.0125}
    - {file: ../../data/BO.AKT013..EW.1996-08-11.knet, seed_id: BO.AKT013..EW, response: null,
       units: acceleration, bandpass: [0.1, 10], time_scale: 1.2}
  stress.0.component: [shear, normal]
  stress.0.amplitude_peak: [0.03, 0.1, 0.3, 1.0]
  ensemble.phase: [0.2, 0.5, 0.8]
