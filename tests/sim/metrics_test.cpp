#include "fmpc/sim/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <vector>

#include "fmpc/scenario/results.hpp"

namespace fmpc::sim {
namespace {

// A sinusoidal lateral error e = A sin(ω t) over whole periods has RMS A/√2
// and max A; a steering ramp δ = c t has rate c on every wheel.
TEST(Metrics, ClosedFormsOfSyntheticSignals) {
  const double dt = 1e-3, amplitude = 0.2, omega = 2 * std::numbers::pi;
  std::vector<LogRow> rows;
  for (int k = 0; k <= 2000; ++k) {
    LogRow r;
    r.t = k * dt;
    r.e = amplitude * std::sin(omega * r.t);
    r.heading_error = -0.01;
    r.speed_error = 0.0;
    r.vy = 0.3;
    r.vy_limit = 0.6;
    r.yaw_rate = -0.2;
    r.yaw_rate_limit = 0.8;
    r.v_tangential = 10.0;
    r.delta.fill(0.05 * r.t);
    r.torque.fill(100.0);
    if (k % 50 == 0) {
      r.mpc_step = 1;
      r.solve_time_us = k % 100 == 0 ? 2.0 : 4.0;
      r.qp_iterations = k % 100 == 0 ? 1 : 3;
      r.status = k == 1000 ? "max_iterations" : "solved";
      r.fallback = k == 1000 ? 1 : 0;
    }
    rows.push_back(r);
  }
  const Metrics m = ComputeMetrics(rows);
  EXPECT_NEAR(m.rms_lateral_error_m, amplitude / std::sqrt(2.0), 1e-4);
  EXPECT_NEAR(m.max_lateral_error_m, amplitude, 1e-6);
  EXPECT_NEAR(m.rms_heading_error_rad, 0.01, 1e-12);
  EXPECT_NEAR(m.peak_vy_ratio, 0.5, 1e-12);
  EXPECT_NEAR(m.peak_yaw_rate_ratio, 0.25, 1e-12);
  EXPECT_NEAR(m.rms_steer_rate_radps, 0.05, 1e-9);
  EXPECT_NEAR(m.rms_torque_rate_nmps, 0.0, 1e-12);
  EXPECT_EQ(m.mpc_steps, 41);
  EXPECT_EQ(m.qp_failures, 1);
  EXPECT_EQ(m.fallbacks, 1);
  EXPECT_EQ(m.qp_iterations.max, 3.0);
  EXPECT_NEAR(m.solve_time_us.max, 4.0, 1e-12);
  EXPECT_NEAR(m.solve_time_us.p50, 2.0, 1e-12);  // 21 of 41 samples are 2 µs
  EXPECT_NEAR(m.distance_m, 20.0, 1e-9);
  EXPECT_NEAR(m.sim_time_s, 2.0, 1e-12);
}

TEST(Metrics, PercentileInterpolates) {
  const std::vector<double> v{1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(Percentile(v, 0.5), 3.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.99), 4.96);
  EXPECT_DOUBLE_EQ(Percentile(v, 1.0), 5.0);
}

TEST(RunCsv, HeaderHasTheContractColumnsAndRowsMatch) {
  const std::string header = io::RunCsvHeader();
  for (const char* col : {"t",
                          "x",
                          "y",
                          "psi",
                          "vx",
                          "vy",
                          "yaw_rate",
                          "ax",
                          "ay",
                          "s",
                          "e",
                          "heading_error",
                          "speed_error",
                          "vy_limit",
                          "yaw_rate_limit",
                          "fx_cmd",
                          "fy_cmd",
                          "mz_cmd",
                          "fx",
                          "fy",
                          "mz",
                          "delta_fl",
                          "delta_fr",
                          "delta_rl",
                          "delta_rr",
                          "torque_fl",
                          "torque_fr",
                          "torque_rl",
                          "torque_rr",
                          "solve_time_us",
                          "qp_iterations",
                          "status"}) {
    EXPECT_NE(("," + header + ",").find(std::string(",") + col + ","), std::string::npos) << col;
  }
  std::vector<LogRow> rows(3);
  rows[1].t = 0.5;
  rows[2].delta[3] = -0.25;
  const std::string path = ::testing::TempDir() + "/run.csv";
  io::WriteRunCsv(path, rows);
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, header);
  int n = 0;
  const auto columns = std::count(header.begin(), header.end(), ',');
  while (std::getline(in, line)) {
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), columns);
    ++n;
  }
  EXPECT_EQ(n, 3);
}

}  // namespace
}  // namespace fmpc::sim
