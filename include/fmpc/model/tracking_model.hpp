// Kinodynamic tracking model, paper (3)-(7) (DESIGN.md §4, docs/theory.md §4.1).
//
// With θ = ψ̃ + ψ_pv(s) (heading relative to the path tangent), V = ṽ + v_r(s)
// (speed along the tangent) and ṡ = V (paper's assumption e ≪ 1/κ):
//
//   ė   = v_x sin θ + v_y cos θ                                   (3)
//   ψ̃̇   = γ − (κ + ψ_pv') V                                       (4)
//   ṽ̇   = F_x/m cos θ − F_y/m sin θ + κ V ė − v_r' V              (5)
//   v̇_y = F_y/m − v_x γ                                           (6)
//   γ̇   = M_z / I_z                                               (7)
//
// v_x is either the value consistent with the state, from the reflection
// identity [ė; V] = [[sin θ, cos θ], [cos θ, −sin θ]] [v_x; v_y] solved for
// the unknowns (v_x, ė) given (V, v_y):
//
//   v_x = (V + v_y sin θ) / cos θ,     ė = (v_y + V sin θ) / cos θ,
//
// or a measured constant (the LTV MPC, DESIGN §6). The model is singular at
// cos θ = 0 (vehicle across the path); |cos θ| is floored at
// kMinAbsCosHeading there so that the result stays finite.
//
// Reference quantities are read from `ref` (sideslip fields as filled by
// WithSideslip); params.mass and params.yaw_inertia are used. All functions
// are noexcept and allocation-free.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "fmpc/model/types.hpp"

