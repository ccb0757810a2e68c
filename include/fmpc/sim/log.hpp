// One row of the closed-loop log per allocation step (docs/outputs.md lists
// the columns). The row's fields are listed once, in VisitFields (the visitor
// style of fmpc/common/options.hpp), which drives the CSV header and values.
#pragma once

#include <array>
#include <string_view>

#include "fmpc/common/options.hpp"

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
  double stage_cost = 0;  ///< common cost of the latest MPC sample (control/common_cost.hpp)
  double cost_gap = 0;    ///< plan cost / NMPC optimum − 1 at the latest sample (reference_gap)
  int qp_iterations = 0;  ///< latest QP solve
  int mpc_step = 0;       ///< 1 where a new MPC solve happened
  std::string_view status = "open_loop";  ///< latest solve status name
  int fallback = 0;                       ///< 1 when the command is a fallback
  double dist_fy = 0, dist_mz = 0;        ///< external side force [N], yaw moment [N m]
  double road_mu = 0;                     ///< true μ under the vehicle
  double grade = 0, bank = 0;             ///< road slope [rad]

  /// The columns in CSV order, in the one visitor style of
  /// fmpc/common/options.hpp: v.Field(column, value, FieldSpec) with a double,
  /// an int or a std::string_view value (Self = LogRow or const LogRow). It
  /// drives the CSV header and values.
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("t", self.t, {.unit = "s", .doc = "time"});
    v.Field("x", self.x, {.unit = "m", .doc = "CG position X, world frame"});
    v.Field("y", self.y, {.unit = "m", .doc = "CG position Y, world frame"});
    v.Field("psi", self.psi, {.unit = "rad", .doc = "yaw angle (continuous, not wrapped)"});
    v.Field("vx", self.vx, {.unit = "m/s", .doc = "body longitudinal velocity at the CG"});
    v.Field("vy", self.vy, {.unit = "m/s", .doc = "body lateral velocity at the CG"});
    v.Field("yaw_rate", self.yaw_rate, {.unit = "rad/s", .doc = "yaw rate"});
    v.Field("ax", self.ax, {.unit = "m/s^2", .doc = "body longitudinal accelerometer at the CG"});
    v.Field("ay", self.ay, {.unit = "m/s^2", .doc = "body lateral accelerometer at the CG"});
    v.Field("s", self.s, {.unit = "m", .doc = "station of the CG's projection on the path"});
    v.Field("e", self.e, {.unit = "m", .doc = "lateral error, positive left of the path"});
    v.Field("heading_error", self.heading_error,
            {.unit = "rad", .doc = "heading error psi - psi_p - psi_pv"});
    v.Field("speed_error", self.speed_error, {.unit = "m/s", .doc = "speed error V - v_r"});
    v.Field("v_tangential", self.v_tangential,
            {.unit = "m/s", .doc = "V, speed along the path tangent"});
    v.Field("v_ref", self.v_ref, {.unit = "m/s", .doc = "reference speed v_r"});
    v.Field("psi_path", self.psi_path, {.unit = "rad", .doc = "path heading psi_p"});
    v.Field("psi_ref", self.psi_ref, {.unit = "rad", .doc = "yaw reference psi_p + psi_pv"});
    v.Field("vy_limit", self.vy_limit, {.unit = "m/s", .doc = "soft limit v_y,max"});
    v.Field("yaw_rate_limit", self.yaw_rate_limit,
            {.unit = "rad/s", .doc = "soft limit on yaw rate"});
    v.Field("fx_cmd", self.fx_cmd, {.unit = "N", .doc = "commanded global force F_x"});
    v.Field("fy_cmd", self.fy_cmd, {.unit = "N", .doc = "commanded global force F_y"});
    v.Field("mz_cmd", self.mz_cmd, {.unit = "N m", .doc = "commanded global moment M_z"});
    v.Field("fx", self.fx, {.unit = "N", .doc = "achieved resultant F_x at the CG, body frame"});
    v.Field("fy", self.fy, {.unit = "N", .doc = "achieved resultant F_y at the CG, body frame"});
    v.Field("mz", self.mz, {.unit = "N m", .doc = "achieved resultant M_z"});
    Wheels(v, kDeltaColumns, self.delta, {.unit = "rad", .doc = "road-wheel steer angle (actual)"});
    Wheels(v, kTorqueColumns, self.torque, {.unit = "N m", .doc = "wheel torque (actual)"});
    Wheels(v, kSlipRatioColumns, self.slip_ratio, {.unit = "-", .doc = "longitudinal slip"});
    Wheels(v, kSlipAngleColumns, self.slip_angle, {.unit = "rad", .doc = "slip angle"});
    Wheels(v, kFzColumns, self.fz, {.unit = "N", .doc = "vertical load"});
    Wheels(v, kFxTyreColumns, self.fx_tyre,
           {.unit = "N", .doc = "longitudinal tyre force, wheel frame"});
    Wheels(v, kFyTyreColumns, self.fy_tyre,
           {.unit = "N", .doc = "lateral tyre force, wheel frame"});
    v.Field("solve_time_us", self.solve_time_us,
            {.unit = "us", .doc = "wall time of the latest QP solve"});
    v.Field("step_time_us", self.step_time_us,
            {.unit = "us", .doc = "wall time of the latest whole MPC step"});
    v.Field("stage_cost", self.stage_cost,
            {.unit = "-",
             .doc = "common cost of the latest MPC sample: LTV weights at the measured state "
                    "and model force"});
    v.Field("cost_gap", self.cost_gap,
            {.unit = "-",
             .doc = "with controller.reference_gap: the common cost of the latest sample's plan "
                    "on the nonlinear model over the nmpc optimum from the same state, minus 1 "
                    "(else 0)"});
    v.Field("qp_iterations", self.qp_iterations,
            {.unit = "-", .doc = "iterations of the latest QP solve"});
    v.Field("mpc_step", self.mpc_step,
            {.unit = "-", .doc = "1 where a new MPC solve happened, else 0"});
    v.Field("status", self.status, {.doc = "status name of the latest solve"});
    v.Field("fallback", self.fallback,
            {.unit = "-", .doc = "1 when the command is the fallback, else 0"});
    v.Field("dist_fy", self.dist_fy,
            {.unit = "N", .doc = "external side force at the CG (disturbance), + left"});
    v.Field("dist_mz", self.dist_mz,
            {.unit = "N m", .doc = "external yaw moment (disturbance), + counter-clockwise"});
    v.Field("road_mu", self.road_mu, {.unit = "-", .doc = "true road friction under the CG"});
    v.Field("grade", self.grade, {.unit = "rad", .doc = "road grade, + uphill"});
    v.Field("bank", self.bank, {.unit = "rad", .doc = "road bank, + left side up"});
  }

 private:
  using Names = std::array<const char*, 4>;
  static constexpr Names kDeltaColumns = {"delta_fl", "delta_fr", "delta_rl", "delta_rr"};
  static constexpr Names kTorqueColumns = {"torque_fl", "torque_fr", "torque_rl", "torque_rr"};
  static constexpr Names kSlipRatioColumns = {"slip_ratio_fl", "slip_ratio_fr", "slip_ratio_rl",
                                              "slip_ratio_rr"};
  static constexpr Names kSlipAngleColumns = {"slip_angle_fl", "slip_angle_fr", "slip_angle_rl",
                                              "slip_angle_rr"};
  static constexpr Names kFzColumns = {"fz_fl", "fz_fr", "fz_rl", "fz_rr"};
  static constexpr Names kFxTyreColumns = {"fx_tyre_fl", "fx_tyre_fr", "fx_tyre_rl", "fx_tyre_rr"};
  static constexpr Names kFyTyreColumns = {"fy_tyre_fl", "fy_tyre_fr", "fy_tyre_rl", "fy_tyre_rr"};
  /// One column per wheel (FL, FR, RL, RR); W = WheelArray or const WheelArray.
  template <class V, class W>
  static void Wheels(V& v, const Names& names, W& w, const FieldSpec& spec) {
    for (std::size_t i = 0; i < 4; ++i) v.Field(names[i], w[i], spec);
  }
};

}  // namespace fmpc::sim
