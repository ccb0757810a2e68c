# One lap of a race-track centre line with a curvature-based speed profile.
# Any track in the TUMFTM racetrack-database format can be driven:
#   fmpc compare racetrack --set path.file=tracks/Spa.csv --set speed.ay_max=5
# sim.duration bounds the lap time (raise it for long tracks or low ay_max);
# a run that runs out of time first ends with termination "duration_before_laps".
name: racetrack
description: one lap of a race-track centre line (Monza by default), speed from curvature (ay_max 6 m/s^2)
vehicle: c_class
road:
  mu: 1.0
path:
  type: track
  file: tracks/Monza.csv
speed:
  type: curvature
  ay_max: 6.0
  ax_max: 3.0
  ax_min: -6.0
  v_max: 30.0
  smoothing: 20.0
sim:
  duration: 600
  log_period: 0.05  # one row per MPC sample: a lap of 4 controllers stays below 30 MB of CSV
  laps: 1
