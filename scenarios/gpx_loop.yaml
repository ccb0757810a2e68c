# A lap of a loop recorded as a GPX track (tracks/park_loop.gpx: latitude and
# longitude, as a phone records them; made by scripts/make_gpx_example.py).
# The points are projected to a local east-north frame at the first point,
# and the smoothing spline (smoothing length 4 m) removes the GPS noise; the
# track's ends meet, so the path is closed. Any GPX track, x,y CSV or
# CommonRoad lanelet file can be driven the same way:
#   fmpc run gpx_loop --set path.file=my_ride.gpx --set path.smoothing=8
name: gpx_loop
description: one lap of a 457 m loop read from a GPX track (WGS-84 to local ENU), speed from curvature
vehicle: c_class
road:
  mu: 1.0
path:
  type: waypoints
  file: tracks/park_loop.gpx
  smoothing: 4.0
  width_left: 3.0
  width_right: 3.0
speed:
  type: curvature
  ay_max: 4.0
  ax_max: 2.0
  ax_min: -4.0
  v_max: 14.0
  smoothing: 10.0
sim:
  duration: 120
  laps: 1
