// nmpc_rti iterated at a fixed state against nmpc's solution from the same
// state, reference and options (models: docs/theory.md §11.2 and §12).
//
// The two solve the same problem: cost, soft constraints, stations, input
// blocking and model -- (3)-(7) by RK4 with v_x consistent with the state
// (model::ConsistentVxOf; LtvController::Rollout in the RTI mode, nmpc's
// shooting map). The RTI's fixed point is nmpc's solution, to the round-off
// of each; both are stationary points of the test's own reduced cost
// (RK4 and central differences), and neither is one of the LTV MPC's model
// with v_x held at the measurement (which the RTI used before).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "fmpc/control/common_cost.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "fmpc/nmpc/nmpc.hpp"
#include "support/rk4.hpp"
#include "support/test_references.hpp"

namespace fmpc::nmpc {
namespace {

constexpr double kSpeed = 15.0;  // reference speed [m/s]
constexpr int kHp = 10;
constexpr int kSubsteps = 4;  // RK4 substeps per sample, as both controllers integrate

double MaxAbs(const Eigen::VectorXd& v) {
  double m = 0.0;
  for (Eigen::Index k = 0; k < v.size(); ++k) m = std::max(m, std::abs(v(k)));
  return m;
}

// The reduced (single-shooting) cost of the common problem over the H_c free
// moves U (3 H_c): the common cost of the RK4 roll-out of (3)-(7) from x0,
// the reference held at the stations `refs`, v_x consistent with the state
// (nmpc's model) or held at vx (the RTI's model).
struct ReducedProblem {
  control::CommonCostWeights w;
  std::vector<model::ReferencePoint> refs;
  model::ModelParams params;
  model::State x0;
  double vx = 0.0;
  bool consistent_vx = true;
  int hc = 1;
  double ts = 0.05;

  [[nodiscard]] double Cost(const Eigen::VectorXd& u) const {
    model::State x = x0;
    double j = 0.0;
    for (int i = 0; i < kHp; ++i) {
      const model::ReferencePoint& r = refs[static_cast<std::size_t>(i)];
      const model::Input ui = u.segment<3>(3 * std::min(i, hc - 1));
      if (i < hc) j += control::InputStageCost<double>(w, ui, model::ReferenceInput(r, params));
      x = fmpc::testing::IntegrateRk4(
          [&](const model::State& s) -> model::State {
            return consistent_vx ? model::Derivative(s, ui, r, params)
                                 : model::Derivative(s, ui, r, params, vx);
          },
          x, ts, kSubsteps);
      j += control::TrackingStageCost<double>(w, x);
    }
    return j;
  }

