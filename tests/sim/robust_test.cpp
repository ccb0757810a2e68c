// The full controllers' robustness features on the model-exact plant,
// against closed forms: offset-free control under a constant external wrench
// (side force, yaw moment, grade), the offset theory predicts without it,
// force limits far off the path, and delay compensation.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "fmpc/control/discretize.hpp"
#include "fmpc/control/force_limits.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/kinodynamic_plant.hpp"
#include "fmpc/sim/runner.hpp"
#include "fmpc/vehicle/params.hpp"
#include "support/test_references.hpp"

namespace fmpc::sim {
namespace {

using control::ControllerOptions;
using Matrix5d = Eigen::Matrix<double, 5, 5>;
using Matrix53d = Eigen::Matrix<double, 5, 3>;

constexpr double kSpeed = 15.0;
constexpr double kDt = 0.001;
constexpr int kEvery = 50;  // T_s = 0.05 s

model::Reference Straight() {
  return testing::SegmentReference({geometry::Line(1000.0)}, kSpeed, 0.5);
}

// An external wrench on the body [N, N, N m] (a grade θ: F_x = −m g sin θ).
using Wrench = Eigen::Vector3d;

std::unique_ptr<control::MpcController> Make(const std::string& kind, const ControllerOptions& o,
                                             const model::Reference& ref) {
  if (kind == "ltv") return std::make_unique<control::LtvController>(o, ref, 1.0);
  return std::make_unique<control::FmpcController>(o, ref, 1.0);
}

struct Trace {
  model::State final = model::State::Zero();
  double max_e_late = 0.0, max_v_late = 0.0;  // over t ≥ 5 s
};

// The closed loop on the model-exact plant with `wrench` added to the
// controller's force at every RK4 stage, for `duration` s from zero error.
Trace CloseLoop(control::Controller& c, const model::Reference& ref, const Wrench& wrench,
                double duration) {
  KinodynamicPlant plant(ref);
  plant.Reset(20.0, model::State::Zero());
  c.Reset(plant.measurement());
  Trace trace;
  const long steps = std::lround(duration / kDt);
  for (long k = 0; k < steps; ++k) {
    if (k % kEvery == 0) c.Step(plant.measurement());
    plant.Step(
        [&](const control::Measurement& m) {
          model::Input u = c.Force(m);
          return model::Input(u + wrench);
        },
        kDt);
    if (plant.time() >= 5.0) {
      trace.max_e_late = std::max(trace.max_e_late, std::abs(plant.x().e()));
      trace.max_v_late = std::max(trace.max_v_late, std::abs(plant.x().v()));
    }
  }
  trace.final = plant.x();
  return trace;
}

// The unconstrained MPC's state feedback ν_0 = −K x for a model (a, b),
// H_c = 1, the R term once (input_cost: control), weights q on the rows
// `tracked` and r: K = (Σ Γ_iᵀ Q Γ_i + R)⁻¹ Σ Γ_iᵀ Q A^i, Γ_i = Σ_{j<i} A^j B.
Eigen::Matrix<double, 3, 5> Gain(const Matrix5d& a, const Matrix53d& b, const Eigen::Vector3d& q,
                                 const Eigen::Vector3d& r, const std::array<int, 3>& tracked,
                                 int hp) {
  Matrix5d qm = Matrix5d::Zero();
  for (int k = 0; k < 3; ++k) qm(tracked[k], tracked[k]) = q(k);
  Eigen::Matrix3d h = r.asDiagonal();
  Eigen::Matrix<double, 3, 5> f = Eigen::Matrix<double, 3, 5>::Zero();
  Matrix5d ai = Matrix5d::Identity();
  Matrix53d gamma = Matrix53d::Zero();
  for (int i = 1; i <= hp; ++i) {
    gamma = a * gamma + b;
    ai = a * ai;
    h += gamma.transpose() * qm * gamma;
    f += gamma.transpose() * qm * ai;
  }
  return h.ldlt().solve(f);
}

// The steady state of x⁺ = A x + B (−K x + d): (I − A + B K)⁻¹ B d.
Eigen::Matrix<double, 5, 1> SteadyState(const Matrix5d& a, const Matrix53d& b,
                                        const Eigen::Matrix<double, 3, 5>& k,
                                        const Eigen::Vector3d& d) {
  return (Matrix5d::Identity() - a + b * k).lu().solve(b * d);
}

// Theory's offset of the tracked errors [e, ψ̃, ṽ] without offset-free
// control, for each MPC on a straight road at kSpeed.
Eigen::Vector3d TheoryOffset(const std::string& kind, const ControllerOptions& o,
                             const model::Reference& ref, const Wrench& w) {
  const model::ModelParams& p = ref.params();
  const double ts = o.horizon.sample_time;
  const int hp = o.horizon.prediction_steps;
  if (kind == "fmpc") {
    // Brunovsky chains ë = ν_e + F_y/m, ψ̃̈ = ν_ψ + M_z/I_z, ṽ̇ = ν_v + F_x/m
    // (straight road, small heading error).
    const auto bz = control::FmpcController::BrunovskyModel(ts);
    const Eigen::Vector3d d(w(1) / p.mass, w(2) / p.yaw_inertia, w(0) / p.mass);
    const auto k = Gain(bz.A, bz.B, {o.fmpc.q_e, o.fmpc.q_psi, o.fmpc.q_v},
                        {o.fmpc.r_e, o.fmpc.r_psi, o.fmpc.r_v}, {0, 2, 4}, hp);
    const Eigen::Matrix<double, 5, 1> x = SteadyState(bz.A, bz.B, k, d);
    return {x(0), x(2), x(4)};
  }
  // LTV: its prediction model (v_x held) gives K; the plant is the full
  // model linearised at zero error, both discretised exactly.
  const model::ReferencePoint r0 = ref.At(100.0);
  const model::State x0 = model::State::Zero();
  const model::Input u0 = model::Input::Zero();
  const auto jm = model::Jacobians(x0, u0, r0, p, kSpeed);
  const auto jp = model::Jacobians(x0, u0, r0, p);
  const Eigen::Matrix<double, 5, 1> zero = Eigen::Matrix<double, 5, 1>::Zero();
  const auto dm = control::Discretize<5, 3>(jm.df_dx, jm.df_du, zero, ts);
  const auto dp = control::Discretize<5, 3>(jp.df_dx, jp.df_du, zero, ts);
  const auto k = Gain(dm.A, dm.B, {o.ltv.q_e, o.ltv.q_psi, o.ltv.q_v},
                      {o.ltv.r_fx, o.ltv.r_fy, o.ltv.r_mz}, {0, 1, 2}, hp);
  const Eigen::Matrix<double, 5, 1> x = SteadyState(dp.A, dp.B, k, w);
  return {x(0), x(1), x(2)};
}

struct Case {
  const char* name;
  Wrench wrench;
};

class OffsetFree : public ::testing::TestWithParam<std::tuple<std::string, int>> {
 protected:
  static Case CaseOf(int i) {
    const double grade = 0.03;
    const double m = model::ModelParams{}.mass;
    const Case cases[] = {{"side_force", {0.0, 500.0, 0.0}},
                          {"yaw_moment", {0.0, 0.0, 300.0}},
                          {"grade", {-m * vehicle::kGravity * std::sin(grade), 0.0, 0.0}}};
    return cases[i];
  }
};

TEST_P(OffsetFree, ConstantWrenchLeavesNoOffset) {
  const auto& [kind, i] = GetParam();
  const Case c = CaseOf(i);
  const model::Reference ref = Straight();
  const auto mpc = Make(kind, ControllerOptions{}, ref);
  const Trace t = CloseLoop(*mpc, ref, c.wrench, 10.0);
  EXPECT_LT(t.max_e_late, 1e-3) << kind << " " << c.name;
  EXPECT_LT(t.max_v_late, 1e-3) << kind << " " << c.name;
  // ψ̃: its slowest mode (the LTV MPC's weak heading loop under the paper's
  // weights, time constant ≈ 5 s) is still settling at 5 s; at 10 s it is
  // under 1 mrad or 1 % of the offset without offset-free control.
  ControllerOptions off;
  off.offset_free = false;
  const double psi_offset = std::abs(TheoryOffset(kind, off, ref, c.wrench)(1));
  EXPECT_LT(std::abs(t.final.psi()), std::max(1e-3, 0.01 * psi_offset)) << kind << " " << c.name;
  EXPECT_GT(mpc->last().disturbance.norm(), 0.0);
}

TEST_P(OffsetFree, WithoutItTheOffsetIsTheTheorys) {
  const auto& [kind, i] = GetParam();
  const Case c = CaseOf(i);
  const model::Reference ref = Straight();
  ControllerOptions o;
  o.offset_free = false;
  const auto mpc = Make(kind, o, ref);
  const Trace t = CloseLoop(*mpc, ref, c.wrench, 20.0);
  const Eigen::Vector3d theory = TheoryOffset(kind, o, ref, c.wrench);
  const Eigen::Vector3d sim(t.final.e(), t.final.psi(), t.final.v());
  for (int k = 0; k < 3; ++k) {
    // Each error within 5 % of theory, or negligible next to the largest.
    EXPECT_NEAR(sim(k), theory(k), 0.05 * std::abs(theory(k)) + 1e-2 * theory.cwiseAbs().maxCoeff())
        << kind << " " << c.name << " component " << k << " theory " << theory.transpose()
        << " sim " << sim.transpose();
  }
  EXPECT_GT(theory.cwiseAbs().maxCoeff(), 1e-3) << "a visible offset";
}

INSTANTIATE_TEST_SUITE_P(BothMpcs, OffsetFree,
                         ::testing::Combine(::testing::Values("fmpc", "ltv"),
                                            ::testing::Values(0, 1, 2)));

// Far off the path the force limits hold and the QP still solves.
TEST(ForceLimits, FiftyMetresOffThePathGivesForcesWithinTheLimits) {
  const model::Reference ref = Straight();
  const vehicle::VehicleParams vehicle;
  const control::VehicleCapability cap = control::CapabilityOf(vehicle);
  for (const std::string kind : {"fmpc", "ltv"}) {
    ControllerOptions o;
    const std::unique_ptr<control::MpcController> mpc =
        kind == "ltv" ? std::unique_ptr<control::MpcController>(
                            std::make_unique<control::LtvController>(o, ref, 1.0, cap))
                      : std::make_unique<control::FmpcController>(o, ref, 1.0, cap);
    model::State x = model::State::Zero();
    x.e() = 50.0;
    const control::Measurement m{0.0, model::MeasurementFromState(x, ref.At(100.0))};
    mpc->Reset(m);
    for (int k = 0; k < 3; ++k) {
      const control::StepResult& r = mpc->Step(m);
      ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved) << kind;
      EXPECT_FALSE(r.fallback);
      // The tyre force (the result includes the resistance feedforward)
      // inside the friction circle μ m g, |M_z| and F_x within the totals.
      const double radius = vehicle.mass * vehicle::kGravity;
      EXPECT_LE(std::hypot(r.force.fx(), r.force.fy()), radius * (1 + 1e-9)) << kind;
      EXPECT_GT(std::hypot(r.force.fx(), r.force.fy()), 0.5 * radius) << kind << ": at the limit";
      EXPECT_LE(std::abs(r.force.mz()), cap.yaw_moment_per_mu * (1 + 1e-9)) << kind;
      EXPECT_LE(r.force.fx(), cap.DriveForce(kSpeed) * (1 + 1e-9)) << kind;
      EXPECT_GE(r.force.fx(), -cap.brake_force_max * (1 + 1e-9)) << kind;
    }
  }
}

// On the twin-track plant at the limit (the 80 km/h double lane change):
// every sample's force is inside the friction circle of the estimated μ and
// within the |M_z| bound (the polygon is inside the circle).
TEST(ForceLimits, EverySamplesForceIsInsideTheLimitsInTheDoubleLaneChange) {
  const ScenarioRunner runner(io::LoadScenario("double_lane_change"));
  const Scenario& sc = runner.scenario();
  const control::VehicleCapability cap = CapabilityFor(sc);
  const double radius = sc.road.mu * sc.vehicle.mass * vehicle::kGravity;
  for (const char* kind : {"fmpc", "ltv"}) {
    const RunOutput out = runner.Run(kind);
    EXPECT_TRUE(out.metrics.completed) << kind;
    int samples = 0;
    double peak = 0.0;
    for (const LogRow& row : out.rows) {
      if (row.mpc_step == 0) continue;
      ++samples;
      const double f = std::hypot(row.fx_cmd, row.fy_cmd);
      peak = std::max(peak, f / radius);
      EXPECT_LE(f, radius * (1 + 1e-9)) << kind << " t=" << row.t;
      EXPECT_LE(std::abs(row.mz_cmd), sc.road.mu * cap.yaw_moment_per_mu * (1 + 1e-9)) << kind;
    }
    EXPECT_GT(samples, 50);
    EXPECT_GT(peak, 0.8) << kind << ": the manoeuvre uses the friction";
  }
}

// The back-off tightens the QP's soft |γ| rows to (1 − margin) of the limit.
// On the model-exact plant, where the double lane change drives γ onto its
// soft limit, the peak ratio scales with it: (1 − margin) of the peak without
// (to 2 %), while the logged limit stays the full one.
TEST(SoftLimitMargin, ScalesThePeakYawRateOnTheModelExactPlant) {
  auto peak = [](const char* margin) {
    const ScenarioRunner runner(io::LoadScenario(
        "double_lane_change",
        {"sim.plant=kinodynamic", std::string("controller.limits.margin=") + margin}));
    const RunOutput out = runner.Run("fmpc");
    EXPECT_TRUE(out.metrics.completed) << margin;
    return out.metrics.peak_yaw_rate_ratio;
  };
  const double none = peak("0"), backed_off = peak("0.08");
  EXPECT_GT(none, 0.98) << "the soft limit is active";
  EXPECT_NEAR(backed_off / none, 1.0 - 0.08, 0.02);
}

// Without a disturbance the estimator has nothing to find: across the
// paper's line-to-arc curvature jump (model-exact plant) the offset-free
// FMPC's yaw moment stays that of the FMPC without the estimator (within
// 20 %). Updating d̂ over the jump sample, where the flat coordinates jump
// with κ, gave a spike of 3.9 kN m against 0.75 kN m without (theory §10.1).
TEST(OffsetFree, ACurvatureJumpIsNotADisturbance) {
  auto peak_moment = [](const char* offset_free) {
    const ScenarioRunner runner(
        io::LoadScenario("paper", {"sim.plant=kinodynamic", "initial.s=20", "sim.duration=1.5",
                                   std::string("controller.offset_free=") + offset_free}));
    const RunOutput out = runner.Run("fmpc");
    EXPECT_TRUE(out.metrics.completed) << offset_free;
    double peak = 0.0;
    for (const LogRow& r : out.rows) peak = std::max(peak, std::abs(r.mz_cmd));
    return peak;
  };
  const double without = peak_moment("false");
  EXPECT_GT(without, 300.0) << "the arc needs a yaw moment";
  EXPECT_LT(peak_moment("true"), 1.2 * without);
}

// With the measurement one sample late, delay compensation predicts it to
// the present: on the model-exact plant the forces equal those from the
// current measurement.
TEST(DelayCompensation, ALateMeasurementGivesThePresentsForces) {
  const model::Reference ref = Straight();
  for (const std::string kind : {"fmpc", "ltv"}) {
    ControllerOptions o;
    o.offset_free = false;
    const auto now = Make(kind, o, ref);
    const auto late = Make(kind, o, ref);
    KinodynamicPlant plant(ref);
    model::State x0 = model::State::Zero();
    x0.e() = 0.5;
    x0.psi() = 0.05;
    plant.Reset(20.0, x0);
    now->Reset(plant.measurement());
    late->Reset(plant.measurement());
    control::Measurement previous = plant.measurement();
    double worst = 0.0, scale = 0.0;
    for (int k = 0; k < 40 * kEvery; ++k) {
      if (k % kEvery == 0) {
        control::Measurement m = plant.measurement();
        const control::StepResult& a = now->Step(m);
        control::Measurement old = k == 0 ? m : previous;
        old.age = m.t - old.t;
        const control::StepResult& b = late->Step(old);
        if (k >= 2 * kEvery) {
          worst = std::max(worst, (a.force - b.force).cwiseAbs().maxCoeff());
          scale = std::max(scale, a.force.cwiseAbs().maxCoeff());
        }
        previous = m;
      }
      // Both controllers saw the same inputs only while their forces agree:
      // the plant follows `now`.
      plant.Step([&](const control::Measurement& m) { return now->Force(m); }, kDt);
    }
    EXPECT_LT(worst, 2e-3 * scale) << kind << " worst " << worst << " of " << scale;
  }
}

}  // namespace
}  // namespace fmpc::sim
