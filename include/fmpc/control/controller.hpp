// The controller interface shared by the FMPC and the LTV MPC (DESIGN.md §5,
// §6), and the only one the closed loop uses: a measurement in, body-frame
// resultant forces u = [F_x, F_y, M_z] at the CG out.
//
//   controller.Reset(m0);                     // start of a run (global projection)
//   every T_s:  const StepResult& r = controller.Step(m);      // one MPC sample
//   every allocation step: u = controller.Force(m);          // forces to apply now
//
// Step and Force never allocate, never throw and never return a non-finite
// force: a failed or truncated QP applies the fallback (the previous solution
// shifted by one sample; with no previous solution, the feedforward u*), and
// says so in StepResult.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string_view>

#include "fmpc/model/reference.hpp"
#include "fmpc/model/types.hpp"
#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::control {

/// Full state feedback from the plant (paper assumption).
struct Measurement {
  double t = 0.0;  ///< time the measurement was taken [s]
  model::BodyMeasurement body;
  /// How old the measurement is when the force computed from it is applied
  /// (a computation delay) [s]; the MPCs' delay compensation predicts over it.
  double age = 0.0;
};

/// What one Step decided, and the numbers it used (for logs and metrics).
/// Copyable, no heap.
struct StepResult {
  model::Input force = model::Input::Zero();               ///< u to apply now [N, N, N m]
  model::FlatInput flat_input = model::FlatInput::Zero();  ///< ν_0 (FMPC); zeros for the LTV MPC
  model::Input reference_force = model::Input::Zero();     ///< u* at the current station
  /// The force of the prediction model: `force` without the resistance
  /// feedforward (what the common cost, control/common_cost.hpp, weighs).
  model::Input model_force = model::Input::Zero();
  model::Location location;     ///< the measurement on the reference (s, e, x, x_p)
  double vx = 0.0;              ///< v_x used for the limits [m/s]
  double vy_limit = 0.0;        ///< v_y,max at this sample [m/s]
  double yaw_rate_limit = 0.0;  ///< γ_max at this sample [rad/s]
  qp::QpSummary qp;             ///< the QP solve of this sample
  /// Estimated input disturbance d̂ in decision units (FMPC: flat inputs
  /// [m/s², rad/s², m/s²]; LTV: [N, N, N m]); zeros unless offset-free.
  Eigen::Vector3d disturbance = Eigen::Vector3d::Zero();
  double step_time_us = 0.0;  ///< wall time of the whole Step (steady_clock) [µs]
  bool fallback = false;      ///< the force is the fallback, not this QP's answer
};

/// The state space of a controller's predicted trajectory.
enum class PredictionSpace {
  kFlat,      ///< columns are model::FlatState x_p = [e, ė, ψ̃, ψ̃̇, ṽ] (the FMPC)
  kTracking,  ///< columns are model::State x = [e, ψ̃, ṽ, v_y, γ] (the LTV MPC)
};

/// A controller as the closed loop uses it (every controller the factory
/// makes is one): Reset once, Step every T_s, Force at the allocation rate,
/// and read the last StepResult and prediction. Implementations own all their
/// storage (sized at construction); Step and Force are noexcept and do not
/// allocate.
class Controller {
 public:
  virtual ~Controller() = default;

  /// Its control::Controllers() name.
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  /// Forgets the previous solution and locates m by a global projection.
  virtual void Reset(const Measurement& m) noexcept = 0;

  /// One MPC sample at m (m.t is not used: the caller keeps the sample
  /// period). Returns last().
  virtual const StepResult& Step(const Measurement& m) noexcept = 0;

  /// Forces to apply at m.t (called at the allocation rate, after Step at the
  /// sample instants). Default: the last Step's force, held.
  [[nodiscard]] virtual model::Input Force(const Measurement& m) noexcept;

  /// The result of the last Step (zero force before the first).
  [[nodiscard]] const StepResult& last() const noexcept { return result_; }

  /// Predicted trajectory of the last Step that solved or fell back with a
  /// finite model: 5 × H_p, column i = the prediction state after i+1
  /// samples, in the space prediction_space() names (FMPC: flat states x_p;
  /// LTV: tracking states x). Zero before the first Step.
  [[nodiscard]] virtual const Eigen::Matrix<double, 5, Eigen::Dynamic>& predicted()
      const noexcept = 0;
  /// The stations s_1..s_Hp [m] of the columns of predicted().
  [[nodiscard]] virtual const Eigen::VectorXd& predicted_stations() const noexcept = 0;
  /// What the columns of predicted() are.
  [[nodiscard]] virtual PredictionSpace prediction_space() const noexcept = 0;
  /// The forces [N, N, N m] the last Step planned for the H_p samples,
  /// u_0..u_{Hp−1} (input blocking applied; the FMPC's flat inputs mapped by
  /// (15)-(17) along its prediction), into `forces` (resized to 3 × H_p).
  /// False (and `forces` untouched) for a controller without a plan.
  virtual bool PlannedForces(Eigen::Matrix3Xd& forces) const {
    (void)forces;
    return false;
  }

 protected:
  StepResult result_;
};

}  // namespace fmpc::control
