// The NMPC in the closed loop, built by name through the factory once
// registered (the CLI's path): on the model-exact plant from an offset it
// completes without fallbacks and its closed-loop common cost is no worse
// than the LTV MPC's on the same problem (the LTV MPC solves a linearisation
// of the NMPC's problem).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fmpc/control/common_cost.hpp"
#include "fmpc/model/flat_maps.hpp"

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

namespace fmpc::nmpc {
namespace {

// controller.reference_gap: the NMPC, with a free force per sample (H_c =
// H_p, every input weighted), is the minimum of the common cost over a set
// that holds every plan, so a plan's gap is not negative (up to the stations,
// which the NMPC takes from its warm start and the plan's roll-out from
// itself), and a blocked plan (H_c = 1) is suboptimal somewhere; off, the
// column is 0. The second case crosses the paper's curvature jump on the
// twin-track plant, where the NMPC with the plan's H_c = 1 measured −4 % to
// −23 % (its one held force cannot follow the feedforward the FMPC's flat
// moves carry within the block).
TEST(NmpcClosedLoop, ReferenceGapIsNonNegativeAndOffByDefault) {
  RegisterNmpc();
  const std::vector<std::vector<std::string>> cases = {
      {"sim.plant=kinodynamic", "sim.duration=0.3", "initial.e=0.3"},
      {"initial.s=20", "sim.duration=1.0"}};
  for (const std::vector<std::string>& base : cases) {
    std::vector<std::string> on = base;
    on.emplace_back("controller.reference_gap=true");
    for (const char* kind : {"ltv_paper", "fmpc_paper"}) {
      const sim::RunOutput out = sim::ScenarioRunner(io::LoadScenario("paper", on)).Run(kind);
      double largest = 0.0;
      for (const sim::LogRow& r : out.rows) {
        if (r.mpc_step == 0) continue;
        EXPECT_GT(r.cost_gap, -1e-3) << kind << " " << base[0] << " t = " << r.t;
        largest = std::max(largest, r.cost_gap);
      }
      EXPECT_GT(largest, 0.01) << kind;
    }
  }
  const sim::RunOutput off =
      sim::ScenarioRunner(io::LoadScenario("paper", {"sim.duration=0.3"})).Run("ltv_paper");
  for (const sim::LogRow& r : off.rows) EXPECT_EQ(r.cost_gap, 0.0);
}

// controller.offset_free: a constant 1.5 kN side force on the straight of
// `paper` (model-exact plant). Without the estimator the NMPC settles at an
// offset (measured 0.21 m at 1.5 s); with it d̂ absorbs the force and the
// lateral error returns to zero (the offset-free property: at a steady state
// with a constant disturbance the estimator's residual, hence the error, is 0).
TEST(NmpcClosedLoop, OffsetFreeRemovesTheSteadyOffsetOfASideForce) {
  RegisterNmpc();
  const std::vector<std::string> base = {"sim.plant=kinodynamic", "sim.duration=1.5",
                                         "disturbance.side_force=1500"};
  auto final_error = [&](const char* offset_free) {
    std::vector<std::string> set = base;
    set.emplace_back(std::string("controller.offset_free=") + offset_free);
    const sim::RunOutput out = sim::ScenarioRunner(io::LoadScenario("paper", set)).Run("nmpc");
    EXPECT_TRUE(out.metrics.completed);
    EXPECT_EQ(out.metrics.fallbacks, 0);
    return out.rows.back().e;
  };
  const double with = final_error("true");
  const double without = final_error("false");
  EXPECT_GT(std::abs(without), 0.15);
  EXPECT_LT(std::abs(with), 0.01);
}

// The NMPC's own plan evaluated by control::PlanCost costs its objective
// (one implementation of the cost and the roll-out on both sides).
TEST(NmpcClosedLoop, PlanCostOfTheNmpcSolutionIsItsObjective) {
  const sim::Scenario sc = io::LoadScenario("paper", {"initial.e=0.3"});
  const sim::ScenarioRunner runner(sc);
  NmpcController c(sc.controller, runner.reference(), 1.0);
  const control::Measurement m{0.0,
                               model::MeasurementFromState(model::State(0.3, 0.0, 0.0, 0.0, 0.0),
                                                           runner.reference().At(10.0))};
  c.Reset(m);
  for (int k = 0; k < 3; ++k) (void)c.Step(m);  // the stations settle on the solution
  const NmpcSolution& s = c.solution();
  const int hp = sc.controller.horizon.prediction_steps;
  Eigen::Matrix3Xd forces(3, hp);
  for (int i = 0; i < hp; ++i) forces.col(i) = s.inputs.col(std::min<int>(i, s.inputs.cols() - 1));
  const double plan = control::PlanCost(sc.controller, runner.reference(), 1.0, s.states.col(0),
                                        s.refs[0], c.last().vx, forces);
  EXPECT_NEAR(plan, s.objective, 1e-6 * s.objective);
}

}  // namespace
}  // namespace fmpc::nmpc
