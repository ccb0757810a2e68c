// Tests of the FMPC and the LTV MPC: a contract suite both must pass, the
// FMPC's unconstrained closed form, and the LTV's linearisation.
#include "fmpc/control/mpc.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "support/heap_counter.hpp"
#include "support/rk4.hpp"
#include "support/test_references.hpp"

namespace fmpc::control {
namespace {

constexpr double kSpeed = 15.0;

model::Reference MakeReference(double curvature, double speed = kSpeed) {
  return testing::SegmentReference({geometry::Line(40.0), geometry::Arc(curvature, 300.0)}, speed,
                                   0.1);
}

// A measurement at station s with tracking state x (pose on the path normal).
Measurement At(const model::Reference& ref, double s, const model::State& x) {
  return {0.0, model::MeasurementFromState(x, ref.At(s))};
}

// kind: "fmpc", "ltv", "nmpc_rti" (every feature as in o) or "fmpc_paper",
// "ltv_paper" (PaperOptions(o)).
std::unique_ptr<MpcController> Make(const std::string& kind, ControllerOptions o,
                                    model::Reference ref, double mu = 1.0) {
  if (kind.ends_with("_paper")) o = PaperOptions(o);
  if (kind == "nmpc_rti") {
    o.ltv.linearisation = LtvLinearisation::kRealTimeIteration;
    return std::make_unique<LtvController>(o, std::move(ref), mu, VehicleCapability{}, kind);
  }
  if (kind.starts_with("ltv")) return std::make_unique<LtvController>(o, std::move(ref), mu);
  return std::make_unique<FmpcController>(o, std::move(ref), mu);
}

class ContractTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ContractTest, ZeroErrorStaysZeroOnAStraightLine) {
  const model::Reference ref = MakeReference(0.0);
  ControllerOptions o;
  auto c = Make(GetParam(), o, ref);
  model::State x = model::State::Zero();
  const Measurement m = At(ref, 5.0, x);
  c->Reset(m);
  for (int k = 0; k < 3; ++k) {
    const StepResult& r = c->Step(m);
    EXPECT_EQ(r.qp.status, qp::QpStatus::kSolved);
    EXPECT_FALSE(r.fallback);
    EXPECT_LT(r.force.norm(), 1e-6) << r.force.transpose();
    EXPECT_LT(c->predicted().cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST_P(ContractTest, MirroredPathGivesMirroredCommands) {
  ControllerOptions o;
  model::State x;
  x << 0.3, 0.02, -0.4, 0.1, 0.05;
  auto left = Make(GetParam(), o, MakeReference(0.02));
  auto right = Make(GetParam(), o, MakeReference(-0.02));
  model::State xm = x;
  xm.e() = -x.e();
  xm.psi() = -x.psi();
  xm.vy() = -x.vy();
  xm.gamma() = -x.gamma();
  const Measurement ml = At(left->reference(), 60.0, x);
  const Measurement mr = At(right->reference(), 60.0, xm);
  left->Reset(ml);
  right->Reset(mr);
  for (int k = 0; k < 3; ++k) {
    const model::Input ul = left->Step(ml).force;
    const model::Input ur = right->Step(mr).force;
    EXPECT_NEAR(ul(0), ur(0), 1e-6 * (1 + std::abs(ul(0))));
    EXPECT_NEAR(ul(1), -ur(1), 1e-6 * (1 + std::abs(ul(1))));
    EXPECT_NEAR(ul(2), -ur(2), 1e-6 * (1 + std::abs(ul(2))));
  }
}

// A large initial lateral error on an arc: tight limits. Whenever the limits
// can be met (slack 0 is feasible), the predicted v_y and γ respect them.
TEST_P(ContractTest, SoftConstraintsRespectedWhenFeasible) {
  ControllerOptions o;
  o.limits.vy_factor = 0.004;  // v_y,max = 0.6 m/s at 15 m/s
  const model::Reference ref = MakeReference(0.02);
  auto c = Make(GetParam(), o, ref);
  model::State x = model::State::Zero();
  x.e() = 1.0;
  const Measurement m = At(ref, 80.0, x);
  c->Reset(m);
  for (int k = 0; k < 4; ++k) {
    const StepResult& r = c->Step(m);
    ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved);
    const int n = c->horizon().num_variables();
    const Eigen::VectorXd& z = c->qp().x();
    const double slack_vy = z(n - 2), slack_gamma = z(n - 1);
    if (slack_vy < 1e-9 && slack_gamma < 1e-9) {
      // Check the QP's own rows: C z within [l, u].
      const Eigen::VectorXd cz = c->horizon().C() * z;
      for (int i = 0; i < cz.size(); ++i) {
        EXPECT_LE(cz(i), c->horizon().u()(i) + 1e-6);
        EXPECT_GE(cz(i), c->horizon().l()(i) - 1e-6);
      }
    }
    EXPECT_LE(slack_vy, 1e-6);  // this case is feasible
  }
}

// The shifted warm start (the full controllers' default with H_c > 1) changes
// where the QP starts, not what it solves: along a receding horizon with
// active soft constraints, every sample's solution equals a cold solve of
// the same QP (H, C, g, l, u as the controller built them).
TEST_P(ContractTest, ShiftedWarmStartSolvesTheSameQp) {
  if (GetParam().ends_with("_paper"))
    GTEST_SKIP() << "the paper variants keep the plain warm start";
  ControllerOptions o;
  o.horizon.control_steps = 5;
  o.limits.vy_factor = 0.004;  // v_y,max = 0.6 m/s at 15 m/s: rows become active
  ASSERT_TRUE(o.shifted_warm_start);
  const model::Reference ref = MakeReference(0.02);
  auto c = Make(GetParam(), o, ref);
  model::State x = model::State::Zero();
  x.e() = 1.0;
  c->Reset(At(ref, 60.0, x));
  int active = 0;
  for (int k = 0; k < 20; ++k) {
    x.e() = std::cos(0.3 * k);
    const Measurement m{0.05 * k, model::MeasurementFromState(x, ref.At(60.0 + 0.75 * k))};
    const StepResult& r = c->Step(m);
    ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved) << k;
    const Horizon& h = c->horizon();
    qp::QpSettings cold_settings = o.qp;
    cold_settings.warm_start = false;
    qp::QpSolver cold(h.num_variables(), h.num_rows(), cold_settings);
    cold.SetHessian(h.H());
    cold.SetConstraints(h.C());
    ASSERT_EQ(cold.Solve(h.g(), h.l(), h.u()).status, qp::QpStatus::kSolved) << k;
    const Eigen::VectorXd& z = c->qp().x();
    EXPECT_LE((z - cold.x()).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + z.lpNorm<Eigen::Infinity>()))
        << "sample " << k;
    active += r.qp.active_constraints;
  }
  EXPECT_GT(active, 0);                // the active set had something to shift
  fmpc::testing::HeapCounter counter;  // the shift itself uses no heap
  c->Step({1.0, model::MeasurementFromState(x, ref.At(76.0))});
  EXPECT_EQ(counter.count(), 0u);
}

TEST_P(ContractTest, StepUsesNoHeapAfterWarmUp) {
  ControllerOptions o;
  const model::Reference ref = MakeReference(0.02);
  auto c = Make(GetParam(), o, ref);
  model::State x = model::State::Zero();
  x.e() = 0.2;
  x.v() = -0.5;
  // Varying states along the curve, some with active limits, so that the QP
  // does active-set work in the counted steps.
  std::vector<Measurement> ms;
  for (int k = 0; k < 12; ++k) {
    model::State xk = x;
    xk.e() = 0.8 * std::sin(0.7 * k);
    xk.vy() = 1.5 * std::cos(0.5 * k);
    ms.push_back(At(ref, 60.0 + 0.7 * k, xk));
  }
  c->Reset(ms[0]);
  for (const Measurement& m : ms) c->Step(m);  // warm-up
  int iterations = 0;
  fmpc::testing::HeapCounter counter;
  for (const Measurement& m : ms) {
    const StepResult& r = c->Step(m);
    const model::Input u = c->Force(m);
    iterations += r.qp.iterations;
    EXPECT_TRUE(u.allFinite());
    EXPECT_TRUE(r.force.allFinite());
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GT(iterations, 0);  // the solver did work inside the counted region
}

TEST_P(ContractTest, RepeatedRunsAreIdentical) {
  ControllerOptions o;
  const model::Reference ref = MakeReference(0.02);
  model::State x;
  x << 0.4, -0.03, 0.6, 0.2, 0.1;
  auto run = [&] {
    auto c = Make(GetParam(), o, ref);
    const Measurement m = At(ref, 70.0, x);
    c->Reset(m);
    model::Input sum = model::Input::Zero();
    for (int k = 0; k < 5; ++k) sum += c->Step(m).force;
    return sum;
  };
  const model::Input a = run(), b = run();
  EXPECT_EQ(a, b);
}

TEST_P(ContractTest, NonFiniteMeasurementGivesAFiniteFallback) {
  ControllerOptions o;
  const model::Reference ref = MakeReference(0.02);
  auto c = Make(GetParam(), o, ref);
  Measurement m = At(ref, 60.0, model::State::Zero());
  c->Reset(m);
  c->Step(m);
  m.body.vy = std::nan("");
  const StepResult& r = c->Step(m);
  EXPECT_TRUE(r.force.allFinite());
  EXPECT_TRUE(r.fallback);
}

INSTANTIATE_TEST_SUITE_P(EveryMpc, ContractTest,
                         ::testing::Values("fmpc_paper", "ltv_paper", "fmpc", "ltv", "nmpc_rti"));

// Unconstrained FMPC with H_c = H_p is finite-horizon LQR on each integrator
// chain: ν_0 = −K_0 x with K_0 from the backward Riccati recursion (computed
// here independently of the condensing code).
TEST(Fmpc, UnconstrainedEqualsFiniteHorizonRiccati) {
  ControllerOptions o = PaperOptions({});
  o.horizon.prediction_steps = 12;
  o.horizon.control_steps = 12;
  o.limits.lateral_velocity = false;
  o.limits.yaw_rate = false;
  o.qp.eps_abs = 1e-12;
  o.qp.eps_rel = 1e-12;
  const model::Reference ref = MakeReference(0.0);
  FmpcController c(o, ref, 1.0);
  const double T = o.horizon.sample_time;
  // Double integrator (e or ψ̃) and single integrator (ṽ).
  auto gain = [&](const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double q_weight,
                  double r_weight, const Eigen::MatrixXd& q) {
    Eigen::MatrixXd p = q_weight * q;  // P_Hp = Q
    for (int i = o.horizon.prediction_steps - 1; i >= 1; --i) {
      const Eigen::MatrixXd s = r_weight * Eigen::MatrixXd::Identity(1, 1) + b.transpose() * p * b;
      const Eigen::MatrixXd k = s.inverse() * b.transpose() * p * a;
      p = q_weight * q + a.transpose() * p * (a - b * k);
    }
    const Eigen::MatrixXd s = r_weight * Eigen::MatrixXd::Identity(1, 1) + b.transpose() * p * b;
    return Eigen::MatrixXd(s.inverse() * b.transpose() * p * a);
  };
  Eigen::MatrixXd a2(2, 2), b2(2, 1), q2 = Eigen::MatrixXd::Zero(2, 2);
  a2 << 1, T, 0, 1;
  b2 << T * T / 2, T;
  q2(0, 0) = 1;
  const Eigen::MatrixXd a1 = Eigen::MatrixXd::Identity(1, 1),
                        b1 = T * Eigen::MatrixXd::Identity(1, 1),
                        q1 = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd ke = gain(a2, b2, o.fmpc.q_e, o.fmpc.r_e, q2);
  const Eigen::MatrixXd kpsi = gain(a2, b2, o.fmpc.q_psi, o.fmpc.r_psi, q2);
  const Eigen::MatrixXd kv = gain(a1, b1, o.fmpc.q_v, o.fmpc.r_v, q1);

  model::State x;
  x << 0.5, 0.05, -0.8, 0.0, 0.0;
  const Measurement m = At(ref, 5.0, x);
  c.Reset(m);
  const StepResult& r = c.Step(m);
  ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved);
  const model::FlatState xp = r.location.states.xp;
  const double nu_e = -(ke * xp.segment<2>(model::FlatState::kE))(0);
  const double nu_psi = -(kpsi * xp.segment<2>(model::FlatState::kPsi))(0);
  const double nu_v = -(kv(0, 0) * xp.v());
  EXPECT_NEAR(r.flat_input(0), nu_e, 1e-9 * (1 + std::abs(nu_e)));
  EXPECT_NEAR(r.flat_input(1), nu_psi, 1e-9 * (1 + std::abs(nu_psi)));
  EXPECT_NEAR(r.flat_input(2), nu_v, 1e-9 * (1 + std::abs(nu_v)));
}

// The flat input maps back to forces by (15)-(17) at the current state.
TEST(Fmpc, ForceIsTheFlatMapOfTheFirstMove) {
  ControllerOptions o = PaperOptions({});
  const model::Reference ref = MakeReference(0.02);
  FmpcController c(o, ref, 1.0);
  model::State x;
  x << 0.2, 0.01, 0.3, 0.05, 0.02;
  const Measurement m = At(ref, 60.0, x);
  c.Reset(m);
  const StepResult& r = c.Step(m);
  const model::Input expect =
      model::FlatToInput(r.location.states.xp, r.flat_input, r.location.ref, ref.params());
  EXPECT_LT((r.force - expect).norm(), 1e-9 * expect.norm());
  // Continuous mode re-evaluates at a new state; held mode does not.
  Measurement m2 = m;
  m2.body.vy += 0.1;
  EXPECT_GT((c.Force(m2) - r.force).norm(), 1.0);
  o.fmpc.application = FlatApplication::kHeld;
  FmpcController held(o, ref, 1.0);
  EXPECT_EQ(held.name(), "fmpc_paper_held");
  held.Reset(m);
  held.Step(m);
  EXPECT_EQ(held.Force(m2), held.last().force);
}

// The FMPC prediction model is the exact ZOH of the integrator chains.
TEST(Fmpc, BrunovskyModelIsTheExactZoh) {
  const double T = 0.05;
  const auto d = FmpcController::BrunovskyModel(T);
  Matrix5d a = Matrix5d::Identity();
  a(0, 1) = T;
  a(2, 3) = T;
  Matrix53d b = Matrix53d::Zero();
  b(0, 0) = b(2, 1) = T * T / 2;
  b(1, 0) = b(3, 1) = b(4, 2) = T;
  EXPECT_LT((d.A - a).norm(), 1e-15);
  EXPECT_LT((d.B - b).norm(), 1e-16);
}

// The first (cold-start) step of c from a state off the line in the 50 m
// curve (station 60 m).
const StepResult& FirstStepOffTheLine(MpcController& c, const model::Reference& ref) {
  model::State x;
  x << 0.2, 0.01, 0.3, 0.05, 0.02;
  const Measurement m = At(ref, 60.0, x);
  c.Reset(m);
  return c.Step(m);
}

// LTV: each step model is the exact discretisation of the model linearised
// at the linearisation point: one step of it equals a fine RK4 integration of
// that linear model, and at the point itself the nonlinear model's one-step
// flow to second order.
TEST(Ltv, StepModelMatchesTheLinearisedAndNonlinearFlow) {
  const ControllerOptions o = PaperOptions({});
  const model::Reference ref = MakeReference(0.02);
  LtvController c(o, ref, 1.0);
  const StepResult& r = FirstStepOffTheLine(c, ref);
  ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved);
  // The first predicted state from the condensed model vs a fine RK4 of the
  // nonlinear model with v_x held at the measured value and u_0 applied.
  const model::ReferencePoint r0 = ref.At(r.location.projection.s);
  const model::Input u0 = c.qp().x().head<3>();
  const auto f = [&](const model::State& s) -> model::State {
    return model::Derivative(s, u0, r0, ref.params(), r.vx);
  };
  const model::State xs =
      testing::IntegrateRk4(f, model::State(r.location.states.x), o.horizon.sample_time, 2000);
  // Cold start: linearised along the u* roll-out, not at u_0, so they agree to
  // the linearisation error (second order in u_0 − u*), here well under 1 mm.
  EXPECT_LT((c.predicted().col(0) - xs).norm(), 1e-3);
}

