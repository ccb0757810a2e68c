// Run metrics (summary.json, DESIGN.md §9 and docs/outputs.md), computed from
// the logged rows of one closed-loop run.
#pragma once

#include <span>
#include <string>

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
  Statistics solve_time_us;         ///< over MPC steps
  double qp_iterations_mean = 0;
  int qp_iterations_max = 0;
  int mpc_steps = 0;
  int qp_failures = 0;      ///< MPC steps whose QP status was not "solved"
  int fallbacks = 0;        ///< MPC steps that applied the fallback command
  bool completed = false;   ///< false: diverged, left the corridor or non-finite
  std::string termination;  ///< "finished", "left_corridor", "diverged", "non_finite", ...
  double distance_m = 0;    ///< distance travelled along the path
  double sim_time_s = 0;
  double wall_time_s = 0;
};

/// Metrics of the rows of one run (the rows in time order, constant step).
/// `completed`, `termination` and `wall_time_s` are the runner's to fill.
Metrics ComputeMetrics(std::span<const LogRow> rows);

/// Percentile by linear interpolation between order statistics (q in [0, 1]).
double Percentile(std::span<const double> sorted, double q);

}  // namespace fmpc::sim
