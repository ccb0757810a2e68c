# C-class hatchback, 4WIS-4WIA (four in-wheel motors, four steer-by-wire
# corners): the default vehicle of fmpc (DESIGN.md section 8). Schema: the
# fields of fmpc::vehicle::VehicleParams (include/fmpc/vehicle/params.hpp),
# SI units. Provenance and the reasons for each value: vehicles/README.md.
# These values equal the in-class defaults of VehicleParams.

name: C-class hatchback
mass: 1412.0                       # [kg]
yaw_inertia: 1536.7                # [kg m^2]
lf: 1.06                           # CG to front axle [m]
lr: 1.85                           # CG to rear axle [m]
cg_height: 0.52                    # [m]
track_front: 1.6                   # [m]
track_rear: 1.6                    # [m]
wheel_radius: 0.325                # effective rolling radius [m]
wheel_inertia: 0.9                 # spin inertia per wheel [kg m^2]
roll_stiffness_front: 0.55         # front share of the roll stiffness [-]
load_transfer_time_constant: 0.01  # lag of the quasi-static load transfer [s]
air_density: 1.205                 # [kg/m^3], 20 degC at sea level
drag_area: 0.66                    # C_d A = 0.30 * 2.2 m^2 [m^2]
rolling_resistance: 0.012          # [-]

steer_front:
  steered: true
  time_constant: 0.03              # [s]
  rate_max: 2.0                    # [rad/s]
  angle_max: 0.5235987755982988    # 30 deg [rad]
steer_rear:
  steered: true
  time_constant: 0.03
  rate_max: 2.0
  angle_max: 0.5235987755982988

torque_front:
  driven: true
  time_constant: 0.02              # [s]
  rate_max: 20000.0                # [N m/s]
  drive_torque_max: 1000.0         # in-wheel motor peak torque [N m]
  drive_power_max: 50000.0         # in-wheel motor peak power [W]
  brake_torque_max: 1500.0         # [N m]
  brake_fade_speed: 5.0            # [rad/s]
torque_rear:
  driven: true
  time_constant: 0.02
  rate_max: 20000.0
  drive_torque_max: 1000.0
  drive_power_max: 50000.0
  brake_torque_max: 1500.0
  brake_fade_speed: 5.0

slip:
  v_low_long: 8.0                  # slip-ratio denominator floor [m/s]
  v_low_lat: 1.0                   # slip-angle denominator floor [m/s]
  rolling_speed: 0.1               # rolling-resistance sign scale [m/s]

tyre:
  model: magic_formula             # magic_formula | brush
  mu_nominal: 1.0                  # lambda_mu = road mu / mu_nominal
  # PAC2002 subset of CommonRoad's parameters_tire.yaml (BSD-3-Clause, see
  # README.md), with r_hx1, r_by3, r_vy1, r_vy3, p_hx1, p_vx1, r_hy1 set to 0
  # (mirror-symmetric, no force at zero slip).
  magic_formula:
    p_cx1: 1.6411
    p_dx1: 1.1739
    p_dx3: 0.0
    p_ex1: 0.46403
    p_kx1: 22.303
    p_hx1: 0.0                     # file: 0.0012297
    p_vx1: 0.0                     # file: -8.8098e-06
    r_bx1: 13.276
    r_bx2: -13.778
    r_cx1: 1.2568
    r_ex1: 0.65225
    r_hx1: 0.0                     # file: 0.0050722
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
    r_by3: 0.0                     # file: -0.027856
    r_cy1: 1.0719
    r_ey1: -0.27572
    r_hy1: 0.0                     # file: 5.7448e-06
    r_vy1: 0.0                     # file: -0.027825
    r_vy3: 0.0                     # file: -0.27568
    r_vy4: 12.12
    r_vy5: 1.9
    r_vy6: -10.704
  # Brush model fitted to the Magic Formula at 4000 N (same slip stiffnesses,
  # mu = p_dy1); used when model is brush, and by the control allocation.
  brush:
    cx: 89212.0                    # p_kx1 * fz0 [N]
    cy: 87680.0                    # -p_ky1 * fz0 [N/rad]
    fz0: 4000.0                    # [N]
    load_exponent: 1.0             # stiffness proportional to load
    mu: 1.0489                     # [-]
