// The common cost (control/common_cost.hpp) against hand-computed values.
#include "fmpc/control/common_cost.hpp"

#include <gtest/gtest.h>

namespace fmpc::control {
namespace {

TEST(CommonCost, StageCostIsTheLtvCostByHand) {
  const ControllerOptions o;  // the paper's LTV weights, ρ = 1e6
  const CommonCostWeights w = CommonWeights(o);
  model::State x;
  x << 0.1, 0.02, 0.5, 0.3, 0.1;
  const model::Input u_ref(1000.0, -200.0, 50.0);
  const model::Input u(1100.0, -250.0, 70.0);
  // ½(10225·0.01 + 28846·0.0004 + 12220·0.25) + ½(3.41e-4·1e4 + 2.13e-4·2500 + 4.5e-3·400)
  const double tracking = 0.5 * (102.25 + 11.5384 + 3055.0);
  const double input = 0.5 * (3.41 + 0.5325 + 1.8);
  EXPECT_NEAR(ClosedLoopStageCost(w, x, u, u_ref, {1.0, 1.0}), tracking + input, 1e-9);
  // |v_y| = 0.3 over v_y,max = 0.25 and |γ| = 0.1 over γ_max = 0.08: ρ·(0.05 + 0.02).
  EXPECT_NEAR(ClosedLoopStageCost(w, x, u, u_ref, {0.25, 0.08}),
              tracking + input + 1e6 * (0.05 + 0.02), 1e-6);
  EXPECT_DOUBLE_EQ(ClosedLoopStageCost(w, model::State::Zero(), u_ref, u_ref, {1.0, 1.0}), 0.0);
}

TEST(CommonCost, WeightsFollowTheLtvOptions) {
  ControllerOptions o;
  o.ltv.q_e = 2.0;
  o.ltv.r_mz = 3.0;
  o.limits.slack_penalty = 7.0;
  const CommonCostWeights w = CommonWeights(o);
  EXPECT_EQ(w.q(0), 2.0);
  EXPECT_EQ(w.r(2), 3.0);
  EXPECT_EQ(w.slack_penalty, 7.0);
}

}  // namespace
}  // namespace fmpc::control
