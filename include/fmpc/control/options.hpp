// Options of the two MPCs (DESIGN.md §5, §6): horizon, soft limits, weights.
// Defaults are the paper's tuning (§V).
#pragma once

#include <span>

#include "fmpc/common/options.hpp"
#include "fmpc/control/discretize.hpp"
#include "fmpc/control/horizon.hpp"
#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::control {

/// Soft constraints (one L1-penalised slack per family, shared over the
/// horizon) and their limits, evaluated with the measured v_x and road μ:
///   |v_y| ≤ vy_factor · v_x μ g,   |γ| ≤ yaw_rate_factor · μ g / v_x.
struct LimitOptions {
  bool lateral_velocity = true;   ///< the |v_y| family
  bool yaw_rate = true;           ///< the |γ| family
  double vy_factor = 0.02;        ///< [s²/m]: v_y,max = factor v_x μ g (as printed in the paper)
  double yaw_rate_factor = 0.85;  ///< [-]: γ_max = factor μ g / v_x
  double slack_penalty = 1e6;     ///< exact L1 penalty ρ per family
  double min_speed = 1.0;         ///< v_x floor in the limits [m/s] (γ_max stays finite)
  /// Optional soft bounds on |e|, |ψ̃|, |ṽ| (the third line of paper (27),
  /// not defined there); 0 = off (the default).
  double max_lateral_error = 0.0;  ///< [m]
  double max_heading_error = 0.0;  ///< [rad]
  double max_speed_error = 0.0;    ///< [m/s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("lateral_velocity", self.lateral_velocity, {.doc = "soft limit on |v_y|"});
    v.Field("yaw_rate", self.yaw_rate, {.doc = "soft limit on |yaw rate|"});
    v.Field("vy_factor", self.vy_factor,
            {.unit = "s^2/m", .doc = "v_y,max = vy_factor * v_x * mu * g", .min = 0.0, .max = 1.0});
    v.Field("yaw_rate_factor", self.yaw_rate_factor,
            {.unit = "-", .doc = "yaw_rate_max = factor * mu * g / v_x", .min = 0.0, .max = 5.0});
    v.Field("slack_penalty", self.slack_penalty,
            {.unit = "-", .doc = "L1 penalty on each slack", .min = 0.0, .max = 1e12});
    v.Field("min_speed", self.min_speed,
            {.unit = "m/s", .doc = "v_x floor used in the limits", .min = 0.1, .max = 50.0});
    v.Field("max_lateral_error", self.max_lateral_error,
            {.unit = "m", .doc = "soft bound on |e| (0 = off)", .min = 0.0});
    v.Field("max_heading_error", self.max_heading_error,
            {.unit = "rad", .doc = "soft bound on |heading error| (0 = off)", .min = 0.0});
    v.Field("max_speed_error", self.max_speed_error,
            {.unit = "m/s", .doc = "soft bound on |speed error| (0 = off)", .min = 0.0});
  }
};

/// How the FMPC's flat input is turned into forces between MPC samples.
enum class FlatApplication {
  kContinuous,  ///< ν held, (15)-(17) re-evaluated at the allocation rate (exact linearisation)
  kHeld,        ///< forces from (15)-(17) at the sample, held for T_s (the paper)
};
inline constexpr ChoiceName<FlatApplication> kFlatApplicationNames[] = {
    {"continuous", FlatApplication::kContinuous}, {"held", FlatApplication::kHeld}};

struct FmpcOptions {
  double q_e = 34.08;    ///< weight on e² [1/m²]
  double q_psi = 96.15;  ///< weight on ψ̃² [1/rad²]
  double q_v = 40.73;    ///< weight on ṽ² [s²/m²]
  double r_e = 1.46;     ///< weight on ν_e² [s⁴/m²]
  double r_psi = 9.13;   ///< weight on ν_ψ² [s⁴/rad²]
  double r_v = 4.07;     ///< weight on ν_v² [s⁴/m²]
  /// Set by the caller (in scenarios: by the controller kind, `fmpc` or
  /// `fmpc_held`), so it is not a scenario key.
  FlatApplication application = FlatApplication::kContinuous;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("q_e", self.q_e, {.unit = "1/m^2", .doc = "lateral error weight", .min = 0.0});
    v.Field("q_psi", self.q_psi, {.unit = "1/rad^2", .doc = "heading error weight", .min = 0.0});
    v.Field("q_v", self.q_v, {.unit = "s^2/m^2", .doc = "speed error weight", .min = 0.0});
    v.Field("r_e", self.r_e, {.unit = "s^4/m^2", .doc = "flat input weight (e)", .min = 1e-12});
    v.Field("r_psi", self.r_psi,
            {.unit = "s^4/rad^2", .doc = "flat input weight (psi)", .min = 1e-12});
    v.Field("r_v", self.r_v, {.unit = "s^4/m^2", .doc = "flat input weight (v)", .min = 1e-12});
  }
};

struct LtvOptions {
  double q_e = 10225.0;    ///< [1/m²]
  double q_psi = 28846.0;  ///< [1/rad²]
  double q_v = 12220.0;    ///< [s²/m²]
  double r_fx = 3.41e-4;   ///< weight on (F_x − F_x*)² [1/N²]
  double r_fy = 2.13e-4;   ///< [1/N²]
  double r_mz = 4.5e-3;    ///< [1/(N m)²]
  Discretization discretization = Discretization::kExact;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    static constexpr ChoiceName<Discretization> kNames[] = {{"exact", Discretization::kExact},
                                                            {"euler", Discretization::kEuler}};
    v.Field("q_e", self.q_e, {.unit = "1/m^2", .doc = "lateral error weight", .min = 0.0});
    v.Field("q_psi", self.q_psi, {.unit = "1/rad^2", .doc = "heading error weight", .min = 0.0});
    v.Field("q_v", self.q_v, {.unit = "s^2/m^2", .doc = "speed error weight", .min = 0.0});
    v.Field("r_fx", self.r_fx, {.unit = "1/N^2", .doc = "F_x deviation weight", .min = 1e-15});
    v.Field("r_fy", self.r_fy, {.unit = "1/N^2", .doc = "F_y deviation weight", .min = 1e-15});
    v.Field("r_mz", self.r_mz, {.unit = "1/(N m)^2", .doc = "M_z deviation weight", .min = 1e-15});
    v.Choice("discretization", self.discretization,
             std::span<const ChoiceName<Discretization>>(kNames),
             {.doc = "ZOH of the linearised model: exact, or forward Euler"});
  }
};

/// Everything a controller is built from (one section `controller:` of a scenario).
struct ControllerOptions {
  double mu_estimate = 0.0;  ///< μ the controller, MPC limits and allocation assume; 0: road.mu
  HorizonOptions horizon;
  LimitOptions limits;
  FmpcOptions fmpc;
  LtvOptions ltv;
  qp::QpSettings qp;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mu_estimate", self.mu_estimate,
            {.unit = "-",
             .doc = "friction the controller, MPC limits and allocation assume (0: road.mu)",
             .min = 0.0,
             .max = 2.0});
    v.Section("horizon", self.horizon);
    v.Section("limits", self.limits);
    v.Section("fmpc", self.fmpc);
    v.Section("ltv", self.ltv);
    v.Section("qp", self.qp);
  }
};

}  // namespace fmpc::control
