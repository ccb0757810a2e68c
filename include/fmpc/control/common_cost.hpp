// The common cost: the LTV MPC's cost (DESIGN.md §6, docs/theory.md §5.2
// and §11) as a function of a state/input trajectory, so that every
// controller is judged by one number and the NMPC (fmpc::nmpc) minimises
// exactly it:
//
//   tracking stage   ½ (q_e e² + q_ψ ψ̃² + q_v ṽ²)                  at x_i
//   input stage      ½ Σ_k r_k (u_k − u*_k)²                        at u_i
//   soft limits      ρ Σ_f ξ_f,  ξ_f ≥ |g_f(x_i)| − lim_f for every i
//
// with the LTV MPC's weights (controller.ltv.q_*, r_*) and slack penalty
// (controller.limits.slack_penalty). u*_i are the reference forces (15)-(17)
// at zero error. The stage functions are templates so that the NMPC
// differentiates the same code with automatic differentiation.
#pragma once

#include <Eigen/Core>
#include <array>

#include "fmpc/control/options.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::control {

/// RK4 substeps per sample where the full model is rolled out under the
/// common cost (PlanCost; the NMPC's shooting map uses as many).
inline constexpr int kCommonRk4Substeps = 4;

struct CommonCostWeights {
  Eigen::Vector3d q = Eigen::Vector3d::Zero();  ///< on e², ψ̃², ṽ² [1/m², 1/rad², s²/m²]
  Eigen::Vector3d r = Eigen::Vector3d::Zero();  ///< on (F_x, F_y, M_z − u*)² [1/N², 1/N², 1/(N m)²]
  double slack_penalty = 0.0;                   ///< ρ per unit of limit violation
};

/// The weights of the common cost: the LTV MPC's of `options`.
[[nodiscard]] CommonCostWeights CommonWeights(const ControllerOptions& options) noexcept;

/// ½ (q_e e² + q_ψ ψ̃² + q_v ṽ²) of a tracking state x = [e, ψ̃, ṽ, v_y, γ].
template <class T>
T TrackingStageCost(const CommonCostWeights& w, const Eigen::Matrix<T, 5, 1>& x) {
  using model::State;
  const auto c = [](double v) { return model::ScalarOf<T>::Of(v); };
  const T& e = x(State::kE);
  const T& psi = x(State::kPsi);
  const T& v = x(State::kV);
  return (e * e * c(w.q(0)) + psi * psi * c(w.q(1)) + v * v * c(w.q(2))) * c(0.5);
}

/// ½ Σ_k r_k (u_k − u*_k)² of an input u = [F_x, F_y, M_z] against u*.
template <class T>
T InputStageCost(const CommonCostWeights& w, const Eigen::Matrix<T, 3, 1>& u,
                 const model::Input& u_ref) {
  const auto c = [](double v) { return model::ScalarOf<T>::Of(v); };
  T sum = c(0.0);
  for (int k = 0; k < 3; ++k) {
    const T d = u(k) - c(u_ref(k));
    sum += d * d * c(w.r(k));
  }
  return sum * c(0.5);
}

/// One closed-loop sample's common cost: the tracking and input stages at
/// the measured state x and the applied model force u (without the
/// resistance feedforward) against u*, plus ρ times the violations
/// max(0, |v_y| − v_y,max) and max(0, |γ| − γ_max) (limits = {v_y,max, γ_max}).
[[nodiscard]] double ClosedLoopStageCost(const CommonCostWeights& w, const model::State& x,
                                         const model::Input& u, const model::Input& u_ref,
                                         const std::array<double, 2>& limits) noexcept;

/// The common cost J (docs/theory.md §11.1) of a plan: the forces `forces`
/// (3 × H_p, u_0..u_{Hp−1}) applied to the full model (3)-(7) from x0 at the
/// reference point ref0 over H_p samples of `options.horizon` (RK4,
/// kCommonRk4Substeps per sample, the reference held within a sample),
/// stations s_{i+1} = s_i + T_s (ṽ_i + v_r(s_i)), the input stages of
/// `options.horizon.input_cost`, and one slack per enabled v_y / γ family:
/// its largest violation over i = 1..H_p of the limits at v_x [m/s] and μ.
[[nodiscard]] double PlanCost(const ControllerOptions& options, const model::Reference& reference,
                              double mu, const model::State& x0, const model::ReferencePoint& ref0,
                              double vx, const Eigen::Matrix3Xd& forces);

}  // namespace fmpc::control
