# BMW 320i: CommonRoad vehicle 2 (parameters_vehicle2.yaml) with the PAC2002
# tyre of parameters_tire.yaml, both from the CommonRoad Vehicle Models 3.0
# (Copyright 2020 Technical University of Munich, Professorship of
# Cyber-Physical Systems; BSD-3-Clause: see vehicles/README.md for the notice,
# the source and how each value below was taken or derived).
# Front-steered, rear-wheel drive: one configuration of the same 4WIS-4WIA plant.
# Schema: fmpc::vehicle::VehicleParams, SI units.

name: BMW 320i (CommonRoad vehicle 2)
mass: 1093.2952334674046           # m
yaw_inertia: 1791.5995300122856    # I_z
lf: 1.1561957064                   # a
lr: 1.4227170936                   # b
cg_height: 0.5748689544000001      # h_cg
track_front: 1.38684               # T_f
track_rear: 1.36398                # T_r
wheel_radius: 0.344                # R_w
wheel_inertia: 1.7                 # I_y_w
roll_stiffness_front: 0.593        # from K_sf, K_sr, K_tsf, K_tsr, T_f, T_r (README)
load_transfer_time_constant: 0.01  # fmpc choice
air_density: 1.205                 # not in the source
drag_area: 0.70                    # not in the source: c_d 0.38 * 1.85 m^2
rolling_resistance: 0.012          # not in the source

steer_front:
  steered: true
  time_constant: 0.03              # not in the source
  rate_max: 0.4                    # steering.v_max
  angle_max: 1.066                 # steering.max
steer_rear:
  steered: false                   # front-steered car
  time_constant: 0.03
  rate_max: 0.4
  angle_max: 0.0

torque_front:
  driven: false                    # T_se = 0: rear-wheel drive
  time_constant: 0.02
  rate_max: 20000.0
  drive_torque_max: 0.0
  drive_power_max: 46010.0
  brake_torque_max: 1427.0         # T_sb = 0.66 of m a_max R_w, per wheel
  brake_fade_speed: 5.0
torque_rear:
  driven: true
  time_constant: 0.02
  rate_max: 20000.0
  drive_torque_max: 2163.0         # m a_max R_w / 2 (a_max = 11.5 m/s^2)
  drive_power_max: 46010.0         # m a_max v_switch / 2 (v_switch = 7.319 m/s)
  brake_torque_max: 735.0          # (1 - T_sb) of m a_max R_w, per wheel
  brake_fade_speed: 5.0

slip:
  v_low_long: 4.0                  # lighter car, heavier wheels: RK4-stable at 1 ms
  v_low_lat: 1.0
  rolling_speed: 0.1

tyre:
  model: magic_formula
  mu_nominal: 1.0
  magic_formula:                   # parameters_tire.yaml, unchanged
    p_cx1: 1.6411
    p_dx1: 1.1739
    p_dx3: 0.0
    p_ex1: 0.46403
    p_kx1: 22.303
    p_hx1: 0.0012297
    p_vx1: -8.8098e-06
    r_bx1: 13.276
    r_bx2: -13.778
    r_cx1: 1.2568
    r_ex1: 0.65225
    r_hx1: 0.0050722
    p_cy1: 1.3507
    p_dy1: 1.0489
    p_dy3: -2.8821
    p_ey1: -0.0074722
    p_ky1: -21.92
    p_hy1: 0.0026747
    p_hy3: 0.031415
    p_vy1: 0.037318
    p_vy3: -0.32931
    r_by1: 7.1433
    r_by2: 9.1916
    r_by3: -0.027856
    r_cy1: 1.0719
    r_ey1: -0.27572
    r_hy1: 5.7448e-06
    r_vy1: -0.027825
    r_vy3: -0.27568
    r_vy4: 12.12
    r_vy5: 1.9
    r_vy6: -10.704
  brush:                           # fitted to the Magic Formula at 4000 N
    cx: 89212.0
    cy: 87680.0
    fz0: 4000.0
    load_exponent: 1.0
    mu: 1.0489
