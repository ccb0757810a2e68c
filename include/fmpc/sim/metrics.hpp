// Run metrics (summary.json, DESIGN.md §9 and docs/outputs.md), accumulated
// from every allocation step of one closed-loop run (MetricsAccumulator),
// whatever sim.log_period keeps in the log.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fmpc/common/options.hpp"
#include "fmpc/sim/log.hpp"

namespace fmpc::sim {

/// How a run ended (summary.json `termination`; the checks are EndCheck's,
/// termination.hpp).
enum class Termination {
  kFinished,            ///< duration reached, open path's end passed or laps driven
  kDurationBeforeLaps,  ///< duration ran out before sim.laps laps (still completed)
  kDiverged,            ///< |e| > sim.max_lateral_error
  kLeftCorridor,        ///< the CG left the road corridor
  kNonFinite,           ///< the plant state became non-finite
  kInterrupted,         ///< stopped early on request (Run's stop flag; SIGINT/SIGTERM in the CLI)
  kNothingSimulated,    ///< the run would have ended at its first row (no time simulated)
};
inline constexpr ChoiceName<Termination> kTerminationNames[] = {
    {"finished", Termination::kFinished},
    {"duration_before_laps", Termination::kDurationBeforeLaps},
    {"diverged", Termination::kDiverged},
    {"left_corridor", Termination::kLeftCorridor},
    {"non_finite", Termination::kNonFinite},
    {"interrupted", Termination::kInterrupted},
    {"nothing_simulated", Termination::kNothingSimulated}};

/// A run that ended this way completed (nothing went wrong).
[[nodiscard]] constexpr bool Completed(Termination t) noexcept {
  return t == Termination::kFinished || t == Termination::kDurationBeforeLaps;
}

/// Summary of one per-MPC-step quantity (unit of the quantity).
struct Statistics {
  double mean = 0, p50 = 0, p99 = 0, max = 0;

  /// The fields in summary.json order (visitor style of fmpc/common/options.hpp).
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mean", self.mean, {.doc = "mean"});
    v.Field("p50", self.p50, {.doc = "median"});
    v.Field("p99", self.p99, {.doc = "99th percentile (linear interpolation)"});
    v.Field("max", self.max, {.doc = "maximum"});
  }
};

struct Metrics {
  double rms_lateral_error_m = 0, max_lateral_error_m = 0;
  double rms_heading_error_rad = 0, max_heading_error_rad = 0;
  double rms_speed_error_mps = 0, max_speed_error_mps = 0;
  double peak_vy_ratio = 0;         ///< max |v_y| / v_y,max
  double peak_yaw_rate_ratio = 0;   ///< max |γ| / γ_max
  double rms_steer_rate_radps = 0;  ///< RMS of dδ/dt over time and the four wheels
  double rms_torque_rate_nmps = 0;  ///< RMS of dT/dt over time and the four wheels
  Statistics solve_time_us;         ///< QP solve time over MPC steps [µs]
  Statistics step_time_us;          ///< whole MPC step (linearise, condense, QP, map) [µs]
  Statistics qp_iterations;         ///< active-set changes / IPM steps per MPC step
  double closed_loop_cost = 0;      ///< Σ of the common stage cost over the MPC samples
  int mpc_steps = 0;
  int qp_failures = 0;     ///< MPC steps whose QP status was not "solved"
  int fallbacks = 0;       ///< MPC steps that applied the fallback command
  bool completed = false;  ///< false: diverged, left the corridor or non-finite
  Termination termination = Termination::kFinished;  ///< why the run ended
  double distance_m = 0;                             ///< distance travelled along the path
  double sim_time_s = 0;
  double wall_time_s = 0;