// The LTV step model as used: the first predicted state equals a fine RK4
// integration of the model linearised at the linearisation point (the current
// state and u* on a cold start), driven by the solution's u_0 — to 1e-9.
TEST(Ltv, FirstPredictionIsTheExactLinearisedFlow) {
  const ControllerOptions o = PaperOptions({});
  const model::Reference ref = MakeReference(0.02);
  LtvController c(o, ref, 1.0);
  const StepResult& r = FirstStepOffTheLine(c, ref);
  ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved);
  const model::ReferencePoint& r0 = r.location.ref;
  const model::State x0 = r.location.states.x;
  const model::Input ubar = model::ReferenceInput(r0, ref.params());
  const model::ModelJacobians j = model::Jacobians(x0, ubar, r0, ref.params(), r.vx);
  const model::State cst =
      model::Derivative(x0, ubar, r0, ref.params(), r.vx) - j.df_dx * x0 - j.df_du * ubar;
  const model::Input u0 = c.qp().x().head<3>();
  const auto f = [&](const model::State& s) -> model::State {
    return j.df_dx * s + j.df_du * u0 + cst;
  };
  const model::State xs = testing::IntegrateRk4(f, x0, o.horizon.sample_time, 4000);
  EXPECT_LT((c.predicted().col(0) - xs).cwiseAbs().maxCoeff(), 1e-9);
}

