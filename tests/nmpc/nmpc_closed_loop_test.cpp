// The NMPC in the closed loop, built by name through the factory once
// registered (the CLI's path): on the model-exact plant from an offset it
// completes without fallbacks and its closed-loop common cost is no worse
// than the LTV MPC's on the same problem (the LTV MPC solves a linearisation
// of the NMPC's problem).
#include <gtest/gtest.h>

#include "fmpc/nmpc/nmpc.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/runner.hpp"

namespace fmpc::nmpc {
namespace {

TEST(NmpcClosedLoop, RunsByNameAndMatchesTheLtvCost) {
  RegisterNmpc();
  const sim::ScenarioRunner runner(
      io::LoadScenario("paper", {"sim.plant=kinodynamic", "sim.duration=0.6", "initial.e=0.3"}));
  const sim::RunOutput nmpc = runner.Run("nmpc");
  const sim::RunOutput ltv = runner.Run("ltv_paper");
  ASSERT_TRUE(nmpc.metrics.completed);
  EXPECT_EQ(nmpc.metrics.fallbacks, 0);
  EXPECT_EQ(nmpc.metrics.qp_failures, 0);
  EXPECT_EQ(nmpc.label, "NMPC (IPOPT reference)");
  EXPECT_LT(nmpc.metrics.max_lateral_error_m, 0.31);
  EXPECT_LT(nmpc.metrics.closed_loop_cost, 1.02 * ltv.metrics.closed_loop_cost)
      << nmpc.metrics.closed_loop_cost << " vs " << ltv.metrics.closed_loop_cost;
}

}  // namespace
}  // namespace fmpc::nmpc