namespace fmpc::model {

/// Floor on |cos θ| where the model divides by it (θ = ±90°, a vehicle across
/// its path, is outside the model's domain).
inline constexpr double kMinAbsCosHeading = 1e-6;

/// v_x [m/s] consistent with the state: (V + v_y sin θ) / cos θ.
[[nodiscard]] double ConsistentVx(const State& x, const ReferencePoint& ref) noexcept;

/// ṡ = V = ṽ + v_r(s) [m/s].
[[nodiscard]] double StationRate(const State& x, const ReferencePoint& ref) noexcept;

/// ẋ of (3)-(7) with v_x = ConsistentVx(x, ref) (the full nonlinear model).
[[nodiscard]] State Derivative(const State& x, const Input& u, const ReferencePoint& ref,
                               const ModelParams& params) noexcept;

/// ẋ of (3)-(7) with v_x [m/s] given (measured, held constant: the LTV model).
[[nodiscard]] State Derivative(const State& x, const Input& u, const ReferencePoint& ref,
                               const ModelParams& params, double vx) noexcept;

/// A double as a constant of scalar type T (double, or an automatic-
/// differentiation number such as ceres::Jet, whose constructor from a double
/// is explicit and which fmpc::nmpc nests for second derivatives: it
/// specialises ScalarOf for nested Jets).
template <class T>
struct ScalarOf {
  static T Of(double v) { return T(v); }
};

/// ẋ of (3)-(7) for any scalar type T, with v_x given: the one implementation
/// of the model (Derivative() is this with T = double; fmpc::nmpc
/// differentiates it with Jets). Reference and parameters are constants.
template <class T>
Eigen::Matrix<T, 5, 1> DerivativeOf(const Eigen::Matrix<T, 5, 1>& x,
                                    const Eigen::Matrix<T, 3, 1>& u, const ReferencePoint& ref,
                                    const ModelParams& params, const T& vx) {
  using std::cos;
  using std::sin;
  const auto c = [](double v) { return ScalarOf<T>::Of(v); };
  const T theta = x(State::kPsi) + c(ref.psi_pv);
  const T sin_theta = sin(theta);
  const T cos_theta = cos(theta);
  const T speed = x(State::kV) + c(ref.v);                     // V
  const T e_dot = vx * sin_theta + x(State::kVy) * cos_theta;  // (3)
  const T ax = u(Input::kFx) / c(params.mass);
  const T ay = u(Input::kFy) / c(params.mass);
  Eigen::Matrix<T, 5, 1> dx;
  dx(State::kE) = e_dot;
  dx(State::kPsi) = x(State::kGamma) - c(ref.kappa + ref.dpsi_pv) * speed;  // (4)
  dx(State::kV) =
      ax * cos_theta - ay * sin_theta + c(ref.kappa) * speed * e_dot - c(ref.dv) * speed;  // (5)
  dx(State::kVy) = ay - vx * x(State::kGamma);                                             // (6)
  dx(State::kGamma) = u(Input::kMz) / c(params.yaw_inertia);                               // (7)
  return dx;
}

/// v_x consistent with the state, (V + v_y sin θ) / cos θ (|cos θ| floored
/// at kMinAbsCosHeading), for any scalar type T.
template <class T>
T ConsistentVxOf(const Eigen::Matrix<T, 5, 1>& x, const ReferencePoint& ref) {
  using std::abs;
  using std::cos;
  using std::sin;
  const auto c = [](double v) { return ScalarOf<T>::Of(v); };
  const T theta = x(State::kPsi) + c(ref.psi_pv);
  T cos_theta = cos(theta);
  if (!(abs(cos_theta) >= c(kMinAbsCosHeading))) {
    cos_theta = cos_theta < c(0.0) ? c(-kMinAbsCosHeading) : c(kMinAbsCosHeading);
  }
  return (x(State::kV) + c(ref.v) + x(State::kVy) * sin(theta)) / cos_theta;
}

/// ẋ of the full model (v_x = ConsistentVxOf) for any scalar type T.
template <class T>
Eigen::Matrix<T, 5, 1> DerivativeOf(const Eigen::Matrix<T, 5, 1>& x,
                                    const Eigen::Matrix<T, 3, 1>& u, const ReferencePoint& ref,
                                    const ModelParams& params) {
  return DerivativeOf<T>(x, u, ref, params, ConsistentVxOf<T>(x, ref));
}

/// One step of duration `duration` [s] of the full model from x under the
/// held force u, reference ref held, by `substeps` RK4 substeps, for any
/// scalar type T (the NMPC's shooting map, the reference gap's roll-out).
template <class T>
Eigen::Matrix<T, 5, 1> Rk4StepOf(const Eigen::Matrix<T, 5, 1>& x, const Eigen::Matrix<T, 3, 1>& u,
                                 const ReferencePoint& ref, const ModelParams& params,
                                 double duration, int substeps) {
  using Vec = Eigen::Matrix<T, 5, 1>;
  const auto c = [](double v) { return ScalarOf<T>::Of(v); };
  const T h = c(duration / substeps);
  const T half = c(0.5), sixth = c(1.0 / 6.0), two = c(2.0);
  Vec xs = x;
  for (int k = 0; k < substeps; ++k) {
    const Vec k1 = DerivativeOf<T>(xs, u, ref, params);
    const Vec k2 = DerivativeOf<T>(Vec(xs + k1 * (half * h)), u, ref, params);
    const Vec k3 = DerivativeOf<T>(Vec(xs + k2 * (half * h)), u, ref, params);
    const Vec k4 = DerivativeOf<T>(Vec(xs + k3 * h), u, ref, params);
    xs += (k1 + k2 * two + k3 * two + k4) * (h * sixth);
  }
  return xs;
}

/// Jacobians of ẋ = f(x, u) at fixed station s.
struct ModelJacobians {
  Eigen::Matrix<double, 5, 5> df_dx;  ///< ∂ẋ/∂x, rows and columns in State order
  Eigen::Matrix<double, 5, 3> df_du;  ///< ∂ẋ/∂u, rows in State order, columns in Input order
};

/// Analytic Jacobians with v_x [m/s] held constant (the LTV linearisation).
[[nodiscard]] ModelJacobians Jacobians(const State& x, const Input& u, const ReferencePoint& ref,
                                       const ModelParams& params, double vx) noexcept;

/// Analytic Jacobians of the full model, v_x = ConsistentVx(x, ref) varying
/// with x (chain rule through v_x).
[[nodiscard]] ModelJacobians Jacobians(const State& x, const Input& u, const ReferencePoint& ref,
                                       const ModelParams& params) noexcept;

}  // namespace fmpc::model
