// The two MPCs of the paper on one shared implementation (DESIGN.md §5, §6).
//
// Mpc<X, U> holds everything they share: locating the measurement, the
// limits, the predicted stations s_{i+1} = s_i + T_s (ṽ_i + v_r(s_i)) along
// the previous prediction (shifted one sample), the condensed QP (Horizon),
// the soft-constraint families, the solve, the fallback and the predicted
// trajectory. It is written once for a prediction state type X and a
// decision input type U; the tracked errors e, ψ̃, ṽ are read through X's
// named accessors (model::State and model::FlatState both have e(), psi(),
// v()). The two subclasses supply only what differs:
//
//  FmpcController = Mpc<FlatState, FlatInput> — prediction model: the exact
//    ZOH Brunovsky model of the flat state x_p = [e, ė, ψ̃, ψ̃̇, ṽ] (constant,
//    so H is built and factorised once at construction); decision input: the
//    flat input ν (nominal ν = 0); rows: the yaw rate (11), exact and linear
//    in x_p, and the lateral velocity (12), linearised along the previous
//    predicted flat trajectory; output: ν_0 mapped to forces by (15)-(17) —
//    once per sample (held) or at every allocation step with the latest
//    state (continuous flat feedforward).
//  LtvController = Mpc<State, Input> — prediction model: the nonlinear model
//    (3)-(7) with v_x measured, linearised along the previous predicted
//    trajectory and discretised exactly (or by forward Euler), so H is rebuilt
//    and refactorised every sample; decision input: the forces u, nominal
//    u*_i from (15)-(17) at zero error at the predicted s_i; rows: v_y and γ
//    directly.
//
// Model/Data split (Pinocchio's Model/Data, Drake's System/Context):
//  - MpcModel (`const MpcModel model_`) is everything fixed at construction:
//    the name, the checked options (horizon structure H_p, H_c, T_s, limits,
//    weights, QP settings), the reference, the road μ, the enabled
//    constraint families and the weights q, r, ρ. The FMPC also keeps its
//    constant Brunovsky model as a const member.
//  - MpcData (`MpcData data_`) is everything a sample writes, sized once at
//    construction: the linearisation and predicted trajectories, the
//    references along them, the previous solution (the warm start of the
//    linearisation and the fallback), the condensing workspace (Horizon) and
//    the QP solver.
//  - Step() only calls a const member function Sample(m, data_, result_): the
//    compiler checks that a sample writes nothing but MpcData and the
//    StepResult. Reset() writes MpcData too.
//  The one place where the split is not expressed by types is inside the two
//  workspace objects: Horizon keeps its structure (H_p, H_c, families,
//  tracked rows) as fixed members next to its per-sample matrices, and
//  qp::QpSolver keeps the factor of H next to its iteration workspace and
//  warm start. For the FMPC, Φ, Γ, H and the factor are written once at
//  construction (Horizon::SetConstantModel, BuildHessian, QpSolver::SetHessian)
//  and never again: its UpdateModel() does nothing, and a sample only writes
//  the Horizon's free response, gradient and constraint rows and the solver's
//  constraint matrix, bounds and iterates. The LTV MPC rewrites all of them
//  every sample.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fmpc/control/controller.hpp"
#include "fmpc/control/discretize.hpp"
#include "fmpc/control/force_limits.hpp"
#include "fmpc/control/horizon.hpp"
#include "fmpc/control/options.hpp"
#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::control {

/// The soft limits {v_y,max [m/s], γ_max [rad/s]} for measured v_x [m/s] on
/// road friction mu: vy_factor·v·μg and yaw_rate_factor·μg/v, v = max(|v_x|,
/// min_speed), g = vehicle::kGravity.
[[nodiscard]] std::array<double, 2> SoftLimits(const LimitOptions& limits, double mu,
                                               double vx) noexcept;

/// The limits the soft v_y and γ rows use: SoftLimits backed off by
/// (1 − limits.margin) (controller.limits.margin). The MPCs and the NMPC
/// bound their predictions by these; the logged limits are SoftLimits.
[[nodiscard]] std::array<double, 2> RowLimits(const LimitOptions& limits, double mu,
                                              double vx) noexcept;

