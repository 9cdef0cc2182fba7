# A teleseism: the M 7.0 Santa Cruz Islands earthquake of 2015-07-18 at
# IU.ULN (Ulaanbaatar, 77.6 degrees away), long-period channel LH1, with its
# instrument response removed (StationXML).  The 3 h record is mapped onto
# 10 ms of model time and scaled to rho = 5e-4 at its peak; it starts at
# strain 5.  See data/README.md.
name: uln-teleseism-50MPa
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 10}
vibration:
  - kind: waveform
    file: ../../data/IU.ULN.00.LH1.2015-07-18.mseed
    seed_id: IU.ULN.00.LH1
    response: ../../data/IU.ULN.00.LH1.xml
    rho_peak: 5.0e-4
    time_scale: 9.259259e-7        # 10800 s of record -> 10 ms of model time
    start_strain: 5