// A QP stopped at its iteration cap is never applied: the step falls back to
// the previous solution shifted by one sample (H_c = 1: the same move).
TEST_P(ContractTest, TruncatedQpFallsBackToTheShiftedPreviousSolution) {
  ControllerOptions o = PaperOptions({});
  o.qp.max_iterations = 2;     // a cold start needs 2 (both slack bounds enter the active set)
  o.limits.vy_factor = 0.002;  // tight limits: the second state needs several active rows
  o.limits.yaw_rate_factor = 0.2;
  const model::Reference ref = MakeReference(0.02);
  auto c = Make(GetParam(), o, ref);
  // On the straight section (s < 40 m, horizon 7.5 m ahead) at zero error no
  // limit is active: the first QP needs no active-set change.
  const Measurement calm = At(ref, 20.0, model::State::Zero());
  c->Reset(calm);
  const StepResult& first = c->Step(calm);
  const Eigen::Vector3d previous = c->qp().x().head<3>();
  ASSERT_EQ(first.qp.status, qp::QpStatus::kSolved);
  model::State x;
  x << 1.5, 0.1, 0.5, 1.0, 0.3;
  const Measurement hard = At(ref, 20.5, x);
  fmpc::testing::HeapCounter counter;
  const StepResult& r = c->Step(hard);
  EXPECT_EQ(counter.count(), 0u);
  ASSERT_EQ(r.qp.status, qp::QpStatus::kMaxIterations);
  EXPECT_TRUE(r.fallback);
  EXPECT_TRUE(r.force.allFinite());
  const model::Input expect =
      GetParam().starts_with("ltv")
          ? previous
          : model::FlatToInput(r.location.states.xp, previous, r.location.ref, ref.params());
  EXPECT_LT((r.force - expect).norm(), 1e-9 * (1 + expect.norm()));
}