/// The change of the zero-error feedforward (15)-(17) at `ref` when channel
/// k's reference is read tau(k) ahead in time (station s + v_r tau(k)), in
/// model::Input order [F_x, F_y, M_z]. Added to a force re-evaluated at the
/// allocation rate, it cancels a first-order lag tau of the delivered force
/// to first order (docs/theory.md §10.3). Zero if not finite.
[[nodiscard]] model::Input FeedforwardLead(const model::Reference& reference,
                                           const model::ReferencePoint& ref,
                                           const Eigen::Vector3d& tau) noexcept;

/// Soft-constraint families in the order of their slacks.
enum class Family {
  kLateralVelocity,
  kYawRate,
  kLateralError,
  kHeadingError,
  kSpeedError,
  kCorridor
};

/// The soft-constraint families `options` enables on `reference`, in slack
/// order (the corridor only where the path has widths).
[[nodiscard]] std::vector<Family> EnabledFamilies(const ControllerOptions& options,
                                                  const model::Reference& reference);

/// Most samples a measurement may be late for delay compensation and the
/// estimator (older ones are treated as this old).
inline constexpr int kMaxDelaySteps = 4;

/// What drives the prediction model over one sample: the decision input
/// commanded, the lag state of the delivered input at the start (the lag
/// model; without it the delivered input is the command) and the estimated
/// input disturbance added to what is delivered.
struct AppliedInput {
  Eigen::Vector3d command = Eigen::Vector3d::Zero();
  Eigen::Vector3d lag = Eigen::Vector3d::Zero();
  Eigen::Vector3d disturbance = Eigen::Vector3d::Zero();
};

/// The net force of a decision input at one prediction step: u = w U + n
/// (FMPC: the flat maps (15)-(17) at the step's linearisation state, affine
/// in ν; LTV: the identity).
struct ForceMap {
  Eigen::Matrix3d w = Eigen::Matrix3d::Identity();
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
};

/// An affine function a·x + b of the prediction state at one step.
struct StateRow {
  RowVector5d a = RowVector5d::Zero();
  double b = 0.0;
};

/// The constant part of an MPC: set at construction, read by every sample.
struct MpcModel {
  std::string name;              ///< a control::Controllers() name
  ControllerOptions options;     ///< checked (ranges and Validate) at construction
  model::Reference reference;    ///< path, speed profile, model parameters
  double mu = 1.0;               ///< friction the limits assume (the estimate) [-]
  VehicleCapability capability;  ///< actuator totals, resistances, width
  std::vector<Family> families;  ///< the enabled soft-constraint families, slack order
  int force_steps = 0;           ///< prediction steps with force-limit rows (0: none)
  HorizonLayout layout;          ///< the QP's constraint rows
  Eigen::Vector3d q;             ///< weights on e², ψ̃², ṽ² (units in options.hpp)
  Eigen::Vector3d r;             ///< weights on the decision input's components
  Eigen::VectorXd rho;           ///< L1 penalty per slack (families, then the rate slack)
  Eigen::Matrix<double, Eigen::Dynamic, 2> polygon;     ///< friction-polygon side normals
  Eigen::Matrix<double, 3, 5> disturbance_gain;         ///< L of the estimator (offset_free)
  Eigen::Vector3d disturbance_max;                      ///< anti-windup bound on |d̂| per channel
  bool lag = false;                                     ///< options.lag_model
  Eigen::Vector3d lag_tau = Eigen::Vector3d::Zero();    ///< lag time constants, decision order [s]
  Eigen::Vector3d lag_alpha = Eigen::Vector3d::Zero();  ///< exp(−T_s/τ) per decision channel
  bool stage_wise = false;  ///< H factorised stage-wise (options.StageWiseHessian())
};

/// An array of kMaxDelaySteps + 1 copies of v.
[[nodiscard]] inline std::array<Eigen::Vector3d, kMaxDelaySteps + 1> Filled(
    const Eigen::Vector3d& v) noexcept {
  std::array<Eigen::Vector3d, kMaxDelaySteps + 1> a;
  a.fill(v);
  return a;
}

