// Tests of the real-time iteration `nmpc_rti` (LtvController with
// LtvLinearisation::kRealTimeIteration; docs/theory.md §12): the exact
// sensitivities of its RK4 map, its convergence to a stationary point of the
// nonlinear single-shooting cost when iterated at a fixed state, and no heap
// use in Step. Its closed loop runs in tests/sim/closed_loop_test.cpp.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "fmpc/control/factory.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "support/heap_counter.hpp"
#include "support/rk4.hpp"
#include "support/test_references.hpp"

namespace fmpc::control {
namespace {

constexpr double kSpeed = 15.0;  // reference speed [m/s]
// The nonlinear prediction model of the MPC problem (docs/theory.md §12): RK4
// with this many substeps per T_s, the reference held at the step's station.
constexpr int kSubsteps = 4;

model::Reference CurveReference() {
  return testing::SegmentReference({geometry::Line(40.0), geometry::Arc(0.02, 300.0)}, kSpeed, 0.1);
}

// Taken at time t on the arc (station 70 m), off the reference in every state.
Measurement OffsetMeasurement(const model::Reference& ref, double t) {
  model::State x;
  x << 0.5, 0.05, 0.8, 0.3, kSpeed * 0.02 + 0.05;
  return {t, model::MeasurementFromState(x, ref.At(70.0))};
}

// nmpc_rti's options without the features that add terms to the cost
// (offset-free target correction, force-rate slacks): H_c = H_p = hp.
ControllerOptions RtiOptions(int hp) {
  ControllerOptions o = PaperOptions({});
  o.horizon.prediction_steps = hp;
  o.horizon.control_steps = hp;
  o.ltv.linearisation = LtvLinearisation::kRealTimeIteration;
  o.qp.full_kkt_check = true;
  return o;
}

// The nonlinear single-shooting cost of the MPC problem at the stations
// `refs` (held as parameters, as in every QP of the iteration):
//   ½ Σ_{i=1..Hp} q·(e_i², ψ̃_i², ṽ_i²) + ½ Σ_{i=0..Hp−1} (u_i − u*_i)ᵀ R (u_i − u*_i),
//   x_{i+1} = RK4 of the full (3)-(7) (v_x consistent with the state, the
//   real-time iteration's model) from x_0, over T_s.
struct ShootingCost {
  std::vector<model::ReferencePoint> refs;
  model::ModelParams params;
  model::State x0;
  ControllerOptions o;

  [[nodiscard]] double operator()(const Eigen::VectorXd& u) const {
    const int hp = o.horizon.prediction_steps;
    const Eigen::Vector3d q(o.ltv.q_e, o.ltv.q_psi, o.ltv.q_v);
    const Eigen::Vector3d r(o.ltv.r_fx, o.ltv.r_fy, o.ltv.r_mz);
    model::State x = x0;
    double cost = 0.0;
    for (int i = 0; i < hp; ++i) {
      const model::ReferencePoint& ref = refs[static_cast<std::size_t>(i)];
      const model::Input ui = u.segment<3>(3 * i);
      const Eigen::Vector3d du = ui - model::ReferenceInput(ref, params);
      cost += 0.5 * r.dot(du.cwiseAbs2());
      x = fmpc::testing::IntegrateRk4(
          [&](const model::State& s) -> model::State {
            return model::Derivative(s, ui, ref, params);
          },
          x, o.horizon.sample_time, kSubsteps);
      cost += 0.5 * (q(0) * x.e() * x.e() + q(1) * x.psi() * x.psi() + q(2) * x.v() * x.v());
    }
    return cost;
  }