// Options built in code get the checks a scenario file gets.
TEST(Mpc, ConstructionChecksOptionsLikeTheFileLoader) {
  const model::Reference ref = MakeReference(0.0);
  auto message = [&](const ControllerOptions& o) -> std::string {
    try {
      FmpcController c(o, ref, 1.0);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  ControllerOptions o = PaperOptions({});
  o.fmpc.q_e = -1.0;
  EXPECT_NE(message(o).find("fmpc.q_e"), std::string::npos) << message(o);
  o = {};
  o.horizon.sample_time = 0.0;
  EXPECT_NE(message(o).find("horizon.sample_time"), std::string::npos) << message(o);
  o = {};
  o.limits.slack_penalty = std::nan("");
  EXPECT_NE(message(o).find("limits.slack_penalty"), std::string::npos) << message(o);
  o = {};
  o.horizon.control_steps = 20;  // > prediction_steps: the struct's Validate()
  EXPECT_NE(message(o).find("control_steps"), std::string::npos) << message(o);
}

TEST(Mpc, LimitsFollowThePaper) {
  ControllerOptions o = PaperOptions({});
  FmpcController c(o, MakeReference(0.0), 0.8);
  const auto [vy, gamma] = c.Limits(20.0);
  EXPECT_NEAR(vy, 0.02 * 20.0 * 0.8 * 9.81, 1e-12);
  EXPECT_NEAR(gamma, 0.85 * 0.8 * 9.81 / 20.0, 1e-12);
  const auto [vy0, gamma0] = c.Limits(0.0);  // floored at min_speed
  EXPECT_TRUE(std::isfinite(gamma0));
  EXPECT_GT(vy0, 0.0);
}

}  // namespace
}  // namespace fmpc::control

