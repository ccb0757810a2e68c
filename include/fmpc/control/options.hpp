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
  /// Back-off: the QP's |v_y| and |γ| rows use (1 − margin) of the limits, a
  /// reserve for what the prediction does not model (the allocation's force
  /// response); the logged limits and peak ratios keep the full limits.
  double margin = 0.08;
  /// Optional soft bounds on |e|, |ψ̃|, |ṽ| (the third line of paper (27),
  /// not defined there); 0 = off (the default).
  double max_lateral_error = 0.0;  ///< [m]
  double max_heading_error = 0.0;  ///< [rad]
  double max_speed_error = 0.0;    ///< [m/s]
  /// Force limits (hard, on the forces of the H_c free moves; docs/theory.md §10.2): a
  /// polygon of polygon_sides inside the friction circle of the global
  /// forces, |M_z| within what the tyres give, F_x within the motors' and
  /// brakes' totals. Soft force-rate limits share one slack.
  bool forces = true;
  int polygon_sides = 8;  ///< sides of the friction polygon (even, its vertices on the circle)
  double force_rate = 60000.0;   ///< |dF_x/dt|, |dF_y/dt| soft limit [N/s] (0 = none)
  double moment_rate = 60000.0;  ///< |dM_z/dt| soft limit [N m/s] (0 = none)
  double rate_penalty = 10.0;    ///< L1 penalty on the rate slack [1/N per sample]
  /// Soft bounds on e from the path's corridor, less half the vehicle width
  /// (paths without widths: none).
  bool corridor = true;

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
    v.Field("margin", self.margin,
            {.unit = "-",
             .doc = "back-off of the |v_y| and |yaw rate| rows below their limits (fraction)",
             .min = 0.0,
             .max = 0.5});
    v.Field("min_speed", self.min_speed,
            {.unit = "m/s", .doc = "v_x floor used in the limits", .min = 0.1, .max = 50.0});
    v.Field("max_lateral_error", self.max_lateral_error,
            {.unit = "m", .doc = "soft bound on |e| (0 = off)", .min = 0.0});
    v.Field("max_heading_error", self.max_heading_error,
            {.unit = "rad", .doc = "soft bound on |heading error| (0 = off)", .min = 0.0});
    v.Field("max_speed_error", self.max_speed_error,
            {.unit = "m/s", .doc = "soft bound on |speed error| (0 = off)", .min = 0.0});
    v.Field("forces", self.forces,
            {.doc = "hard force limits: friction polygon, |M_z|, motor and brake totals"});
    v.Field("polygon_sides", self.polygon_sides,
            {.unit = "-", .doc = "sides of the friction polygon (even)", .min = 8, .max = 64});
    v.Field("force_rate", self.force_rate,
            {.unit = "N/s", .doc = "soft limit on |dF_x/dt|, |dF_y/dt| (0 = none)", .min = 0.0});
    v.Field("moment_rate", self.moment_rate,
            {.unit = "N m/s", .doc = "soft limit on |dM_z/dt| (0 = none)", .min = 0.0});
    v.Field("rate_penalty", self.rate_penalty,
            {.unit = "1/N", .doc = "L1 penalty on the force-rate slack", .min = 0.0, .max = 1e12});
    v.Field("corridor", self.corridor,
            {.doc = "soft bounds on e: the path's widths less half the vehicle width"});
  }
  void Validate() const;
};

/// The disturbance estimator of the offset-free MPCs (docs/theory.md §10.1): a
/// steady-state Kalman filter of a constant input disturbance d on the three
/// decision channels, seen through the one-step prediction residual of the
/// measured state. Intensities in acceleration units (the LTV MPC's force
/// channels are scaled by m, m, I_z).
struct EstimatorOptions {
  double disturbance_std = 2.0;   ///< random-walk intensity of d [m/s² /√s]
  double measurement_std = 0.01;  ///< noise of every measured prediction state [SI unit]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("disturbance_std", self.disturbance_std,
            {.unit = "m/s^2/sqrt(s)",
             .doc = "random-walk intensity of the estimated input disturbance",
             .min = 1e-6,
             .max = 1e3});
    v.Field("measurement_std", self.measurement_std,
            {.unit = "SI",
             .doc = "noise of each measured state in the estimator design",
             .min = 1e-9,
             .max = 10.0});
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