  // Central differences, step h [N, N m] per input.
  [[nodiscard]] Eigen::VectorXd Gradient(const Eigen::VectorXd& u, double h) const {
    Eigen::VectorXd g(u.size());
    for (Eigen::Index j = 0; j < u.size(); ++j) {
      Eigen::VectorXd up = u, um = u;
      up(j) += h;
      um(j) -= h;
      g(j) = ((*this)(up) - (*this)(um)) / (2 * h);
    }
    return g;
  }
};

// The derivatives of the RK4 map against central differences of the map
// itself, with the lag model on (so that ∂x⁺/∂a is not zero).
TEST(NmpcRti, RolloutSensitivitiesMatchCentralDifferences) {
  ControllerOptions o = RtiOptions(10);
  o.lag_model = true;
  const model::Reference ref = CurveReference();
  const LtvController c(o, ref, 1.0, {}, "nmpc_rti");
  const model::ReferencePoint r = ref.At(70.0);
  model::State x;
  x << 0.4, 0.05, 0.6, 0.3, 0.25;
  const Eigen::Vector3d u0 = model::ReferenceInput(r, ref.params());
  const AppliedInput in{u0 + Eigen::Vector3d(300, 900, 500), u0, Eigen::Vector3d(50, -80, 30)};
  StepSensitivity s;
  const model::State next = c.Rollout(x, in, r, kSpeed, &s);
  EXPECT_EQ(next, c.Rollout(x, in, r, kSpeed));  // the state does not depend on asking
  auto check = [&](const Eigen::MatrixXd& analytic, auto perturbed, double h, const char* what) {
    for (Eigen::Index k = 0; k < analytic.cols(); ++k) {
      const Vector5d fd = (perturbed(k, h) - perturbed(k, -h)) / (2 * h);
      const double scale = std::max(fd.cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT((analytic.col(k) - fd).cwiseAbs().maxCoeff(), 1e-7 * scale) << what << " " << k;
    }
  };
  check(
      s.dx,
      [&](Eigen::Index k, double h) {
        model::State xp = x;
        xp(k) += h;
        return Vector5d(c.Rollout(xp, in, r, kSpeed));
      },
      1e-5, "d/dx");
  check(
      s.dcommand,
      [&](Eigen::Index k, double h) {
        AppliedInput p = in;
        p.command(k) += h;
        return Vector5d(c.Rollout(x, p, r, kSpeed));
      },
      1.0, "d/dcommand");
  check(
      s.dlag,
      [&](Eigen::Index k, double h) {
        AppliedInput p = in;
        p.lag(k) += h;
        return Vector5d(c.Rollout(x, p, r, kSpeed));
      },
      1.0, "d/dlag");
}

// Iterated at one state (Step with the same time stamp), the real-time
// iteration is a full-step Gauss-Newton method on the nonlinear MPC problem:
// its steps shrink geometrically and its fixed point is a stationary point of
// the nonlinear single-shooting cost (central differences of the roll-out),
// here with every constraint inactive.
TEST(NmpcRti, IteratingAtAFixedStateConvergesToAStationaryPoint) {
  const int hp = 10;
  const ControllerOptions o = RtiOptions(hp);
  const model::Reference ref = CurveReference();
  LtvController c(o, ref, 1.0, {}, "nmpc_rti");
  const Measurement m = OffsetMeasurement(ref, 1.0);
  c.Reset(m);
  std::vector<double> steps;
  Eigen::VectorXd z_prev;
  for (int k = 0; k < 12; ++k) {
    const StepResult& res = c.Step(m);
    ASSERT_EQ(res.qp.status, qp::QpStatus::kSolved) << k;
    ASSERT_FALSE(res.fallback) << k;
    const Eigen::VectorXd z = c.data().z.head(3 * hp);
    if (k > 0) steps.push_back((z - z_prev).cwiseAbs().maxCoeff());
    z_prev = z;
  }
  const Eigen::VectorXd u_star = z_prev;
  // Geometric decrease down to the round-off floor of the forces.
  const double floor = 1e-10 * u_star.cwiseAbs().maxCoeff();
  ASSERT_GT(steps.front(), 1e3 * floor);  // the first iterations move
  for (std::size_t k = 1; k < steps.size() && steps[k - 1] > floor; ++k) {
    std::printf("nmpc_rti: iteration %zu, |step| = %.3g N\n", k, steps[k - 1]);
    EXPECT_LT(steps[k], 0.5 * steps[k - 1]) << "iteration " << k;
  }
  EXPECT_LT(steps.back(), floor);

  // The constraints are inactive: no slack, |v_y|, |γ| inside their limits.
  const MpcData& data = c.data();
  EXPECT_EQ(data.z.tail(c.horizon().slacks()).cwiseAbs().maxCoeff(), 0.0);
  const auto [vy_limit, yaw_limit] = c.Limits(m.body.vx);
  const ShootingCost cost{data.refs, ref.params(), c.last().location.states.x, o};
  model::State xi = cost.x0;
  for (int i = 0; i < hp; ++i) {
    xi = c.Rollout(xi, AppliedInput{.command = u_star.segment<3>(3 * i)},
                   data.refs[static_cast<std::size_t>(i)], m.body.vx);
    EXPECT_LT(std::abs(xi.vy()), 0.9 * vy_limit) << i;
    EXPECT_LT(std::abs(xi.gamma()), 0.9 * yaw_limit) << i;
  }

  // Stationarity, relative to the size of the two terms that balance there
  // (the input cost's gradient R (u − u*)).
  Eigen::VectorXd input_term(3 * hp);
  for (int i = 0; i < hp; ++i) {
    const Eigen::Vector3d r(o.ltv.r_fx, o.ltv.r_fy, o.ltv.r_mz);
    input_term.segment<3>(3 * i) =
        r.cwiseProduct(u_star.segment<3>(3 * i) -
                       model::ReferenceInput(data.refs[static_cast<std::size_t>(i)], ref.params()));
  }
  const Eigen::VectorXd grad = cost.Gradient(u_star, 1.0);
  const double relative = grad.norm() / input_term.norm();
  std::printf("nmpc_rti: |grad J| / |R (u - u*)| = %.3g at the fixed point\n", relative);
  EXPECT_LT(relative, 1e-6);
  // The check can fail: at the cold start (the reference inputs) it does not hold.
  Eigen::VectorXd u_ref(3 * hp);
  for (int i = 0; i < hp; ++i) {
    u_ref.segment<3>(3 * i) =
        model::ReferenceInput(data.refs[static_cast<std::size_t>(i)], ref.params());
  }
  EXPECT_GT(cost.Gradient(u_ref, 1.0).norm(), 1e3 * grad.norm());
}

// Under a computation delay the second sample reads the first one's
// measurement again, one sample older: a new sample, not a second iteration
// at the first (the same time stamp and the same age). Its delay compensation
// predicts that measurement over one sample with the first sample's input,
// and before the first sample the history holds the input that keeps the
// reference. (It was taken for a repeat: the history went back to its
// uninitialised start, and the present state came out non-finite.)
TEST(NmpcRti, AComputationDelaysSecondSampleIsANewSample) {
  ControllerOptions o = RtiOptions(10);
  o.delay_compensation = true;
  const model::Reference ref = CurveReference();
  LtvController c(o, ref, 1.0, {}, "nmpc_rti");
  const Measurement m0 = OffsetMeasurement(ref, 0.0);
  c.Reset(m0);
  const Eigen::Vector3d held = model::ReferenceInput(ref.At(c.data().s_prev), ref.params());
  ASSERT_GT(held.norm(), 1.0);  // on the arc: the reference's lateral force
  for (std::size_t j = 0; j < c.data().history.applied.size(); ++j) {
    EXPECT_EQ(c.data().history.applied[j], held) << j;
    EXPECT_EQ(c.data().history.lag_applied[j], held) << j;
  }
  ASSERT_EQ(c.Step(m0).qp.status, qp::QpStatus::kSolved);
  const Eigen::Vector3d u0 = c.data().z.head<3>();

  Measurement m1 = m0;
  m1.age = o.horizon.sample_time;
  for (int k = 0; k < 2; ++k) {  // the new sample, then a second iteration at it
    const StepResult& r = c.Step(m1);
    ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved) << k;
    ASSERT_FALSE(r.fallback) << k;
    EXPECT_EQ(c.data().history.applied[1], u0) << k;  // the first sample's input stays
    const model::State present =
        c.Rollout(r.location.states.x, AppliedInput{.command = u0}, r.location.ref, m1.body.vx);
    const double error = (c.data().xbar.col(0) - present).cwiseAbs().maxCoeff();
    EXPECT_LT(error, 1e-12 * (1.0 + present.cwiseAbs().maxCoeff())) << k;
  }
}

// The full nmpc_rti (offset-free, force limits and rates, the factory's
// options) steps without heap use, both on new samples and when iterated.
TEST(NmpcRti, StepUsesNoHeap) {
  const model::Reference ref = CurveReference();
  const std::unique_ptr<Controller> c = MakeController("nmpc_rti", ControllerOptions{}, ref, 1.0,
                                                       CapabilityOf(vehicle::VehicleParams{}));
  std::vector<Measurement> ms;
  for (int k = 0; k < 16; ++k) {
    model::State x = model::State::Zero();
    x.e() = 0.6 * std::sin(0.7 * k);
    x.vy() = 1.2 * std::cos(0.5 * k);
    x.gamma() = kSpeed * 0.02;
    // Every fourth measurement repeats the last time stamp: a second iteration.
    const double t = 0.05 * (k - k / 4);
    ms.push_back({t, model::MeasurementFromState(x, ref.At(60.0 + 0.7 * k))});
  }
  c->Reset(ms[0]);
  for (const Measurement& m : ms) c->Step(m);  // warm-up
  for (Measurement& m : ms) m.t += 1.0;
  int iterations = 0;
  const fmpc::testing::HeapCounter counter;
  for (const Measurement& m : ms) {
    const StepResult& r = c->Step(m);
    iterations += r.qp.iterations;
    EXPECT_TRUE(r.force.allFinite());
    EXPECT_TRUE(c->Force(m).allFinite());
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(iterations, 0);
}

}  // namespace
}  // namespace fmpc::control
