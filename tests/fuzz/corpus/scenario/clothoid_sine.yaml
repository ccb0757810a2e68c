name: clothoid
vehicle: c_class
road: {mu: 0.7}
path:
  type: segments
  closed: false
  segments:
    - {type: line, length: 10}
    - {type: clothoid, length: 30, kappa_start: 0, kappa_end: 0.02}
    - {type: arc, radius: 50, angle_deg: 45}
speed: {type: sine, v0: 10, amplitude: 2, wavelength: 40}
sim: {duration: 3, plant: kinodynamic}