/// What a sample changes in the input history, saved at the first iteration
/// of a sample so that a further iteration at the same time stamp (the
/// real-time iteration iterated at a fixed state) starts from the same history.
struct InputHistory {
  /// A history in which `held` was applied (and delivered) at every sample
  /// before the first: Mpc::Reset's start, with the input that keeps the
  /// reference. (Eigen's vectors are not zeroed by `{}`: every entry is set.)
  static InputHistory Held(const Eigen::Vector3d& held) noexcept {
    return {.applied = Filled(held), .lag_applied = Filled(held), .lag_state = held};
  }
  /// Decision inputs applied: [0] the last sample's, [j] j samples earlier,
  /// and the lag state when each began (zero until Mpc::Reset).
  std::array<Eigen::Vector3d, kMaxDelaySteps + 1> applied = Filled(Eigen::Vector3d::Zero());
  std::array<Eigen::Vector3d, kMaxDelaySteps + 1> lag_applied = Filled(Eigen::Vector3d::Zero());
  Eigen::Vector3d lag_state = Eigen::Vector3d::Zero();  ///< delivered input now (lag model)
  model::Input force_prev = model::Input::Zero();       ///< net force of the last sample
  bool have_force_prev = false;
};

/// The mutable part of an MPC: everything a sample writes, sized at
/// construction (a sample does not allocate). Columns i of the trajectories
/// are prediction states X (the FMPC: x_p; the LTV MPC: x).
struct MpcData {
  MpcData(const MpcModel& model, TrackedRows tracked);

  /// Forgets the previous solution, the estimate and the input history.
  void Reset();

  Horizon horizon;         ///< condensing workspace: step models, Φ, Γ, D, H, g, C, l, u
  qp::QpSolver qp;         ///< factor of H, iteration workspace, warm start
  double s_prev = 0.0;     ///< station of the last located measurement [m]
  double vx = 0.0;         ///< measured v_x of this sample [m/s]
  bool have_prev = false;  ///< z_prev and predicted are a usable previous solution
  Eigen::Matrix<double, 5, Eigen::Dynamic> xbar;  ///< linearisation states x̄_i, i = 0..Hp
  Eigen::Matrix3Xd ubar;                          ///< linearisation inputs ū_i, i = 0..Hp−1
  std::vector<model::ReferencePoint> refs;        ///< reference at s_i, i = 0..Hp
  Eigen::Matrix3Xd u_ref;                         ///< nominal decision inputs, i = 0..Hp−1
  Eigen::VectorXd z;       ///< decision vector applied this sample [U_0..U_{Hc−1}, ξ]
  Eigen::VectorXd z_prev;  ///< z of the previous sample
  Eigen::Matrix<double, 5, Eigen::Dynamic> predicted;  ///< x_1..x_Hp of the applied z
  Eigen::VectorXd stations_next;                       ///< s_1..s_Hp [m]
  std::vector<ForceMap> force_maps;                    ///< per force step (limits.forces)
  std::vector<std::int8_t> shifted_active;             ///< the shifted warm start's active set
  // Offset-free estimation and delay compensation.
  Eigen::Vector3d d_hat = Eigen::Vector3d::Zero();  ///< estimated input disturbance
  InputHistory history;  ///< the inputs applied, the lag state, the last force
  // The real-time iteration's repeated iterations at one sample.
  double t_sample = 0.0;               ///< measurement time stamp of the last sample [s]
  double age_sample = 0.0;             ///< its measurement's age [s]
  bool have_sample = false;            ///< t_sample and age_sample are set
  InputHistory sample_start;           ///< the history before the last sample's first iteration
  Vector5d y_prev = Vector5d::Zero();  ///< previous sample's measured prediction state
  model::ReferencePoint ref_prev;      ///< its reference point
  double vx_prev = 0.0, t_prev = 0.0;  ///< its v_x [m/s] and time stamp [s]
  bool have_y_prev = false;            ///< y_prev is set
};

/// What the two MPCs share that does not depend on their vector types:
/// the model, the data, and the accessors (tests and tools use these).
class MpcController : public Controller {
 public:
  void Reset(const Measurement& m) noexcept override;
  [[nodiscard]] const Eigen::Matrix<double, 5, Eigen::Dynamic>& predicted()
      const noexcept override {
    return data_.predicted;
  }
  [[nodiscard]] const Eigen::VectorXd& predicted_stations() const noexcept override {
    return data_.stations_next;
  }
  [[nodiscard]] std::string_view name() const noexcept override { return model_.name; }

