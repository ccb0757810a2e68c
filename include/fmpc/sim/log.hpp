// One row of the closed-loop log per allocation step (docs/outputs.md lists
// the columns). The row's fields are listed once, in VisitColumns, which
// drives the CSV header, the CSV values and the metrics.
#pragma once

#include <array>
#include <string_view>

namespace fmpc::sim {

/// Wheel order everywhere: FL, FR, RL, RR.
using WheelArray = std::array<double, 4>;

struct LogRow {
  double t = 0;                                 ///< s
  double x = 0, y = 0, psi = 0;                 ///< m, m, rad (continuous)
  double vx = 0, vy = 0, yaw_rate = 0;          ///< body frame, m/s, rad/s
  double ax = 0, ay = 0;                        ///< accelerometer at CG, m/s²
  double s = 0, e = 0;                          ///< station, lateral error (left +), m
  double heading_error = 0, speed_error = 0;    ///< ψ̃ [rad], ṽ [m/s]
  double v_tangential = 0, v_ref = 0;           ///< V, v_r [m/s]
  double psi_path = 0, psi_ref = 0;             ///< ψ_p, ψ_p + ψ_pv [rad]
  double vy_limit = 0, yaw_rate_limit = 0;      ///< m/s, rad/s
  double fx_cmd = 0, fy_cmd = 0, mz_cmd = 0;    ///< commanded global forces
  double fx = 0, fy = 0, mz = 0;                ///< achieved resultant forces
  WheelArray delta{}, torque{};                 ///< rad, N m (actual)
  WheelArray slip_ratio{}, slip_angle{}, fz{};  ///< -, rad, N
  WheelArray fx_tyre{}, fy_tyre{};              ///< tyre forces, wheel frame [N]
  double solve_time_us = 0;                     ///< latest QP solve
  double step_time_us = 0;                      ///< latest whole MPC step
  int qp_iterations = 0;                        ///< latest QP solve
  int mpc_step = 0;                             ///< 1 where a new MPC solve happened
  std::string_view status = "open_loop";        ///< latest solve status name
  int fallback = 0;                             ///< 1 when the command is a fallback

  /// Calls v(name, value) for every column in CSV order; value is a double,
  /// an int or a std::string_view.
  template <class V>
  void VisitColumns(V&& v) const {
    v("t", t);
    v("x", x);
    v("y", y);
    v("psi", psi);
    v("vx", vx);
    v("vy", vy);
    v("yaw_rate", yaw_rate);
    v("ax", ax);
    v("ay", ay);
    v("s", s);
    v("e", e);
    v("heading_error", heading_error);
    v("speed_error", speed_error);
    v("v_tangential", v_tangential);
    v("v_ref", v_ref);
    v("psi_path", psi_path);
    v("psi_ref", psi_ref);
    v("vy_limit", vy_limit);
    v("yaw_rate_limit", yaw_rate_limit);
    v("fx_cmd", fx_cmd);
    v("fy_cmd", fy_cmd);
    v("mz_cmd", mz_cmd);
    v("fx", fx);
    v("fy", fy);
    v("mz", mz);
    Wheels(v, kDeltaColumns, delta);
    Wheels(v, kTorqueColumns, torque);
    Wheels(v, kSlipRatioColumns, slip_ratio);
    Wheels(v, kSlipAngleColumns, slip_angle);
    Wheels(v, kFzColumns, fz);
    Wheels(v, kFxTyreColumns, fx_tyre);
    Wheels(v, kFyTyreColumns, fy_tyre);
    v("solve_time_us", solve_time_us);
    v("step_time_us", step_time_us);
    v("qp_iterations", qp_iterations);
    v("mpc_step", mpc_step);
    v("status", status);
    v("fallback", fallback);
  }

 private:
  using Names = std::array<std::string_view, 4>;
  static constexpr Names kDeltaColumns = {"delta_fl", "delta_fr", "delta_rl", "delta_rr"};
  static constexpr Names kTorqueColumns = {"torque_fl", "torque_fr", "torque_rl", "torque_rr"};
  static constexpr Names kSlipRatioColumns = {"slip_ratio_fl", "slip_ratio_fr", "slip_ratio_rl",
                                              "slip_ratio_rr"};
  static constexpr Names kSlipAngleColumns = {"slip_angle_fl", "slip_angle_fr", "slip_angle_rl",
                                              "slip_angle_rr"};
  static constexpr Names kFzColumns = {"fz_fl", "fz_fr", "fz_rl", "fz_rr"};
  static constexpr Names kFxTyreColumns = {"fx_tyre_fl", "fx_tyre_fr", "fx_tyre_rl", "fx_tyre_rr"};
  static constexpr Names kFyTyreColumns = {"fy_tyre_fl", "fy_tyre_fr", "fy_tyre_rl", "fy_tyre_rr"};
  template <class V>
  static void Wheels(V& v, const Names& names, const WheelArray& w) {
    for (std::size_t i = 0; i < 4; ++i) v(names[i], w[i]);
  }
};

}  // namespace fmpc::sim
