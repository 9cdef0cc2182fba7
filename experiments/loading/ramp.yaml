# A linear ramp of the shear rate from 10/s to 1000/s across strain 0 to 10
# (rate linear in time): sweeps the stick-slip window of Fig. 8 in one run.
name: ramp
pressure: 60
loading:
  - {shear_rate: 10, shear_rate_end: 1000, until_strain: 10}