  // Central differences with step h [N, N m] (truncation ~h² J''' ≪ 1e-8).
  [[nodiscard]] Eigen::VectorXd Gradient(const Eigen::VectorXd& u, double h = 0.1) const {
    Eigen::VectorXd g(u.size());
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      Eigen::VectorXd up = u, um = u;
      up(k) += h;
      um(k) -= h;
      g(k) = (Cost(up) - Cost(um)) / (2.0 * h);
    }
    return g;
  }
};

struct Case {
  Eigen::VectorXd rti;    // the RTI's fixed point, 3 H_c
  Eigen::VectorXd nmpc;   // nmpc's solution
  ReducedProblem common;  // nmpc's problem (consistent v_x)
  double rti_last_step = 0.0;
};

// Both controllers from the same measurement on a 1/50 m arc at 15 m/s, with
// the paper's options (the v_y and γ soft limits of both on) and H_p = 10.
Case Solve(int hc) {
  control::ControllerOptions o = control::PaperOptions({});
  o.horizon.prediction_steps = kHp;
  o.horizon.control_steps = hc;
  o.qp.full_kkt_check = true;
  control::ControllerOptions o_rti = o;
  o_rti.ltv.linearisation = control::LtvLinearisation::kRealTimeIteration;
  const model::Reference ref =
      testing::SegmentReference({geometry::Line(40.0), geometry::Arc(0.02, 300.0)}, kSpeed, 0.1);
  model::State x;
  x << 0.5, 0.05, 0.8, 0.3, kSpeed * 0.02 + 0.05;
  const control::Measurement m{1.0, model::MeasurementFromState(x, ref.At(70.0))};

  control::LtvController rti(o_rti, ref, 1.0, {}, "nmpc_rti");
  rti.Reset(m);
  Case c;
  Eigen::VectorXd prev;
  for (int k = 0; k < 20; ++k) {  // the same time stamp: further iterations of one sample
    const control::StepResult& r = rti.Step(m);
    EXPECT_EQ(r.qp.status, qp::QpStatus::kSolved) << k;
    const Eigen::VectorXd z = rti.data().z.head(3 * hc);
    if (k > 0) c.rti_last_step = MaxAbs(z - prev);
    prev = z;
  }
  c.rti = prev;
  EXPECT_EQ(MaxAbs(rti.data().z.tail(rti.horizon().slacks())), 0.0);  // limits inactive

  NmpcController nmpc(o, ref, 1.0);
  nmpc.Reset(m);
  EXPECT_EQ(nmpc.Step(m).qp.status, qp::QpStatus::kSolved);
  const NmpcSolution& s = nmpc.solution();
  EXPECT_TRUE(s.converged);
  EXPECT_LT(MaxAbs(s.slacks), 1e-6);
  c.nmpc = Eigen::Map<const Eigen::VectorXd>(s.inputs.data(), 3 * hc);

  // Stations: the two differ (nmpc's along its warm start, the RTI's along
  // its own solution) but on the arc every station has the same reference.
  for (std::size_t i = 0; i <= kHp; ++i) {
    const model::ReferencePoint &a = s.refs[i], &b = rti.data().refs[i];
    // (up to the round-off of the path's samples)
    EXPECT_NEAR(a.kappa, b.kappa, 1e-12) << i;
    EXPECT_NEAR(a.v, b.v, 1e-12) << i;
    EXPECT_NEAR(a.dv, b.dv, 1e-12) << i;
    EXPECT_NEAR(a.psi_pv, b.psi_pv, 1e-12) << i;
    EXPECT_NEAR(a.dpsi_pv, b.dpsi_pv, 1e-12) << i;
  }
  c.common = {control::CommonWeights(o),
              s.refs,
              ref.params(),
              rti.last().location.states.x,
              m.body.vx,
              true,
              hc,
              o.horizon.sample_time};
  return c;
}

// Tolerances [N, N m]. The RTI's fixed point carries the round-off of its
// condensed QP, cond(H) ε |U| with cond(H) ≈ q/r ≈ 1e8: about 1e-8 |U|, 4e-5 N
// here (measured 3.4e-6 N).
constexpr double kRtiStationarity = 4e-5;  // |∂J/∂U_k| / (r_k · 1 N)
// IPOPT stops at a scaled NLP error of 1e-8 (tol; the dual infeasibility is
// scaled by s_d ≥ 1 from the multipliers): a reduced gradient |∇J| of order
// 1e-8 s_d, so an error of |∇J| / λ_min(∇²J) in U, λ_min ≥ min r_k ≈ 2e-4
// 1/N²: 5e-5 s_d N. Measured: stationarity 9e-6 and 1.3e-4 r_k·1 N.
constexpr double kNmpcStationarity = 1e-3;  // |∂J/∂U_k| / (r_k · 1 N)
constexpr double kNmpcAgreement = 1e-3;     // measured 8.8e-6 N (H_c = 10), 7.1e-5 N (H_c = 1)

void CheckCase(int hc) {
  const Case c = Solve(hc);
  const double scale = MaxAbs(c.nmpc);
  ASSERT_LT(c.rti_last_step, 1e-10 * scale);  // the iteration has converged

  ReducedProblem held = c.common;
  held.consistent_vx = false;
  // Both are stationary points of the common problem (gradients relative to
  // the input cost's curvature times 1 N, r_k · 1 N), not of the held-v_x one.
  const Eigen::Vector3d r = c.common.w.r;
  auto relative = [&](const Eigen::VectorXd& g) {
    double worst = 0.0;
    for (Eigen::Index k = 0; k < g.size(); ++k) worst = std::max(worst, std::abs(g(k)) / r(k % 3));
    return worst;
  };
  const double g_nmpc = relative(c.common.Gradient(c.nmpc));
  const double g_rti = relative(c.common.Gradient(c.rti));
  const double g_held = relative(held.Gradient(c.rti));
  std::printf("H_c = %d: |U_rti - U_nmpc| = %.4g N (first move F_x %.3f / %.3f, M_z %.3f / %.3f)\n",
              hc, MaxAbs(c.rti - c.nmpc), c.rti(0), c.nmpc(0), c.rti(2), c.nmpc(2));
  std::printf("  stationarity / (r 1 N): nmpc %.3g, rti %.3g, rti on the held-v_x model %.3g\n",
              g_nmpc, g_rti, g_held);
  EXPECT_LT(g_nmpc, kNmpcStationarity);
  EXPECT_LT(g_rti, kRtiStationarity);
  EXPECT_GT(g_held, 1.0);  // the check can tell the two models apart
  // The same point: within what IPOPT's 1e-8 leaves (the RTI's error is smaller).
  EXPECT_LT(MaxAbs(c.rti - c.nmpc), kNmpcAgreement);
}

TEST(NmpcRtiConvergence, FixedPointIsNmpcsSolution) { CheckCase(kHp); }

TEST(NmpcRtiConvergence, FixedPointIsNmpcsSolutionWithBlocking) { CheckCase(1); }

}  // namespace
}  // namespace fmpc::nmpc
