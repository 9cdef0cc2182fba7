# Slide-hold-slide: shear at 240/s, stop for 50 ms (the layer creeps and
# compacts while the imposed strain stands still), shear again.
name: slide-hold-slide
pressure: 50
loading:
  - {shear_rate: 240, until_strain: 4}
  - {shear_rate: 0, duration: 50 ms}
  - {shear_rate: 240, until_strain: 8}