  /// Every metric in summary.json order, in the visitor style of
  /// fmpc/common/options.hpp: v.Field(key, value, FieldSpec) with a double,
  /// int, bool or std::string value, v.Section(key, Statistics). The one
  /// listing of the metric names (JSON writer, printed table).
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("rms_lateral_error_m", self.rms_lateral_error_m,
            {.unit = "m", .doc = "RMS of the lateral error e"});
    v.Field("max_lateral_error_m", self.max_lateral_error_m, {.unit = "m", .doc = "max |e|"});
    v.Field("rms_heading_error_rad", self.rms_heading_error_rad,
            {.unit = "rad", .doc = "RMS of the heading error"});
    v.Field("max_heading_error_rad", self.max_heading_error_rad,
            {.unit = "rad", .doc = "max |heading error|"});
    v.Field("rms_speed_error_mps", self.rms_speed_error_mps,
            {.unit = "m/s", .doc = "RMS of the speed error"});
    v.Field("max_speed_error_mps", self.max_speed_error_mps,
            {.unit = "m/s", .doc = "max |speed error|"});
    v.Field("peak_vy_ratio", self.peak_vy_ratio, {.unit = "-", .doc = "max |v_y| / v_y,max"});
    v.Field("peak_yaw_rate_ratio", self.peak_yaw_rate_ratio,
            {.unit = "-", .doc = "max |yaw rate| / yaw_rate_max"});
    v.Field("rms_steer_rate_radps", self.rms_steer_rate_radps,
            {.unit = "rad/s", .doc = "RMS of the steer rate over time and the four wheels"});
    v.Field("rms_torque_rate_nmps", self.rms_torque_rate_nmps,
            {.unit = "N m/s", .doc = "RMS of the torque rate over time and the four wheels"});
    v.Field("closed_loop_cost", self.closed_loop_cost,
            {.unit = "-",
             .doc = "common cost (LTV weights and slack penalty) summed over the MPC samples"});
    v.Section("solve_time_us", self.solve_time_us);
    v.Section("step_time_us", self.step_time_us);
    v.Section("qp_iterations", self.qp_iterations);
    v.Field("mpc_steps", self.mpc_steps, {.unit = "-", .doc = "number of MPC steps"});
    v.Field("qp_failures", self.qp_failures,
            {.unit = "-", .doc = "MPC steps whose QP status was not solved"});
    v.Field("fallbacks", self.fallbacks,
            {.unit = "-", .doc = "MPC steps that applied the fallback command"});
    v.Field("completed", self.completed,
            {.doc = "false: diverged, left the corridor or non-finite"});
    v.Choice("termination", self.termination, std::span(kTerminationNames),
             {.doc = "why the run ended"});
    v.Field("distance_m", self.distance_m,
            {.unit = "m", .doc = "distance travelled along the path"});
    v.Field("sim_time_s", self.sim_time_s, {.unit = "s", .doc = "simulated time"});
    v.Field("wall_time_s", self.wall_time_s, {.unit = "s", .doc = "wall time of the run"});
  }
};

/// The metrics of a run fed one row per allocation step, in time order. Add
/// does not allocate while the MPC steps stay within the reserved count.
/// `completed`, `termination` and `wall_time_s` are the runner's to fill.
class MetricsAccumulator {
 public:
  /// Reserves room for the statistics of `mpc_steps` MPC steps.
  explicit MetricsAccumulator(std::size_t mpc_steps = 0);
  void Add(const LogRow& row);
  /// The metrics of the rows added so far (zeros when none).
  [[nodiscard]] Metrics Finish();

 private:
  Metrics m_;
  double se_ = 0, spsi_ = 0, sv_ = 0, steer2_ = 0, torque2_ = 0;
  std::size_t rows_ = 0, rate_samples_ = 0;
  double first_t_ = 0, previous_t_ = 0, previous_v_ = 0;  // of the rows before [s, m/s]
  WheelArray previous_delta_{}, previous_torque_{};
  std::vector<double> solve_times_, step_times_, iterations_;
};

/// Metrics of the rows of one run (every allocation step, in time order):
/// MetricsAccumulator fed each row.
Metrics ComputeMetrics(std::span<const LogRow> rows);

/// Mean, p50, p99 and max of `values` (sorts them); zeros when empty.
Statistics Summarize(std::vector<double>& values);

/// Percentile by linear interpolation between order statistics (q in [0, 1]).
double Percentile(std::span<const double> sorted, double q);

}  // namespace fmpc::sim
