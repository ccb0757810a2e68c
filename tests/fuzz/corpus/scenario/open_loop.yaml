vehicle: c_class
path:
  type: segments
  segments: [{type: line, length: 500}]
speed: {type: constant, v0: 20}
maneuver: {type: step_steer, steer_deg: 2}
---
second: document
