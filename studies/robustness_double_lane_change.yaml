# Robustness study (docs/sweep.md): 1000 random draws of what differs between
# the controller's world and the real one, for every shipped controller (no
# `controllers` key: all of the factory's), on the double lane change
# (studies/robustness.yaml: the same on the paper scenario).
#   fmpc sweep studies/robustness_double_lane_change.yaml --no-figures
# The keys are those that exist today: road friction (the controller and the
# allocation are told road.mu), sensor noise and the initial offset. The
# model-mismatch and disturbance keys of DESIGN.md §12 (plant.mass_scale,
# plant.cornering_stiffness_scale, controller.mu_estimate,
# disturbance.side_force, ...) belong here once they exist.
scenario: double_lane_change
random:
  road.mu: {uniform: [0.5, 1.0]}
  sim.noise.position: {uniform: [0.0, 0.05]}
  sim.noise.heading: {uniform: [0.0, 0.005]}
  sim.noise.velocity: {uniform: [0.0, 0.05]}
  sim.noise.yaw_rate: {uniform: [0.0, 0.005]}
  initial.e: {normal: [0.0, 0.3]}
  initial.heading_error: {normal: [0.0, 0.02]}
runs: 1000
seed: 7
