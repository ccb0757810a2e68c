# The paper's manoeuvre (§V): a straight line, then a curve whose curvature
# jumps from 0 to a constant at about t = 2.2 s, with a time-varying reference
# speed (12 m/s accelerating at 1 m/s² to 18 m/s). The road is 7 m wide.
name: paper
description: straight line then a constant-radius curve (curvature jump at t = 2.2 s), speed 12 -> 18 m/s
vehicle: c_class
road:
  mu: 1.0
path:
  type: segments
  segments:
    - {type: line, length: 28.8}      # 12 m/s * 2.2 s + 0.5 * 1 m/s^2 * (2.2 s)^2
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
initial:
  s: 0
sim:
  duration: 10
