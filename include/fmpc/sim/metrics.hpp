// Run metrics (summary.json, DESIGN.md §9 and docs/outputs.md), computed from
// the logged rows of one closed-loop run.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fmpc/sim/log.hpp"

namespace fmpc::sim {

struct Statistics {
  double mean = 0, p50 = 0, p99 = 0, max = 0;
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
  int mpc_steps = 0;
  int qp_failures = 0;     ///< MPC steps whose QP status was not "solved"
  int fallbacks = 0;       ///< MPC steps that applied the fallback command
  bool completed = false;  ///< false: diverged, left the corridor or non-finite
  /// "finished"; "duration_before_laps" (sim.duration ran out before sim.laps
  /// laps; still completed); not completed: "left_corridor", "diverged", "non_finite"
  std::string termination;
  double distance_m = 0;  ///< distance travelled along the path
  double sim_time_s = 0;
  double wall_time_s = 0;

  /// Calls v(key, value) for every metric in summary.json order; value is a
  /// double, int, bool, std::string or Statistics. The one listing of the
  /// metric names (JSON writer, printed table).
  template <class V>
  void Visit(V&& v) const {
    v("rms_lateral_error_m", rms_lateral_error_m);
    v("max_lateral_error_m", max_lateral_error_m);
    v("rms_heading_error_rad", rms_heading_error_rad);
    v("max_heading_error_rad", max_heading_error_rad);
    v("rms_speed_error_mps", rms_speed_error_mps);
    v("max_speed_error_mps", max_speed_error_mps);
    v("peak_vy_ratio", peak_vy_ratio);
    v("peak_yaw_rate_ratio", peak_yaw_rate_ratio);
    v("rms_steer_rate_radps", rms_steer_rate_radps);
    v("rms_torque_rate_nmps", rms_torque_rate_nmps);
    v("solve_time_us", solve_time_us);
    v("step_time_us", step_time_us);
    v("qp_iterations", qp_iterations);
    v("mpc_steps", mpc_steps);
    v("qp_failures", qp_failures);
    v("fallbacks", fallbacks);
    v("completed", completed);
    v("termination", termination);
    v("distance_m", distance_m);
    v("sim_time_s", sim_time_s);
    v("wall_time_s", wall_time_s);
  }
};

/// Metrics of the rows of one run (the rows in time order, constant step).
/// `completed`, `termination` and `wall_time_s` are the runner's to fill.
Metrics ComputeMetrics(std::span<const LogRow> rows);

/// Mean, p50, p99 and max of `values` (sorts them); zeros when empty.
Statistics Summarize(std::vector<double>& values);

/// Percentile by linear interpolation between order statistics (q in [0, 1]).
double Percentile(std::span<const double> sorted, double q);

}  // namespace fmpc::sim