namespace fmpc::control {
namespace {

// A first-order lag τẏ + y = u driven by the feedforward read τ ahead
// delivers the feedforward on time: for a ramp (F_y on a clothoid at
// constant speed) exactly once the start transient has decayed, where the
// plain feedforward arrives τ late (error τ·dF/dt). On the arc the lead is 0.
TEST(FeedforwardLead, CancelsAFirstOrderLagOfARamp) {
  const model::Reference ref = testing::SegmentReference(
      {geometry::Line(20.0), geometry::Clothoid(80.0, 0.0, 0.04), geometry::Arc(0.04, 100.0)},
      kSpeed, 0.05);
  const double tau = 0.05, dt = 1e-3;
  const Eigen::Vector3d taus(tau, tau, tau);
  const double decay = std::exp(-dt / tau);
  double plain = 0.0, led = 0.0;  // lag outputs of F_y
  double worst_plain = 0.0, worst_led = 0.0;
  for (double t = 0.0; t * kSpeed < 95.0; t += dt) {
    const model::ReferencePoint r = ref.At(t * kSpeed);
    const double ff = model::ReferenceInput(r, ref.params()).fy();
    const double lead = FeedforwardLead(ref, r, taus).fy();
    // Exact sample of the lag with the input held over dt (its error O(dt) is
    // the same for both, far below the τ·dF/dt being compared).
    plain = decay * plain + (1.0 - decay) * ff;
    led = decay * led + (1.0 - decay) * (ff + lead);
    if (r.s > 40.0 && r.s < 95.0) {  // the clothoid, 1 s (20 τ) after its start
      worst_plain = std::max(worst_plain, std::abs(plain - ff));
      worst_led = std::max(worst_led, std::abs(led - ff));
    }
  }
  // F_y ramps at m v³ κ' = m v^3 0.04/80: the plain lag error is τ times that.
  const double rate = model::ModelParams{}.mass * std::pow(kSpeed, 3) * 0.04 / 80.0;
  EXPECT_NEAR(worst_plain, tau * rate, 0.05 * tau * rate);
  EXPECT_LT(worst_led, 0.05 * worst_plain);
  const model::ReferencePoint arc = ref.At(150.0);
  EXPECT_LT(FeedforwardLead(ref, arc, taus).norm(), 1e-6 * rate);
}

// The stage-wise (Riccati) factor of H against the QP's dense Cholesky in
// closed loop: every MPC at H_c = H_p = 50 gives the same forces to round-off
// over varying states with active limits, and its step uses no heap. The
// QPs stop at the KKT tolerance 1e-9 of their (differently rounded) factors,
// so the plans agree to ~1e-9 relative; nmpc_rti linearises along the
// previous plan's nonlinear roll-out and amplifies that difference from
// sample to sample (dense against dense with eps 3e-10 instead of 1e-9
// drifts as far), so for it the first sample is compared (1e-8).
class StageWiseTest : public ::testing::TestWithParam<std::string> {};

TEST_P(StageWiseTest, MatchesTheDenseFactorAndUsesNoHeap) {
  ControllerOptions o;
  o.horizon.prediction_steps = o.horizon.control_steps = 50;
  const model::Reference ref = MakeReference(0.02);
  o.hessian_factor = HessianFactorization::kDense;
  auto dense = Make(GetParam(), o, ref);
  o.hessian_factor = HessianFactorization::kRiccati;
  auto staged = Make(GetParam(), o, ref);
  EXPECT_FALSE(dense->model().stage_wise);
  EXPECT_TRUE(staged->model().stage_wise);
  std::vector<Measurement> ms;
  for (int k = 0; k < 8; ++k) {
    model::State x = model::State::Zero();
    x.e() = 0.3 * std::sin(0.7 * k);
    x.v() = -0.5;
    x.vy() = 0.3 * std::cos(0.5 * k);
    ms.push_back({0.05 * k, model::MeasurementFromState(x, ref.At(60.0 + 0.7 * k))});
  }
  dense->Reset(ms[0]);
  staged->Reset(ms[0]);
  const bool rti = GetParam() == "nmpc_rti";
  const double tol = rti ? 1e-8 : 1e-9;
  int active = 0, sample = 0;
  for (const Measurement& m : ms) {
    const StepResult& rd = dense->Step(m);
    const model::Input fd = rd.force;
    active += rd.qp.active_constraints;
    fmpc::testing::HeapCounter counter;
    const StepResult& rs = staged->Step(m);
    EXPECT_EQ(counter.count(), 0u);
    if (rti && sample++ > 0) continue;
    EXPECT_EQ(rs.qp.status, rd.qp.status);
    EXPECT_LT((rs.force - fd).cwiseAbs().maxCoeff(), tol * (1.0 + fd.cwiseAbs().maxCoeff()))
        << rs.force.transpose() << " vs " << fd.transpose();
  }
  EXPECT_GT(active, 0);  // the comparison covers active constraints
}

INSTANTIATE_TEST_SUITE_P(EveryMpc, StageWiseTest,
                         ::testing::Values("fmpc", "ltv", "nmpc_rti", "ltv_paper"));

TEST(HessianFactor, AutoPicksRiccatiForLongUnblockedHorizonsOnly) {
  ControllerOptions o;  // auto
  o.horizon.prediction_steps = 10;
  o.horizon.control_steps = 1;
  EXPECT_FALSE(o.StageWiseHessian());  // the paper's 10/1
  o.horizon.control_steps = 10;
  EXPECT_TRUE(o.StageWiseHessian());  // 10/10: above the measured crossover
  o.horizon.prediction_steps = o.horizon.control_steps = 1;
  EXPECT_FALSE(o.StageWiseHessian());  // one stage: nothing to structure
  o.horizon.prediction_steps = o.horizon.control_steps = 50;
  EXPECT_TRUE(o.StageWiseHessian());
  o.lag_model = true;
  EXPECT_FALSE(o.StageWiseHessian());
  o.hessian_factor = HessianFactorization::kRiccati;
  EXPECT_THROW(o.Validate(), InputError);
  o.lag_model = false;
  o.horizon.control_steps = 49;
  EXPECT_THROW(o.Validate(), InputError);
  o.horizon.control_steps = 50;
  EXPECT_NO_THROW(o.Validate());
  o.hessian_factor = HessianFactorization::kDense;
  EXPECT_FALSE(o.StageWiseHessian());
}

}  // namespace
}  // namespace fmpc::control