  [[nodiscard]] const MpcModel& model() const noexcept { return model_; }
  [[nodiscard]] const MpcData& data() const noexcept { return data_; }
  [[nodiscard]] const Horizon& horizon() const noexcept { return data_.horizon; }
  [[nodiscard]] const qp::QpSolver& qp() const noexcept { return data_.qp; }
  [[nodiscard]] const model::Reference& reference() const noexcept { return model_.reference; }
  /// Limits for a measured v_x: {v_y,max, γ_max}.
  [[nodiscard]] std::array<double, 2> Limits(double vx) const noexcept;

 protected:
  /// Checks the options (InputError) and sizes the data. `tracked`: the rows
  /// of e, ψ̃, ṽ in the prediction state (for the Horizon's cost);
  /// q, r: the state and input weights.
  /// disturbance_b: the B of the estimator design (the decision input's
  /// one-sample effect); disturbance_scale: the channels' scale from
  /// acceleration units (FMPC: 1; LTV: m, m, I_z).
  /// lag_tau: the lag time constants of the decision channels [s].
  MpcController(std::string name, const ControllerOptions& options, model::Reference reference,
                double road_mu, const VehicleCapability& capability, TrackedRows tracked,
                int force_steps, const Eigen::Vector3d& q, const Eigen::Vector3d& r,
                const Matrix53d& disturbance_b, const Eigen::Vector3d& disturbance_scale,
                const Eigen::Vector3d& lag_tau);

  /// H of the condensed model in data.horizon into data.qp: built and
  /// factorised stage-wise (model_.stage_wise) or built and factorised
  /// densely by the QP. False (QP unchanged) if H is not finite.
  [[nodiscard]] bool FactorHessian(MpcData& data) const noexcept;

  /// The lag state after one sample of `command` (the command itself
  /// without the lag model).
  [[nodiscard]] Eigen::Vector3d LagStep(const Eigen::Vector3d& lag,
                                        const Eigen::Vector3d& command) const noexcept;

  /// `force` (the tyre force) plus FeedforwardLead with options.lag when
  /// options.feedforward_lead; with limits.forces the lead is scaled back so
  /// the sum stays inside the force limits (none where `force` is already out
  /// and the lead points further out). v: the speed of the drive limit [m/s].
  [[nodiscard]] model::Input WithLead(const model::Input& force, const model::ReferencePoint& ref,
                                      double v) const noexcept;

  const MpcModel model_;
  MpcData data_;
};

/// The shared MPC sample for prediction state X (model::FlatState or
/// model::State) and decision input U (model::FlatInput or model::Input).
template <class X, class U>
class Mpc : public MpcController {
 public:
  const StepResult& Step(const Measurement& m) noexcept final;
  [[nodiscard]] PredictionSpace prediction_space() const noexcept final;
  bool PlannedForces(Eigen::Matrix3Xd& forces) const final;
  /// Also starts the lag state at the nominal input of the start.
  void Reset(const Measurement& m) noexcept override;

 protected:
  Mpc(std::string name, const ControllerOptions& options, model::Reference reference,
      double road_mu, const VehicleCapability& capability, int force_steps,
      const Eigen::Vector3d& q, const Eigen::Vector3d& r, const Matrix53d& disturbance_b,
      const Eigen::Vector3d& disturbance_scale, const Eigen::Vector3d& lag_tau);

