// The two MPCs of the paper on one shared implementation (DESIGN.md §5, §6).
//
// MpcController holds everything they share: locating the measurement, the
// limits, the predicted stations s_{i+1} = s_i + T_s (ṽ_i + v_r(s_i)) along
// the previous prediction (shifted one sample), the condensed QP (Horizon),
// the soft-constraint families, the solve, the fallback and the predicted
// trajectory. The two subclasses supply only what differs:
//
//  FmpcController — prediction model: the exact ZOH Brunovsky model of the
//    flat state x_p = [e, ė, ψ̃, ψ̃̇, ṽ] (constant, so H is built and factorised
//    once at construction); input: the flat input ν (reference 0); rows: the
//    yaw rate (11), exact and linear in x_p, and the lateral velocity (12),
//    linearised along the previous predicted flat trajectory; output: ν_0
//    mapped to forces by (15)-(17) — once per sample (held) or at every
//    allocation step with the latest state (continuous flat feedforward).
//  LtvController — prediction model: the nonlinear model (3)-(7) with v_x
//    measured, linearised along the previous predicted trajectory and
//    discretised exactly (or by forward Euler), so H is rebuilt and
//    refactorised every sample; input: the forces u, reference u*_i from
//    (15)-(17) at zero error at the predicted s_i; rows: v_y and γ directly.
#pragma once

#include <array>
#include <string>

#include "fmpc/control/controller.hpp"
#include "fmpc/control/horizon.hpp"
#include "fmpc/control/options.hpp"
#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::control {

/// Gravitational acceleration used by the limits [m/s²].
inline constexpr double kGravity = 9.81;

/// The soft limits {v_y,max [m/s], γ_max [rad/s]} for measured v_x [m/s] on
/// road friction mu: vy_factor·v·μg and yaw_rate_factor·μg/v, v = max(|v_x|, min_speed).
[[nodiscard]] std::array<double, 2> SoftLimits(const LimitOptions& limits, double mu,
                                               double vx) noexcept;

/// Soft-constraint families in the order of their slacks.
enum class Family { kLateralVelocity, kYawRate, kLateralError, kHeadingError, kSpeedError };

/// An affine function a·x + b of the prediction state at one step.
struct StateRow {
  RowVector5d a = RowVector5d::Zero();
  double b = 0.0;
};

class MpcController : public Controller {
 public:
  void Reset(const Measurement& m) noexcept override;
  const StepResult& Step(const Measurement& m) noexcept override;
  [[nodiscard]] const Eigen::Matrix<double, 5, Eigen::Dynamic>& predicted()
      const noexcept override {
    return predicted_;
  }
  [[nodiscard]] const Eigen::VectorXd& predicted_stations() const noexcept override {
    return stations_next_;
  }
  [[nodiscard]] std::string_view name() const noexcept override { return name_; }

  [[nodiscard]] const Horizon& horizon() const noexcept { return horizon_; }
  [[nodiscard]] const qp::QpSolver& qp() const noexcept { return qp_; }
  [[nodiscard]] const model::Reference& reference() const noexcept { return reference_; }
  /// Limits for a measured v_x: {v_y,max, γ_max}.
  [[nodiscard]] std::array<double, 2> Limits(double vx) const noexcept;

 protected:
  /// `tracked`: indices of e, ψ̃, ṽ in the prediction state.
  MpcController(std::string name, const ControllerOptions& options, model::Reference reference,
                double road_mu, std::array<int, 3> tracked, const Eigen::Vector3d& q,
                const Eigen::Vector3d& r, bool flat);

  /// The prediction state of a located measurement (x_p or x).
  [[nodiscard]] virtual Vector5d PredictionState(const model::Location& loc) const noexcept = 0;
  /// Input that means "follow the reference" at ref (FMPC: ν = 0; LTV: u*).
  [[nodiscard]] virtual Eigen::Vector3d ReferenceInput(
      const model::ReferencePoint& ref) const noexcept = 0;
  /// Next state of the prediction model from x under input u held for T_s at
  /// reference ref (the cold-start roll-out).
  [[nodiscard]] virtual Vector5d Propagate(const Vector5d& x, const Eigen::Vector3d& u,
                                           const model::ReferencePoint& ref) const noexcept = 0;
  /// Sets the step models along (x̄_i, ū_i, r_i), i = 0..Hp−1, condenses and
  /// refactorises (LTV); nothing for a constant model. Returns false if the
  /// model is not finite.
  virtual bool UpdateModel() noexcept = 0;
  /// The |v_y| and |γ| rows at step i from the linearisation point x̄ and r.
  [[nodiscard]] virtual StateRow LimitRow(Family family, const Vector5d& xbar,
                                          const model::ReferencePoint& ref) const noexcept = 0;
  /// Forces for the first input u_0 of the solution at the measurement.
  [[nodiscard]] virtual model::Input ToForce(const Eigen::Vector3d& u0,
                                             const model::Location& loc) const noexcept = 0;

