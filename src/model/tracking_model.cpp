#include "fmpc/model/tracking_model.hpp"

#include "path_frame.hpp"

namespace fmpc::model {

using internal::FlooredCos;
using internal::MakePathFrame;
using internal::PathFrame;

double ConsistentVx(const State& x, const ReferencePoint& ref) noexcept {
  const PathFrame f = MakePathFrame(x.psi(), x.v(), ref);
  return (f.speed + x.vy() * f.sin_theta) / FlooredCos(f.cos_theta);
}

double StationRate(const State& x, const ReferencePoint& ref) noexcept { return x.v() + ref.v; }

State Derivative(const State& x, const Input& u, const ReferencePoint& ref,
                 const ModelParams& params) noexcept {
  return Derivative(x, u, ref, params, ConsistentVx(x, ref));
}

State Derivative(const State& x, const Input& u, const ReferencePoint& ref,
                 const ModelParams& params, double vx) noexcept {
  return DerivativeOf<double>(x, u, ref, params, vx);
}

ModelJacobians Jacobians(const State& x, const Input& u, const ReferencePoint& ref,
                         const ModelParams& params, double vx) noexcept {
  const PathFrame f = MakePathFrame(x.psi(), x.v(), ref);
  const double s = f.sin_theta;
  const double c = f.cos_theta;
  const double e_dot = vx * s + x.vy() * c;
  const double de_dot_dpsi = vx * c - x.vy() * s;  // ∂(3)/∂ψ̃ (= V when v_x is consistent)
  const double ax = u.fx() / params.mass;
  const double ay = u.fy() / params.mass;

  ModelJacobians j;
  j.df_dx.setZero();
  j.df_dx(State::kE, State::kPsi) = de_dot_dpsi;
  j.df_dx(State::kE, State::kVy) = c;
  j.df_dx(State::kPsi, State::kV) = -(ref.kappa + ref.dpsi_pv);
  j.df_dx(State::kPsi, State::kGamma) = 1.0;
  j.df_dx(State::kV, State::kPsi) = -ax * s - ay * c + ref.kappa * f.speed * de_dot_dpsi;
  j.df_dx(State::kV, State::kV) = ref.kappa * e_dot - ref.dv;
  j.df_dx(State::kV, State::kVy) = ref.kappa * f.speed * c;
  j.df_dx(State::kVy, State::kGamma) = -vx;

  j.df_du.setZero();
  j.df_du(State::kV, Input::kFx) = c / params.mass;
  j.df_du(State::kV, Input::kFy) = -s / params.mass;
  j.df_du(State::kVy, Input::kFy) = 1.0 / params.mass;
  j.df_du(State::kGamma, Input::kMz) = 1.0 / params.yaw_inertia;
  return j;
}

ModelJacobians Jacobians(const State& x, const Input& u, const ReferencePoint& ref,
                         const ModelParams& params) noexcept {
  const PathFrame f = MakePathFrame(x.psi(), x.v(), ref);
  const double s = f.sin_theta;
  const double c = FlooredCos(f.cos_theta);
  const double vx = (f.speed + x.vy() * s) / c;
  const double e_dot = (x.vy() + f.speed * s) / c;
  ModelJacobians j = Jacobians(x, u, ref, params, vx);
  // Chain rule through v_x(x) = (V + v_y sin θ) / cos θ.
  Eigen::Matrix<double, 5, 1> df_dvx;
  df_dvx << s, 0.0, ref.kappa * f.speed * s, -x.gamma(), 0.0;
  Eigen::Matrix<double, 1, 5> dvx_dx;
  dvx_dx << 0.0, e_dot / c, 1.0 / c, s / c, 0.0;
  j.df_dx.noalias() += df_dvx * dvx_dx;
  return j;
}

}  // namespace fmpc::model
