name: light
mass: 900
yaw_inertia: 800
tyre:
  model: brush
