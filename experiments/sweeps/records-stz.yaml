# An ensemble of records on the STZ gouge: frictional angular quartz sand at
# 50 MPa, sheared at 240/s (stick-slip, cycle 0.502 ms; the scene of
# notebooks/catalog_statistics.ipynb) shaken by the two shipped records
# (data/README.md) as vibration, rho(t) following each record's intensity
# scaled to a peak rho, with its strong motion arriving at three phases of
# the third cycle.  Each record is mapped onto the model's clock so that
# its strong motion lasts about a fifth of a cycle (time_scale, model s per
# record s).  `triggering sweep` it, then `triggering report` the folder:
# triggering probability and clock advance against the peak rho and the
# records' PGV (triggering/sweeps/ensemble.py has the definitions).
name: records-stz
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 2}
vibration:
  - kind: waveform
    file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed
    seed_id: IU.ULN.00.LH1
    response: ../../data/IU.ULN.00.LH1.xml
    rho_peak: 5.0e-4
    time_scale: 3.0e-8
solver: {method: rodas, rtol: 1.0e-6}
ensemble: {cycle: 3}
sweep:
  vibration.0:                   # the records, each with what goes with its file
    - {file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed, seed_id: IU.ULN.00.LH1,
       response: ../../data/IU.ULN.00.LH1.xml, time_scale: 3.0e-8}
    - {file: ../../data/BO.AKT013..EW.1996-08-11.knet, seed_id: BO.AKT013..EW, response: null,
       units: acceleration, bandpass: [0.1, 20], time_scale: 2.9e-6}
  vibration.0.rho_peak: [2.5e-4, 1.0e-3, 4.0e-3]
  ensemble.phase: [0.3, 0.6, 0.9]