  /// The prediction state of a located measurement.
  [[nodiscard]] virtual X PredictionState(const model::Location& loc) const noexcept = 0;
  /// The decision input that follows the reference at ref: the input the
  /// cost's R term pulls towards, the cold-start roll-out applies and a
  /// fallback without a previous solution uses (FMPC: ν = 0, since the
  /// feedforward is inside the flat map; LTV: the forces u* =
  /// model::ReferenceInput(ref)).
  [[nodiscard]] virtual U NominalDecisionInput(const model::ReferencePoint& ref) const noexcept = 0;
  /// Next state of the prediction model from x over T_s under `input` at
  /// reference ref with measured v_x [m/s] (the cold-start roll-out, the
  /// estimator's residual, delay compensation).
  [[nodiscard]] virtual X Propagate(const X& x, const AppliedInput& input,
                                    const model::ReferencePoint& ref, double vx) const noexcept = 0;
  /// Sets the step models along (x̄_i, ū_i, r_i), i = 0..Hp−1, of `data`,
  /// condenses and refactorises (LTV); nothing for a constant model. Returns
  /// false if the model is not finite.
  virtual bool UpdateModel(MpcData& data) const noexcept = 0;
  /// The |v_y| and |γ| rows at a step from its linearisation point x̄ and r.
  [[nodiscard]] virtual StateRow LimitRow(Family family, const X& xbar,
                                          const model::ReferencePoint& ref) const noexcept = 0;
  /// Forces for the first decision input u_0 of the solution at the measurement.
  [[nodiscard]] virtual model::Input ToForce(const U& u0,
                                             const model::Location& loc) const noexcept = 0;
  /// The net force of a decision input at prediction state x̄ and reference r.
  [[nodiscard]] virtual ForceMap ForceMapAt(const X& xbar,
                                            const model::ReferencePoint& ref) const noexcept = 0;

 private:
  /// One sample: writes only `data` and `res`.
  void Sample(const Measurement& m, MpcData& data, StepResult& res) const noexcept;
  /// The estimator update from the measured prediction state y at `ref`.
  void UpdateDisturbance(const Measurement& m, const X& y, const model::ReferencePoint& ref,
                         int delay, MpcData& data) const noexcept;
  /// The measurement predicted over `delay` samples with the applied inputs.
  [[nodiscard]] model::Location Present(const model::Location& loc, int delay,
                                        const MpcData& data) const noexcept;
  /// x̄, ū, r along the horizon: the previous prediction shifted by `shift`
  /// samples (0 or 1), or (the real-time iteration, and without a previous
  /// solution) the roll-out of the shifted previous inputs from x0.
  void BuildLinearisationPoints(const X& x0, const model::ReferencePoint& r0, int shift,
                                MpcData& data) const noexcept;
  /// Linearises along the nonlinear roll-out (LtvLinearisation::kRealTimeIteration).
  [[nodiscard]] bool RealTimeIteration() const noexcept;
  /// Whether this Step repeats the last sample (the real-time iteration only:
  /// the same measurement, time stamp and age: a computation delay's second
  /// sample reads the first one's measurement one sample older, a new
  /// sample); if so, restores the input history of its start, else saves it.
  bool StartSample(const Measurement& m, MpcData& data) const noexcept;
  /// Records u0 and its force as applied (after StartSample, so that a
  /// repeated sample replaces its own entry).
  void RecordApplied(const U& u0, const model::Input& force, MpcData& data) const noexcept;
  void SetConstraintRows(MpcData& data) const noexcept;
  void SetForceRows(MpcData& data) const noexcept;
  /// Hands the constraint rows that changed to the QP (all of them after a
  /// new model); false (solver unchanged) if one is not finite.
  bool SendConstraints(MpcData& data) const noexcept;
  /// The shifted warm start (options.shifted_warm_start) of a new sample.
  void ShiftWarmStart(MpcData& data) const noexcept;
  /// The solution, the previous one shifted, or the nominal input.
  bool Decide(const qp::QpSummary& summary, MpcData& data) const noexcept;
};

extern template class Mpc<model::FlatState, model::FlatInput>;
extern template class Mpc<model::State, model::Input>;

class FmpcController final : public Mpc<model::FlatState, model::FlatInput> {
 public:
  /// Throws InputError for invalid options. `capability`: the vehicle's
  /// force limits and resistances (default: none).
  FmpcController(const ControllerOptions& options, model::Reference reference, double road_mu,
                 const VehicleCapability& capability = {}, std::string name = "");

  void Reset(const Measurement& m) noexcept override;

  /// Continuous flat feedforward: ν_0 held, (15)-(17) at the latest state.
  /// Held mode: the sample's force.
  [[nodiscard]] model::Input Force(const Measurement& m) noexcept override;

  /// The constant ZOH Brunovsky model (exposed for tests).
  [[nodiscard]] static DiscreteAffine<5, 3> BrunovskyModel(double sample_time) noexcept;

