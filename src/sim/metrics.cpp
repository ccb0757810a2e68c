#include "fmpc/sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fmpc::sim {

double Percentile(std::span<const double> sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

Statistics Summarize(std::vector<double>& values) {
  Statistics s;
  if (values.empty()) return s;
  double sum = 0;
  for (double v : values) sum += v;
  s.mean = sum / static_cast<double>(values.size());
  std::sort(values.begin(), values.end());
  s.p50 = Percentile(values, 0.5);
  s.p99 = Percentile(values, 0.99);
  s.max = values.back();
  return s;
}

Metrics ComputeMetrics(std::span<const LogRow> rows) {
  Metrics m;
  if (rows.empty()) return m;
  double se = 0, spsi = 0, sv = 0, steer2 = 0, torque2 = 0;
  std::size_t rate_samples = 0;
  std::vector<double> solve_times, step_times, iterations;
  const auto mpc_rows = static_cast<std::size_t>(
      std::count_if(rows.begin(), rows.end(), [](const LogRow& r) { return r.mpc_step != 0; }));
  for (std::vector<double>* v : {&solve_times, &step_times, &iterations}) v->reserve(mpc_rows);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const LogRow& r = rows[k];
    se += r.e * r.e;
    spsi += r.heading_error * r.heading_error;
    sv += r.speed_error * r.speed_error;
    m.max_lateral_error_m = std::max(m.max_lateral_error_m, std::abs(r.e));
    m.max_heading_error_rad = std::max(m.max_heading_error_rad, std::abs(r.heading_error));
    m.max_speed_error_mps = std::max(m.max_speed_error_mps, std::abs(r.speed_error));
    if (r.vy_limit > 0) m.peak_vy_ratio = std::max(m.peak_vy_ratio, std::abs(r.vy) / r.vy_limit);
    if (r.yaw_rate_limit > 0) {
      m.peak_yaw_rate_ratio =
          std::max(m.peak_yaw_rate_ratio, std::abs(r.yaw_rate) / r.yaw_rate_limit);
    }
    if (k > 0) {
      const LogRow& p = rows[k - 1];
      const double dt = r.t - p.t;
      if (dt > 0) {
        for (std::size_t w = 0; w < 4; ++w) {
          const double dd = (r.delta[w] - p.delta[w]) / dt;
          const double dq = (r.torque[w] - p.torque[w]) / dt;
          steer2 += dd * dd;
          torque2 += dq * dq;
          ++rate_samples;
        }
      }
      // ∫ V dt (trapezoid): the model's ṡ = V, and it needs no seam handling.
      m.distance_m += 0.5 * (r.v_tangential + p.v_tangential) * dt;
    }
    if (r.mpc_step != 0) {
      ++m.mpc_steps;
      solve_times.push_back(r.solve_time_us);
      step_times.push_back(r.step_time_us);
      iterations.push_back(r.qp_iterations);
      if (r.status != "solved") ++m.qp_failures;
      if (r.fallback != 0) ++m.fallbacks;
    }
  }
  const auto n = static_cast<double>(rows.size());
  m.rms_lateral_error_m = std::sqrt(se / n);
  m.rms_heading_error_rad = std::sqrt(spsi / n);
  m.rms_speed_error_mps = std::sqrt(sv / n);
  if (rate_samples > 0) {
    m.rms_steer_rate_radps = std::sqrt(steer2 / static_cast<double>(rate_samples));
    m.rms_torque_rate_nmps = std::sqrt(torque2 / static_cast<double>(rate_samples));
  }
  m.solve_time_us = Summarize(solve_times);
  m.step_time_us = Summarize(step_times);
  m.qp_iterations = Summarize(iterations);
  m.sim_time_s = rows.back().t - rows.front().t;
  return m;
}

}  // namespace fmpc::sim
