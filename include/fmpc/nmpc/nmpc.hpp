// The nonlinear MPC reference `nmpc` (docs/theory.md §11): the LTV MPC's
// problem without its linearisation, solved to convergence every sample.
//
//   min  Σ_{i=1..Hp} ½ xᵢᵀQxᵢ + Σ_{i∈I} ½ (u_{b(i)} − u*ᵢ)ᵀR(u_{b(i)} − u*ᵢ) + Σ_f ρ ξ_f
//   s.t. x_{i+1} = Φ(x_i, u_{b(i)}; s_i),   i = 0..Hp−1,  x_0 measured
//        lo_{f,i} − ξ_f ≤ g_f(x_i) ≤ hi_{f,i} + ξ_f,  ξ_f ≥ 0   (the LTV's soft families,
//                                       |v_y|, |γ| backed off by controller.limits.margin)
//        the LTV's force limits on u_0..u_{Hc−1} (controller.limits.forces)
//
// with the common cost (control/common_cost.hpp), b(i) = min(i, Hc−1)
// (input blocking, the same horizon options), and Φ one sample of the full
// kinodynamic model (3)-(7) (v_x consistent with the state) by RK4 with
// kRk4Substeps substeps, the reference held at s_i within a sample like the
// LTV MPC's. The stations s_i follow s_{i+1} = s_i + T_s(ṽ_i + v_r(s_i))
// along the warm start (the previous solution shifted one sample; first
// sample: a roll-out under u*), as the LTV MPC's do (design choice: the
// stations are not decision variables, so the reference enters as data).
// Multiple shooting: the decision vector is [x_1..x_Hp, u_0..u_{Hc−1}, ξ].
// IPOPT (interior point, MUMPS) with exact first and second derivatives of Φ
// from nested ceres::Jet forward-mode automatic differentiation.
//
// It is a reference, not a real-time controller: Step allocates (inside
// IPOPT) and takes milliseconds. It never throws out of Step: a failed solve
// applies the warm start's first move (the previous solution shifted) and says
// so. With controller.offset_free (as the LTV MPC): the input disturbance
// d̂ (F_x, F_y, M_z) is estimated from the one-sample residual of Φ with the
// LTV MPC's gain (control::OffsetFreeGain), Φ sees u + d̂ and the input cost
// targets u* − d̂. Not modelled (unlike the LTV MPC): delay compensation, the
// lag model and the soft force-rate rows.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "fmpc/control/common_cost.hpp"
#include "fmpc/control/controller.hpp"
#include "fmpc/control/force_limits.hpp"
#include "fmpc/control/options.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/model/tracking_model.hpp"

namespace fmpc::nmpc {

/// IPOPT's tolerance (`tol`, scaled NLP error) and iteration cap: the
/// reference is solved to convergence.
inline constexpr double kTolerance = 1e-8;
inline constexpr int kMaxIterations = 500;
/// RK4 substeps per sample of the shooting map Φ (the LTV MPC's roll-out uses as many).
inline constexpr int kRk4Substeps = control::kCommonRk4Substeps;

/// Φ: one sample T_s [s] of the full model (3)-(7) from x under the held
/// force u, reference ref held, by RK4 with kRk4Substeps substeps; for any
/// scalar type T (double, ceres::Jet, nested Jets).
template <class T>
Eigen::Matrix<T, 5, 1> ShootingStep(const Eigen::Matrix<T, 5, 1>& x,
                                    const Eigen::Matrix<T, 3, 1>& u,
                                    const model::ReferencePoint& ref,
                                    const model::ModelParams& params, double sample_time) {
  return model::Rk4StepOf<T>(x, u, ref, params, sample_time, kRk4Substeps);
}

/// Value, Jacobian ∂Φ/∂[x; u] (5 × 8) and the Hessian of λᵀΦ (8 × 8) at one
/// shooting interval, by nested Jets (exact up to round-off).
struct ShootingDerivatives {
  Eigen::Matrix<double, 5, 1> value;
  Eigen::Matrix<double, 5, 8> jacobian;
  Eigen::Matrix<double, 8, 8> weighted_hessian;  ///< Σ_m λ_m ∇²Φ_m (zero if λ not given)
};
[[nodiscard]] ShootingDerivatives DifferentiateShooting(const model::State& x,
                                                        const model::Input& u,
                                                        const model::ReferencePoint& ref,
                                                        const model::ModelParams& params,
                                                        double sample_time,
                                                        const Eigen::Matrix<double, 5, 1>& lambda);

/// ∂Φ/∂[x; u] (5 × 8) alone, by first-order Jets (cheaper than
/// DifferentiateShooting, the same numbers).
[[nodiscard]] Eigen::Matrix<double, 5, 8> ShootingJacobian(const model::State& x,
                                                           const model::Input& u,
                                                           const model::ReferencePoint& ref,
                                                           const model::ModelParams& params,
                                                           double sample_time);

/// ∂ẋ/∂x and ∂ẋ/∂u of (3)-(7) by automatic differentiation (Jets) of
/// model::DerivativeOf: with v_x [m/s] given (the LTV linearisation), or
/// consistent with the state (vx = nullptr). Checks model::Jacobians.
[[nodiscard]] model::ModelJacobians AutodiffJacobians(const model::State& x, const model::Input& u,
                                                      const model::ReferencePoint& ref,
                                                      const model::ModelParams& params,
                                                      const double* vx = nullptr);

/// The last solve: the optimal trajectory and how IPOPT ended.
struct NmpcSolution {
  Eigen::Matrix<double, 5, Eigen::Dynamic> states;  ///< x_0 (measured) .. x_Hp
  Eigen::Matrix3Xd inputs;                          ///< u_0 .. u_{Hc−1} [N, N, N m]
  Eigen::VectorXd slacks;                           ///< ξ_f, one per enabled family
  std::vector<model::ReferencePoint> refs;          ///< the reference at s_0 .. s_Hp
  Eigen::Matrix3Xd u_ref;                           ///< u*_i, i = 0..Hp−1
  double objective = 0.0;                           ///< the common cost of the solution
  int iterations = 0;                               ///< IPOPT iterations
  bool converged = false;                           ///< IPOPT reached kTolerance
};

class NmpcController final : public control::Controller {
 public:
  /// Throws InputError for invalid options or road_mu ≤ 0.
  NmpcController(const control::ControllerOptions& options, const model::Reference& reference,
                 double road_mu, const control::VehicleCapability& capability = {},
                 std::string name = "nmpc");
  ~NmpcController() override;
  NmpcController(const NmpcController&) = delete;
  NmpcController& operator=(const NmpcController&) = delete;

  [[nodiscard]] std::string_view name() const noexcept override;
  void Reset(const control::Measurement& m) noexcept override;
  const control::StepResult& Step(const control::Measurement& m) noexcept override;
  [[nodiscard]] const Eigen::Matrix<double, 5, Eigen::Dynamic>& predicted() const noexcept override;
  [[nodiscard]] const Eigen::VectorXd& predicted_stations() const noexcept override;
  [[nodiscard]] control::PredictionSpace prediction_space() const noexcept override {
    return control::PredictionSpace::kTracking;
  }

  /// The last solve (tests, the reference gap).
  [[nodiscard]] const NmpcSolution& solution() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Adds `nmpc` to the controller table of fmpc::control (control::RegisterController),
/// so control::MakeController and every program that calls this builds it by
/// name. Idempotent. The CLI and the Python package call it at start-up.
void RegisterNmpc();

}  // namespace fmpc::nmpc
