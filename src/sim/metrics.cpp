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

MetricsAccumulator::MetricsAccumulator(std::size_t mpc_steps) {
  for (std::vector<double>* v : {&solve_times_, &step_times_, &iterations_}) v->reserve(mpc_steps);
}

void MetricsAccumulator::Add(const LogRow& r) {
  se_ += r.e * r.e;
  spsi_ += r.heading_error * r.heading_error;
  sv_ += r.speed_error * r.speed_error;
  m_.max_lateral_error_m = std::max(m_.max_lateral_error_m, std::abs(r.e));
  m_.max_heading_error_rad = std::max(m_.max_heading_error_rad, std::abs(r.heading_error));
  m_.max_speed_error_mps = std::max(m_.max_speed_error_mps, std::abs(r.speed_error));
  if (r.vy_limit > 0) m_.peak_vy_ratio = std::max(m_.peak_vy_ratio, std::abs(r.vy) / r.vy_limit);
  if (r.yaw_rate_limit > 0) {
    m_.peak_yaw_rate_ratio =
        std::max(m_.peak_yaw_rate_ratio, std::abs(r.yaw_rate) / r.yaw_rate_limit);
  }
  if (rows_ > 0) {
    const double dt = r.t - previous_t_;
    if (dt > 0) {
      for (std::size_t w = 0; w < 4; ++w) {
        const double dd = (r.delta[w] - previous_delta_[w]) / dt;
        const double dq = (r.torque[w] - previous_torque_[w]) / dt;
        steer2_ += dd * dd;
        torque2_ += dq * dq;
        ++rate_samples_;
      }
    }
    // ∫ V dt (trapezoid): the model's ṡ = V, and it needs no seam handling.
    m_.distance_m += 0.5 * (r.v_tangential + previous_v_) * dt;
  } else {
    first_t_ = r.t;
  }
  if (r.mpc_step != 0) {
    ++m_.mpc_steps;
    solve_times_.push_back(r.solve_time_us);
    step_times_.push_back(r.step_time_us);
    iterations_.push_back(r.qp_iterations);
    if (r.status != "solved") ++m_.qp_failures;
    if (r.fallback != 0) ++m_.fallbacks;
    m_.closed_loop_cost += r.stage_cost;
  }
  ++rows_;
  previous_t_ = r.t;
  previous_v_ = r.v_tangential;
  previous_delta_ = r.delta;
  previous_torque_ = r.torque;
}

Metrics MetricsAccumulator::Finish() {
  if (rows_ == 0) return Metrics{};
  Metrics m = m_;
  const auto n = static_cast<double>(rows_);
  m.rms_lateral_error_m = std::sqrt(se_ / n);
  m.rms_heading_error_rad = std::sqrt(spsi_ / n);
  m.rms_speed_error_mps = std::sqrt(sv_ / n);
  if (rate_samples_ > 0) {
    m.rms_steer_rate_radps = std::sqrt(steer2_ / static_cast<double>(rate_samples_));
    m.rms_torque_rate_nmps = std::sqrt(torque2_ / static_cast<double>(rate_samples_));
  }
  m.solve_time_us = Summarize(solve_times_);
  m.step_time_us = Summarize(step_times_);
  m.qp_iterations = Summarize(iterations_);
  m.sim_time_s = previous_t_ - first_t_;
  return m;
}

Metrics ComputeMetrics(std::span<const LogRow> rows) {
  MetricsAccumulator accumulator(static_cast<std::size_t>(
      std::count_if(rows.begin(), rows.end(), [](const LogRow& r) { return r.mpc_step != 0; })));
  for (const LogRow& row : rows) accumulator.Add(row);
  return accumulator.Finish();
}

}  // namespace fmpc::sim
