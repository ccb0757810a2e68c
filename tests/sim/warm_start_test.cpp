// The shifted warm start of the full MPCs (controller.shifted_warm_start, on by
// default; docs/performance.md) on a shipped scenario: the QP solves the
// same problems (tests/control: ShiftedWarmStartSolvesTheSameQp), so the
// closed loop is the same up to the QP tolerance, in clearly fewer
// active-set changes per sample than the plain warm start.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/runner.hpp"

namespace fmpc::sim {
namespace {

class ShiftedWarmStartTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ShiftedWarmStartTest, SavesActiveSetChangesOnTheDoubleLaneChange) {
  const std::string controller = GetParam();
  auto run = [&](bool shifted) {
    const ScenarioRunner runner(io::LoadScenario(
        "double_lane_change",
        {"controller.horizon.control_steps=10",
         std::string("controller.shifted_warm_start=") + (shifted ? "true" : "false")}));
    return runner.Run(controller).metrics;
  };
  const Metrics shifted = run(true), plain = run(false);
  ASSERT_TRUE(shifted.completed && plain.completed);
  EXPECT_EQ(shifted.qp_failures, 0);
  std::printf("%s: QP iterations per sample, shifted %.3f, plain %.3f\n", controller.c_str(),
              shifted.qp_iterations.mean, plain.qp_iterations.mean);
  // Measured: fmpc 0.35 vs 1.02, ltv 0.59 vs 1.34 (docs/performance.md).
  EXPECT_LT(shifted.qp_iterations.mean, 0.6 * plain.qp_iterations.mean);
  EXPECT_NEAR(shifted.rms_lateral_error_m, plain.rms_lateral_error_m,
              1e-3 * plain.rms_lateral_error_m);
}

INSTANTIATE_TEST_SUITE_P(FullMpcs, ShiftedWarmStartTest, ::testing::Values("fmpc", "ltv"));

}  // namespace
}  // namespace fmpc::sim
