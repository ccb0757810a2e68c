# A curve on a low-friction road (wet snow / packed snow, mu = 0.4): the
# limits v_y,max and gamma_max scale with mu, so the soft constraints matter.
name: low_mu_curve
description: straight then a 100 m radius curve on mu = 0.4 at 15 m/s
vehicle: c_class
road:
  mu: 0.4
path:
  type: segments
  segments:
    - {type: line, length: 30}
    - {type: clothoid, length: 15, kappa_start: 0, kappa_end: 0.01}
    - {type: arc, radius: 100, length: 300}
  width_left: 3.5
  width_right: 3.5
speed:
  type: constant
  v0: 15
sim:
  duration: 12
