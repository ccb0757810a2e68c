name: waypoints
description: waypoint spline with a speed table
vehicle: {file: bmw_320i, mass: 1500}
path:
  type: waypoints
  x: [0, 20, 40, 60, 80]
  y: [0, 1, 4, 4, 2]
  smoothing: 2
  width_left: 4
  width_right: 4
speed:
  type: table
  table_s: [0, 20, 50, 80]
  table_v: [5, 8, 8, 6]
initial: {s: 1, e: 0.5}
noise: {seed: 3}
sim: {duration: 2}
