// The controller interface shared by the FMPC and the LTV MPC (DESIGN.md §5,
// §6): a measurement in, global forces u = [F_x, F_y, M_z] out.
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
  double t = 0.0;  ///< time [s]
  model::BodyMeasurement body;
};

struct StepResult {
  model::Input force = model::Input::Zero();               ///< u to apply now [N, N, N m]
  model::FlatInput flat_input = model::FlatInput::Zero();  ///< ν_0 (FMPC); zeros for the LTV MPC
  model::Input reference_force = model::Input::Zero();     ///< u* at the current station
  model::Location location;     ///< the measurement on the reference (s, e, x, x_p)
  double vx = 0.0;              ///< v_x used for the limits [m/s]
  double vy_limit = 0.0;        ///< v_y,max at this sample [m/s]
  double yaw_rate_limit = 0.0;  ///< γ_max at this sample [rad/s]
  qp::QpSummary qp;             ///< the QP solve of this sample
  double step_time_us = 0.0;    ///< wall time of the whole Step (steady_clock) [µs]
  bool fallback = false;        ///< the force is the fallback, not this QP's answer
};

class Controller {
 public:
  virtual ~Controller() = default;

  /// "fmpc", "fmpc_held" or "ltv".
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;

  /// Forgets the previous solution and locates m by a global projection.
  virtual void Reset(const Measurement& m) noexcept = 0;

  /// One MPC sample.
  virtual const StepResult& Step(const Measurement& m) noexcept = 0;

  /// Forces to apply at m.t (called at the allocation rate, after Step at the
  /// sample instants). Default: the last Step's force, held.
  [[nodiscard]] virtual model::Input Force(const Measurement& m) noexcept;

  [[nodiscard]] const StepResult& last() const noexcept { return result_; }

  /// Predicted trajectory of the last Step: column i = the state after i+1
  /// samples (FMPC: flat states x_p; LTV: tracking states x), and its stations.
  [[nodiscard]] virtual const Eigen::Matrix<double, 5, Eigen::Dynamic>& predicted()
      const noexcept = 0;
  [[nodiscard]] virtual const Eigen::VectorXd& predicted_stations() const noexcept = 0;

 protected:
  StepResult result_;
};

}  // namespace fmpc::control