  // Shared state the subclasses read.
  ControllerOptions options_;
  model::Reference reference_;
  double mu_;
  Horizon horizon_;
  qp::QpSolver qp_;
  Eigen::Vector3d q_, r_;
  Eigen::Matrix<double, 5, Eigen::Dynamic> xbar_;  ///< linearisation states, i = 0..Hp
  Eigen::Matrix3Xd ubar_;                          ///< linearisation inputs, i = 0..Hp−1
  std::vector<model::ReferencePoint> refs_;        ///< reference at s_i, i = 0..Hp
  double vx_ = 0.0;                                ///< measured v_x of this sample

 private:
  void BuildLinearisationPoints(const Vector5d& x0, const model::ReferencePoint& r0) noexcept;
  void SetConstraintRows() noexcept;

  std::string name_;
  bool flat_;  ///< the decision inputs are flat inputs ν (reported in StepResult)
  std::array<int, 3> tracked_;
  std::vector<Family> families_;
  Eigen::VectorXd rho_;
  Eigen::Matrix3Xd u_ref_;
  Eigen::VectorXd z_, z_prev_;
  bool have_prev_ = false;
  double s_prev_ = 0.0;
  Eigen::Matrix<double, 5, Eigen::Dynamic> predicted_;  ///< x_1..x_Hp of the applied solution
  Eigen::VectorXd stations_next_;                       ///< s_1..s_Hp
};

class FmpcController final : public MpcController {
 public:
  /// Throws InputError for invalid options.
  FmpcController(const ControllerOptions& options, model::Reference reference, double road_mu);

  void Reset(const Measurement& m) noexcept override;

  /// Continuous flat feedforward: ν_0 held, (15)-(17) at the latest state.
  /// Held mode: the sample's force.
  [[nodiscard]] model::Input Force(const Measurement& m) noexcept override;

  /// The constant ZOH Brunovsky model (exposed for tests).
  [[nodiscard]] static DiscreteAffine<5, 3> BrunovskyModel(double sample_time) noexcept;

 private:
  Vector5d PredictionState(const model::Location& loc) const noexcept override;
  Eigen::Vector3d ReferenceInput(const model::ReferencePoint& ref) const noexcept override;
  Vector5d Propagate(const Vector5d& x, const Eigen::Vector3d& u,
                     const model::ReferencePoint& ref) const noexcept override;
  bool UpdateModel() noexcept override { return true; }
  StateRow LimitRow(Family family, const Vector5d& xbar,
                    const model::ReferencePoint& ref) const noexcept override;
  model::Input ToForce(const Eigen::Vector3d& u0,
                       const model::Location& loc) const noexcept override;

  DiscreteAffine<5, 3> model_;
  double s_force_ = 0.0;  ///< station of the last Force() location
};

class LtvController final : public MpcController {
 public:
  /// Throws InputError for invalid options.
  LtvController(const ControllerOptions& options, model::Reference reference, double road_mu);

 private:
  Vector5d PredictionState(const model::Location& loc) const noexcept override;
  Eigen::Vector3d ReferenceInput(const model::ReferencePoint& ref) const noexcept override;
  Vector5d Propagate(const Vector5d& x, const Eigen::Vector3d& u,
                     const model::ReferencePoint& ref) const noexcept override;
  bool UpdateModel() noexcept override;
  StateRow LimitRow(Family family, const Vector5d& xbar,
                    const model::ReferencePoint& ref) const noexcept override;
  model::Input ToForce(const Eigen::Vector3d& u0,
                       const model::Location& loc) const noexcept override;
};

}  // namespace fmpc::control