 private:
  model::FlatState PredictionState(const model::Location& loc) const noexcept override;
  model::FlatInput NominalDecisionInput(const model::ReferencePoint& ref) const noexcept override;
  model::FlatState Propagate(const model::FlatState& x, const AppliedInput& input,
                             const model::ReferencePoint& ref, double vx) const noexcept override;
  bool UpdateModel(MpcData&) const noexcept override { return true; }
  StateRow LimitRow(Family family, const model::FlatState& xbar,
                    const model::ReferencePoint& ref) const noexcept override;
  model::Input ToForce(const model::FlatInput& u0,
                       const model::Location& loc) const noexcept override;
  ForceMap ForceMapAt(const model::FlatState& xbar,
                      const model::ReferencePoint& ref) const noexcept override;

  const DiscreteAffine<5, 3> brunovsky_;  ///< the constant prediction model (no lag)
  /// With the lag model: x⁺ = A x + B0 ν + B1 a (B0 = B, B1 = 0 without).
  Matrix53d b0_, b1_;
  double s_force_ = 0.0;  ///< station of the last Force() location (Force's own data)
};

/// The sensitivities of one RK4 sample of the LTV model (LtvController::Rollout):
/// ∂x⁺/∂x, ∂x⁺/∂(command), ∂x⁺/∂(lag state) (zero without the lag model).
struct StepSensitivity {
  Matrix5d dx = Matrix5d::Zero();
  Matrix53d dcommand = Matrix53d::Zero();
  Matrix53d dlag = Matrix53d::Zero();
};

/// The LTV MPC (`ltv`, `ltv_paper`) and, with options.ltv.linearisation =
/// kRealTimeIteration, the real-time iteration of the nonlinear MPC
/// (`nmpc_rti`): the same QP, linearised along the nonlinear roll-out of the
/// shifted previous solution with the exact sensitivities of the RK4 map that
/// defines the nonlinear prediction, so that the QP is the Gauss-Newton model
/// of the nonlinear MPC problem (docs/theory.md §12).
class LtvController final : public Mpc<model::State, model::Input> {
 public:
  /// Throws InputError for invalid options. `capability` as for the FMPC.
  LtvController(const ControllerOptions& options, const model::Reference& reference, double road_mu,
                const VehicleCapability& capability = {}, std::string name = "ltv");

  /// The discretised model at zero error and the reference input at the
  /// reference's start: the B the estimator is designed with.
  [[nodiscard]] static DiscreteAffine<5, 3> DesignModel(const ControllerOptions& options,
                                                        const model::Reference& reference);

  /// The nonlinear prediction model: one sample T_s of (3)-(7) with v_x [m/s]
  /// held (the real-time iteration, nmpc_rti: v_x consistent with the state,
  /// the full model; vx is then unused), the reference held at ref, RK4 with a fixed number of
  /// substeps, driven by `input` (with the lag model: the delivered force approaching the command
  /// from the lag state). With `sensitivity`, also its exact derivatives (the RK4 stages
  /// differentiated).
  [[nodiscard]] model::State Rollout(const model::State& x, const AppliedInput& input,
                                     const model::ReferencePoint& ref, double vx,
                                     StepSensitivity* sensitivity = nullptr) const noexcept;

 private:
  model::State PredictionState(const model::Location& loc) const noexcept override;
  model::Input NominalDecisionInput(const model::ReferencePoint& ref) const noexcept override;
  model::State Propagate(const model::State& x, const AppliedInput& input,
                         const model::ReferencePoint& ref, double vx) const noexcept override;
  bool UpdateModel(MpcData& data) const noexcept override;
  /// The step models of the LTV MPC: (3)-(7) linearised at (x̄_i, ū_i) and
  /// discretised (options.ltv.discretization).
  void SetLinearisedModels(MpcData& data) const noexcept;
  /// The step models of the real-time iteration: the roll-out's exact
  /// sensitivities at (x̄_i, ū_i) and the lag states along ū.
  void SetRolloutModels(MpcData& data) const noexcept;
  StateRow LimitRow(Family family, const model::State& xbar,
                    const model::ReferencePoint& ref) const noexcept override;
  model::Input ToForce(const model::Input& u0, const model::Location& loc) const noexcept override;
  ForceMap ForceMapAt(const model::State& xbar,
                      const model::ReferencePoint& ref) const noexcept override;
};

}  // namespace fmpc::control