/// What the LTV model is linearised along each sample (DESIGN.md §12 names).
enum class LtvLinearisation {
  /// The previous solution's linear prediction, shifted one sample; the
  /// continuous Jacobians discretised (`ltv`, `ltv_paper`; DESIGN.md §6).
  kPrediction,
  /// The nonlinear RK4 roll-out of the shifted previous solution, with the
  /// exact sensitivities of that discrete map: one Gauss-Newton SQP step of
  /// the nonlinear MPC per sample, the real-time iteration (`nmpc_rti`;
  /// docs/theory.md §12).
  kRealTimeIteration,
};

struct LtvOptions {
  double q_e = 10225.0;    ///< [1/m²]
  double q_psi = 28846.0;  ///< [1/rad²]
  double q_v = 12220.0;    ///< [s²/m²]
  double r_fx = 3.41e-4;   ///< weight on (F_x − F_x*)² [1/N²]
  double r_fy = 2.13e-4;   ///< [1/N²]
  double r_mz = 4.5e-3;    ///< [1/(N m)²]
  Discretization discretization = Discretization::kExact;
  /// Set by the caller (in scenarios: by the controller name, `ltv` or
  /// `nmpc_rti`), so it is not a scenario key.
  LtvLinearisation linearisation = LtvLinearisation::kPrediction;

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
             {.doc = "ZOH of the linearised model: exact, or forward Euler (ltv; nmpc_rti: RK4)"});
  }
};

/// The first-order lag per force channel the lag-aware MPCs predict with
/// (docs/theory.md §10.3): the allocation and actuators deliver a force command
/// u as τ u̇_a + u_a = u. Defaults: measured on the twin-track plant behind
/// the default allocation (docs/theory.md §10.3: a 1 Hz sine per channel at
/// the start of `paper`, τ = tan(phase)/ω).
struct LagOptions {
  double fx = 0.022;  ///< τ of F_x [s]
  double fy = 0.053;  ///< τ of F_y [s]
  double mz = 0.048;  ///< τ of M_z [s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("fx", self.fx,
            {.unit = "s", .doc = "lag time constant of F_x", .min = 1e-4, .max = 2.0});
    v.Field("fy", self.fy,
            {.unit = "s", .doc = "lag time constant of F_y", .min = 1e-4, .max = 2.0});
    v.Field("mz", self.mz,
            {.unit = "s", .doc = "lag time constant of M_z", .min = 1e-4, .max = 2.0});
  }
};

/// How the MPCs factorise the condensed Hessian (docs/qp.md §3.1).
enum class HessianFactorization {
  kAuto,     ///< stage-wise when it applies and H_c ≥ kStageWiseMinSteps, else dense
  kDense,    ///< the QP's dense Cholesky of H (and J = L⁻ᵀ by a triangular solve)
  kRiccati,  ///< stage-wise (backward Riccati); needs H_c = H_p and lag_model off
};
inline constexpr ChoiceName<HessianFactorization> kHessianFactorizationNames[] = {
    {"auto", HessianFactorization::kAuto},
    {"dense", HessianFactorization::kDense},
    {"riccati", HessianFactorization::kRiccati}};
/// The shortest horizon (H_c = H_p) that `auto` factorises stage-wise: the
/// measured crossover (docs/qp.md §3.1).
inline constexpr int kStageWiseMinSteps = 2;

