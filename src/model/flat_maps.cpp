#include "fmpc/model/flat_maps.hpp"

#include <cmath>
#include <numbers>

#include "path_frame.hpp"

namespace fmpc::model {

using internal::ConsistentEdot;
using internal::MakePathFrame;
using internal::PathFrame;

namespace {

/// The reflection M(θ) = [[sin θ, cos θ], [cos θ, −sin θ]] (its own inverse)
/// applied to (p, q): it maps body-frame components to (normal, tangential)
/// ones and back.
struct Pair {
  double first;
  double second;
};
Pair Reflect(const PathFrame& f, double p, double q) noexcept {
  return {f.sin_theta * p + f.cos_theta * q, f.cos_theta * p - f.sin_theta * q};
}

}  // namespace

double WrapAngle(double angle) noexcept {
  constexpr double kPi = std::numbers::pi;
  double r = std::remainder(angle, 2.0 * kPi);  // in [−π, π]
  if (r <= -kPi) r += 2.0 * kPi;
  return r;
}

BodyMeasurement MeasurementFromState(const State& x, const ReferencePoint& ref) noexcept {
  BodyMeasurement m;
  m.x = ref.x - x.e() * std::sin(ref.psi_p);
  m.y = ref.y + x.e() * std::cos(ref.psi_p);
  m.psi = ref.psi_p + ref.psi_pv + x.psi();
  m.vx = ConsistentVx(x, ref);
  m.vy = x.vy();
  m.yaw_rate = x.gamma();
  return m;
}

TrackingStates FromMeasurement(const BodyMeasurement& measurement, const PathProjection& projection,
                               const ReferencePoint& ref) noexcept {
  const double psi_tilde = WrapAngle(measurement.psi - projection.psi_p - ref.psi_pv);
  const PathFrame f = MakePathFrame(psi_tilde, 0.0, ref);
  const Pair normal_tangential = Reflect(f, measurement.vx, measurement.vy);  // (ė, V)
  const double e_dot = normal_tangential.first;
  const double speed = normal_tangential.second;
  const double v_tilde = speed - ref.v;
  TrackingStates out;
  out.x << projection.e, psi_tilde, v_tilde, measurement.vy, measurement.yaw_rate;
  out.xp << projection.e, e_dot, psi_tilde,
      measurement.yaw_rate - (ref.kappa + ref.dpsi_pv) * speed, v_tilde;
  return out;
}

FlatState StateToFlat(const State& x, const ReferencePoint& ref) noexcept {
  const PathFrame f = MakePathFrame(x.psi(), x.v(), ref);
  FlatState xp;
  xp << x.e(), ConsistentEdot(f, x.vy()), x.psi(), x.gamma() - (ref.kappa + ref.dpsi_pv) * f.speed,
      x.v();
  return xp;
}

State FlatToState(const FlatState& xp, const ReferencePoint& ref) noexcept {
  const PathFrame f = MakePathFrame(xp.psi(), xp.v(), ref);
  State x;
  x << xp.e(), xp.psi(), xp.v(),
      xp.de() * f.cos_theta - f.speed * f.sin_theta,    // (12)
      xp.dpsi() + (ref.kappa + ref.dpsi_pv) * f.speed;  // (11)
  return x;
}

FlatInput InputToFlat(const FlatState& xp, const Input& u, const ReferencePoint& ref,
                      const ModelParams& params) noexcept {
  const PathFrame f = MakePathFrame(xp.psi(), xp.v(), ref);
  const double v = f.speed;
  const double e_dot = xp.de();
  // a = ë + κ V², b = ṽ̇ − κ V ė + v_r' V: the accelerations (normal, tangential).
  const Pair ab = Reflect(f, u.fx() / params.mass, u.fy() / params.mass);
  const double e_ddot = ab.first - ref.kappa * v * v;                         // (13)
  const double v_tilde_dot = ab.second + ref.kappa * v * e_dot - ref.dv * v;  // (5)
  const double psi_ddot = u.mz() / params.yaw_inertia - (ref.dkappa + ref.ddpsi_pv) * v * v -
                          (ref.kappa + ref.dpsi_pv) * (v_tilde_dot + ref.dv * v);  // (14)
  return FlatInput(e_ddot, psi_ddot, v_tilde_dot);
}

Input FlatToInput(const FlatState& xp, const FlatInput& nu, const ReferencePoint& ref,
                  const ModelParams& params) noexcept {
  const PathFrame f = MakePathFrame(xp.psi(), xp.v(), ref);
  const double v = f.speed;
  const double a = nu.dde() + ref.kappa * v * v;
  const double b = nu.dv() - ref.kappa * v * xp.de() + ref.dv * v;
  const Pair force_per_mass = Reflect(f, a, b);  // (15), (16)
  const double mz =
      params.yaw_inertia * (nu.ddpsi() + (ref.dkappa + ref.ddpsi_pv) * v * v +
                            (ref.kappa + ref.dpsi_pv) * (nu.dv() + ref.dv * v));  // (17)
  return Input(params.mass * force_per_mass.first, params.mass * force_per_mass.second, mz);
}

Input ReferenceInput(const ReferencePoint& ref, const ModelParams& params) noexcept {
  return FlatToInput(FlatState::Zero(), FlatInput::Zero(), ref, params);
}

FlatRow LateralVelocityRow(const FlatState& xp, const ReferencePoint& ref) noexcept {
  const PathFrame f = MakePathFrame(xp.psi(), xp.v(), ref);
  const double e_dot = xp.de();
  FlatRow row;
  row.value = e_dot * f.cos_theta - f.speed * f.sin_theta;
  row.gradient << 0.0, f.cos_theta, -e_dot * f.sin_theta - f.speed * f.cos_theta, 0.0, -f.sin_theta;
  return row;
}

FlatRow YawRateRow(const FlatState& xp, const ReferencePoint& ref) noexcept {
  const double k = ref.kappa + ref.dpsi_pv;
  FlatRow row;
  row.value = xp.dpsi() + k * (xp.v() + ref.v);
  row.gradient << 0.0, 0.0, 0.0, 1.0, k;
  return row;
}

}  // namespace fmpc::model
