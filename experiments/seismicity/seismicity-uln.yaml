# Dynamic triggering by a teleseism's surface waves: the IU.ULN record of
# 2015-07-18 (response removed, 0.01-0.1 Hz) as a shear stress through the
# shear stress scaled to a peak of 0.05 MPa (amplitude_peak; mapping:
# plane-wave would give G v / c_s) against A sigma = 0.01 MPa: the rate swings
# with the surface waves (24 times the background at the largest sampled
# swing, 0.1 of it in the troughs) and settles back after the wave train, with
# 12 % more events over the 6 h than the background alone.
name: seismicity-uln
model: seismicity-rate
seismicity: {a_sigma: 0.01 MPa, stressing_rate: 1 kPa/yr, background_rate: 1 /day}
stress:
  - {kind: waveform, component: shear, file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed,
     response: ../../data/IU.ULN.00.LH1.xml, bandpass: [0.01, 0.1], amplitude_peak: 0.05 MPa,
     start_time: 1 h}
until_time: 6 h
trajectory: {every: 1 min}