/// Everything a controller is built from (one section `controller:` of a
/// scenario). The feature switches of the full controllers `fmpc` and `ltv` are on by
/// default; the paper-faithful `fmpc_paper`, `fmpc_paper_held` and
/// `ltv_paper` run with all of them off (PaperOptions).
struct ControllerOptions {
  double mu_estimate = 0.0;  ///< μ the controller, MPC limits and allocation assume; 0: road.mu
  HorizonOptions horizon;
  LimitOptions limits;
  FmpcOptions fmpc;
  LtvOptions ltv;
  qp::QpSettings qp;
  EstimatorOptions estimator;
  LagOptions lag;
  bool offset_free = true;  ///< disturbance estimate + target correction
  /// Predict with the force channels' lag. Off by default: on the
  /// twin-track plant the first-order model of the allocation's response
  /// makes tracking worse (docs/results.md, "The full controllers"), so it is an option.
  bool lag_model = false;
  bool resistance_feedforward = true;  ///< add drag and rolling resistance to F_x
  bool delay_compensation = true;      ///< predict a delayed measurement to the present
  /// Evaluate each channel's reference feedforward one lag time constant
  /// (controller.lag) ahead along the path, so the delivered force arrives on time.
  bool feedforward_lead = true;
  /// Start each sample's QP from the last active set moved forward by one
  /// stage (Horizon::ShiftActiveSet; only with H_c > 1 and qp.warm_start).
  bool shifted_warm_start = true;
  /// Log `cost_gap` each sample: the plan's common cost on the full model
  /// relative to the optimum of an NMPC with a free force per sample (H_c = H_p,
  /// every input weighted; docs/theory.md §11.3). Runs IPOPT every sample;
  /// needs fmpc::nmpc.
  bool reference_gap = false;
  /// The condensed Hessian's factorisation: the QP's dense Cholesky, or the
  /// stage-wise (Riccati) factor, O(H_p²) instead of O(H_c³).
  HessianFactorization hessian_factor = HessianFactorization::kAuto;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mu_estimate", self.mu_estimate,
            {.unit = "-",
             .doc = "friction the controller, MPC limits and allocation assume (0: road.mu)",
             .min = 0.0,
             .max = 2.0});
    v.Field("offset_free", self.offset_free,
            {.doc = "estimate constant input disturbances and correct the target"});
    v.Field("resistance_feedforward", self.resistance_feedforward,
            {.doc = "feed forward the vehicle's drag and rolling resistance in F_x"});
    v.Field("delay_compensation", self.delay_compensation,
            {.doc = "predict a delayed measurement forward with the applied inputs"});
    v.Field("feedforward_lead", self.feedforward_lead,
            {.doc = "lead each reference feedforward by its channel's lag (controller.lag)"});
    v.Field("shifted_warm_start", self.shifted_warm_start,
            {.doc = "start each QP from the last active set shifted by one stage (H_c > 1)"});
    v.Field("lag_model", self.lag_model,
            {.doc = "predict with a first-order lag per force channel (controller.lag)"});
    v.Field("reference_gap", self.reference_gap,
            {.doc = "log cost_gap: the plan's common cost on the nonlinear model relative to "
                    "the optimum of an nmpc with a free force per sample (H_c = H_p) from the same "
                    "state (runs IPOPT every sample)"});
    v.Choice("hessian_factor", self.hessian_factor, std::span(kHessianFactorizationNames),
             {.doc = "condensed Hessian factor: auto (riccati when H_c = H_p >= 2 and no "
                     "lag_model), dense, or riccati (stage-wise; needs H_c = H_p, no lag_model)"});
    v.Section("estimator", self.estimator);
    v.Section("lag", self.lag);
    v.Section("horizon", self.horizon);
    v.Section("limits", self.limits);
    v.Section("fmpc", self.fmpc);
    v.Section("ltv", self.ltv);
    v.Section("qp", self.qp);
  }
  /// Cross-field: hessian_factor riccati needs H_c = H_p and lag_model off.
  void Validate() const;
  /// Whether the MPCs factorise H stage-wise (hessian_factor, H_c, H_p, lag_model).
  [[nodiscard]] bool StageWiseHessian() const noexcept;
};

/// `options` with every feature of the full controllers off: the
/// paper-faithful controllers of §5–6 (DESIGN.md §12).
[[nodiscard]] ControllerOptions PaperOptions(ControllerOptions options) noexcept;

}  // namespace fmpc::control
