# ISO 7401-style step steer, open loop: front road wheels stepped at t = 0 to
# maneuver.steer_deg, rear wheels straight, no drive torque.
#   fmpc run step_steer --controller open-loop --set maneuver.steer_deg=10 --set initial.vx=25
name: step_steer
description: ISO 7401-style open-loop step steer of the C-class hatchback (run with --controller open-loop)
vehicle: c_class
road:
  mu: 1.0
path:
  type: segments
  segments:
    - {type: line, length: 400}
initial:
  vx: 22.222
speed:
  type: constant
  v0: 22.222
maneuver:
  steer_deg: 15
sim:
  duration: 4
  max_lateral_error: 1000
