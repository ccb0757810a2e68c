# The paper's manoeuvre with a clothoid entry: curvature rises linearly over
# 20 m instead of jumping, so κ' is finite and the flat feedforward smooth.
name: paper_clothoid
description: as paper, but the curve is entered through a 20 m clothoid (no curvature jump)
vehicle: c_class
road:
  mu: 1.0
path:
  type: segments
  segments:
    - {type: line, length: 18.8}
    - {type: clothoid, length: 20, kappa_start: 0, kappa_end: 0.0166666667}
    - {type: arc, radius: 60, length: 250}
  width_left: 3.5
  width_right: 3.5
speed:
  type: ramp_time
  v0: 12
  v1: 18
  accel: 1.0
  t0: 0
  blend: 3
sim:
  duration: 10
