#include "fmpc/model/flat_maps.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fmpc/model/tracking_model.hpp"
#include "model_test_util.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::model {
namespace {

using testing::NearElementwise;
using testing::NearRelative;
using testing::RandomFlatInput;
using testing::RandomInput;
using testing::RandomReference;
using testing::RandomState;
using testing::TestParams;
constexpr double kPi = std::numbers::pi;

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  EXPECT_EQ(WrapAngle(kPi), kPi);
  EXPECT_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3.0 * kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(1.5 * kPi), -0.5 * kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(-1.5 * kPi), 0.5 * kPi, 1e-15);
  EXPECT_NEAR(WrapAngle(0.3 + 40.0 * kPi), 0.3, 1e-13);
  EXPECT_NEAR(WrapAngle(-0.3 - 41.0 * 2.0 * kPi), -0.3, 1e-13);
  std::mt19937 rng(1);
  for (int i = 0; i < 1000; ++i) {
    const double a = testing::Uniform(rng, -100.0, 100.0);
    const double w = WrapAngle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(a - w, 2.0 * kPi), 0.0, 1e-12);
  }
}

// Independent truth: world velocity W = R(ψ) [v_x; v_y] resolved on the
// path tangent t = (cos ψ_p, sin ψ_p) and left normal n = (−sin ψ_p, cos ψ_p)
// gives V = W·t and ė = W·n; the heading error is ψ − ψ_p − ψ_pv mod 2π.
TEST(FromMeasurement, ResolvesWorldVelocityOnThePathFrame) {
  std::mt19937 rng(2);
  const ModelParams p = TestParams(true);
  for (int trial = 0; trial < 200; ++trial) {
    const ReferencePoint ref = RandomReference(rng, p);
    const double psi_tilde = testing::Uniform(rng, -0.5, 0.5);
    const int turns = static_cast<int>(testing::Uniform(rng, -3.0, 3.0));
    BodyMeasurement m;
    m.psi = ref.psi_p + ref.psi_pv + psi_tilde + 2.0 * kPi * turns;
    m.vx = testing::Uniform(rng, 1.0, 40.0);
    m.vy = testing::Uniform(rng, -2.0, 2.0);
    m.yaw_rate = testing::Uniform(rng, -0.6, 0.6);
    const PathProjection proj{ref.s, testing::Uniform(rng, -2.0, 2.0),
                              ref.psi_p - 2.0 * kPi * (turns % 2)};
    const double wx = m.vx * std::cos(m.psi) - m.vy * std::sin(m.psi);
    const double wy = m.vx * std::sin(m.psi) + m.vy * std::cos(m.psi);
    const double speed = wx * std::cos(ref.psi_p) + wy * std::sin(ref.psi_p);
    const double e_dot = -wx * std::sin(ref.psi_p) + wy * std::cos(ref.psi_p);

    const TrackingStates t = FromMeasurement(m, proj, ref);
    const State x_expected =
        (State() << proj.e, psi_tilde, speed - ref.v, m.vy, m.yaw_rate).finished();
    const FlatState xp_expected = (FlatState() << proj.e, e_dot, psi_tilde,
                                   m.yaw_rate - (ref.kappa + ref.dpsi_pv) * speed, speed - ref.v)
                                      .finished();
    EXPECT_TRUE(NearRelative(t.x, x_expected, 1e-11)) << "trial " << trial;
    EXPECT_TRUE(NearRelative(t.xp, xp_expected, 1e-11)) << "trial " << trial;
    // The state alone carries the same information (cos θ ≠ 0).
    EXPECT_TRUE(NearRelative(StateToFlat(t.x, ref), t.xp, 1e-12));
    EXPECT_NEAR(ConsistentVx(t.x, ref), m.vx, 1e-12 * m.vx);
  }
}

TEST(FromMeasurement, HeadingErrorIsWrapped) {
  const ModelParams p = TestParams(false);
  ReferencePoint ref;
  ref.psi_p = kPi - 0.05;
  ref.v = 10.0;
  ref = WithSideslip(ref, p);
  BodyMeasurement m;
  m.psi = -kPi + 0.05;  // 0.1 rad to the left of the path heading, across the branch cut
  m.vx = 10.0;
  const TrackingStates t = FromMeasurement(m, {0.0, 0.0, ref.psi_p}, ref);
  EXPECT_NEAR(t.x.psi(), 0.1, 1e-14);
  EXPECT_NEAR(t.xp.de(), 10.0 * std::sin(0.1), 1e-12);
}

TEST(FlatMaps, StateRoundTrips) {
  std::mt19937 rng(3);
  for (const bool sideslip : {false, true}) {
    const ModelParams p = TestParams(sideslip);
    for (int trial = 0; trial < 1000; ++trial) {
      const ReferencePoint ref = RandomReference(rng, p);
      const State x = RandomState(rng);
      ASSERT_TRUE(NearRelative(FlatToState(StateToFlat(x, ref), ref), x, 1e-12));
      const FlatState xp = StateToFlat(RandomState(rng), ref);
      ASSERT_TRUE(NearRelative(StateToFlat(FlatToState(xp, ref), ref), xp, 1e-12));
    }
  }
}

// MeasurementFromState is the inverse of FromMeasurement for a CG on the normal.
TEST(FromMeasurement, InvertsMeasurementFromState) {
  std::mt19937 rng(11);
  const ModelParams params;
  for (int k = 0; k < 1000; ++k) {
    const ReferencePoint ref = RandomReference(rng, params);
    const State x = RandomState(rng);
    const BodyMeasurement m = MeasurementFromState(x, ref);
    const TrackingStates back = FromMeasurement(m, PathProjection{ref.s, x.e(), ref.psi_p}, ref);
    for (int i = 0; i < 5; ++i) {
      EXPECT_NEAR(back.x(i), x(i), 1e-12 * (1.0 + std::abs(x(i)))) << "k=" << k << " i=" << i;
    }
  }
}

TEST(FlatMaps, InputRoundTrips) {
  std::mt19937 rng(4);
  for (const bool sideslip : {false, true}) {
    const ModelParams p = TestParams(sideslip);
    for (int trial = 0; trial < 1000; ++trial) {
      const ReferencePoint ref = RandomReference(rng, p);
      const FlatState xp = StateToFlat(RandomState(rng), ref);
      const Input u = RandomInput(rng);
      ASSERT_TRUE(NearRelative(FlatToInput(xp, InputToFlat(xp, u, ref, p), ref, p), u, 1e-12));
      const FlatInput nu = RandomFlatInput(rng);
      ASSERT_TRUE(NearRelative(InputToFlat(xp, FlatToInput(xp, nu, ref, p), ref, p), nu, 1e-12));
    }
  }
}

// ν = d/dt [ė, ψ̃̈, ṽ̇] along the model's own flow: the flat state x_p(x(t), s(t))
// differentiated by central differences in t, with x advanced by ẋ of (3)-(7)
// and s by ṡ = V, over an analytic reference (κ and v_r varying in s).
TEST(FlatMaps, FlatInputIsTimeDerivativeOfFlatStateAlongTheModel) {
  std::mt19937 rng(5);
  const ModelParams p = TestParams(true);
  const testing::AnalyticReference reference;
  for (int trial = 0; trial < 100; ++trial) {
    const double s0 = testing::Uniform(rng, 0.0, 300.0);
    const ReferencePoint ref = reference.At(s0, p);
    const State x = RandomState(rng);
    const Input u = RandomInput(rng);
    const State dx = Derivative(x, u, ref, p);
    const double ds = StationRate(x, ref);
    const double h = 1e-5;
    auto flat_at = [&](double dt) {
      return StateToFlat(x + dt * dx, reference.At(s0 + dt * ds, p));
    };
    const FlatState dxp = (flat_at(h) - flat_at(-h)) / (2.0 * h);
    const FlatState xp = StateToFlat(x, ref);
    const FlatInput nu = InputToFlat(xp, u, ref, p);
    // d/dt x_p = [ė, ë, ψ̃̇, ψ̃̈, ṽ̇]
    const Eigen::Vector3d numeric(dxp.de(), dxp.dpsi(), dxp.v());
    EXPECT_TRUE(NearElementwise(nu, numeric, 1e-6, 1e-3)) << "trial " << trial;
    EXPECT_NEAR(dxp.e(), xp.de(), 1e-6 * std::max(1.0, std::abs(xp.de())));
    EXPECT_NEAR(dxp.psi(), xp.dpsi(), 1e-6 * std::max(1.0, std::abs(xp.dpsi())));
  }
}

TEST(ReferenceInput, ZeroOnStraightLineAtConstantSpeed) {
  for (const bool sideslip : {false, true}) {
    const ModelParams p = TestParams(sideslip);
    ReferencePoint ref;
    ref.psi_p = 0.7;
    ref.v = 23.0;
    ref = WithSideslip(ref, p);
    EXPECT_TRUE(ReferenceInput(ref, p).isZero(0.0));
  }
}

TEST(ReferenceInput, CentripetalForceOnArcAtConstantSpeed) {
  ReferencePoint ref;
  ref.kappa = 0.02;
  ref.v = 20.0;
  const ModelParams off = TestParams(false);
  const Input u_off = ReferenceInput(WithSideslip(ref, off), off);
  EXPECT_NEAR(u_off.fx(), 0.0, 1e-12);
  EXPECT_NEAR(u_off.fy(), off.mass * ref.v * ref.v * ref.kappa, 1e-9);
  EXPECT_NEAR(u_off.mz(), 0.0, 1e-12);
  // Sideslip on: the same centripetal force m v² κ, pointing at the centre,
  // seen from a body rotated by ψ_pv: (F_x, F_y) = m v² κ (sin ψ_pv, cos ψ_pv).
  const ModelParams on = TestParams(true);
  const ReferencePoint ref_on = WithSideslip(ref, on);
  ASSERT_NE(ref_on.psi_pv, 0.0);
  const Input u_on = ReferenceInput(ref_on, on);
  const double f = on.mass * ref.v * ref.v * ref.kappa;
  EXPECT_NEAR(u_on.fx(), f * std::sin(ref_on.psi_pv), 1e-9);
  EXPECT_NEAR(u_on.fy(), f * std::cos(ref_on.psi_pv), 1e-9);
  EXPECT_NEAR(u_on.mz(), 0.0, 1e-12);
}

// Straight line, speed profile v_r(s): the tangential acceleration is
// dv_r/dt = v_r' v_r, so F_x = m v_r v_r'; no lateral force or moment.
TEST(ReferenceInput, LongitudinalForceOnStraightLineWithSpeedProfile) {
  const ModelParams p = TestParams(true);
  ReferencePoint ref;
  ref.v = 15.0;
  ref.dv = 0.1;
  ref.ddv = -0.01;
  ref = WithSideslip(ref, p);
  const Input u = ReferenceInput(ref, p);
  EXPECT_NEAR(u.fx(), p.mass * 15.0 * 0.1, 1e-9);
  EXPECT_EQ(u.fy(), 0.0);
  EXPECT_EQ(u.mz(), 0.0);
}

// Clothoid at constant speed, sideslip off: κ = κ' s, so γ = v κ grows at
// γ̇ = v² κ' and M_z = I_z v² κ'.
TEST(ReferenceInput, YawMomentOnClothoid) {
  const ModelParams p = TestParams(false);
  ReferencePoint ref;
  ref.kappa = 0.01;
  ref.dkappa = 1e-3;
  ref.v = 18.0;
  const Input u = ReferenceInput(WithSideslip(ref, p), p);
  EXPECT_NEAR(u.mz(), p.yaw_inertia * 18.0 * 18.0 * 1e-3, 1e-9);
  EXPECT_NEAR(u.fy(), p.mass * 18.0 * 18.0 * 0.01, 1e-9);
  EXPECT_NEAR(u.fx(), 0.0, 1e-12);
}

TEST(FlatMaps, MirroredReferenceAndStateGiveMirroredInput) {
  std::mt19937 rng(6);
  const ModelParams p = TestParams(true);
  const FlatState mxp = (FlatState() << -1, -1, -1, -1, 1).finished();
  const FlatInput mnu(-1, -1, 1);
  const Input mu(1, -1, -1);
  for (int trial = 0; trial < 100; ++trial) {
    const ReferencePoint ref = RandomReference(rng, p);
    ReferencePoint mirrored = ref;
    mirrored.kappa = -ref.kappa;
    mirrored.dkappa = -ref.dkappa;
    mirrored.ddkappa = -ref.ddkappa;
    mirrored = WithSideslip(mirrored, p);
    const FlatState xp = StateToFlat(RandomState(rng), ref);
    const FlatInput nu = RandomFlatInput(rng);
    const Input u = FlatToInput(xp, nu, ref, p);
    EXPECT_TRUE(NearRelative(FlatToInput(mxp.cwiseProduct(xp), mnu.cwiseProduct(nu), mirrored, p),
                             mu.cwiseProduct(u), 1e-14));
    EXPECT_TRUE(
        NearRelative(ReferenceInput(mirrored, p), mu.cwiseProduct(ReferenceInput(ref, p)), 1e-14));
  }
}

TEST(ConstraintRows, ValuesMatchStateAndGradientsMatchCentralDifferences) {
  std::mt19937 rng(7);
  const ModelParams p = TestParams(true);
  for (int trial = 0; trial < 200; ++trial) {
    const ReferencePoint ref = RandomReference(rng, p);
    const FlatState xp = StateToFlat(RandomState(rng), ref);
    const State x = FlatToState(xp, ref);
    const FlatRow vy = LateralVelocityRow(xp, ref);
    const FlatRow gamma = YawRateRow(xp, ref);
    EXPECT_NEAR(vy.value, x.vy(), 1e-12);
    EXPECT_NEAR(gamma.value, x.gamma(), 1e-12);
    Eigen::Matrix<double, 1, 5> fd_vy, fd_gamma;
    for (Eigen::Index j = 0; j < 5; ++j) {
      const double h = 1e-6;
      FlatState a = xp, b = xp;
      a[j] += h;
      b[j] -= h;
      fd_vy[j] = (LateralVelocityRow(a, ref).value - LateralVelocityRow(b, ref).value) / (2 * h);
      fd_gamma[j] = (YawRateRow(a, ref).value - YawRateRow(b, ref).value) / (2 * h);
    }
    EXPECT_TRUE(NearElementwise(vy.gradient, fd_vy, 1e-6, 1e-6)) << "trial " << trial;
    EXPECT_TRUE(NearElementwise(gamma.gradient, fd_gamma, 1e-6, 1e-6)) << "trial " << trial;
    // The yaw rate is affine in x_p: the linearisation is exact far away.
    const FlatState delta = 5.0 * StateToFlat(RandomState(rng), ref);
    EXPECT_NEAR(YawRateRow(xp + delta, ref).value, gamma.value + gamma.gradient * delta, 1e-12);
  }
}

TEST(FlatMaps, NoHeapAllocation) {
  std::mt19937 rng(8);
  const ModelParams p = TestParams(true);
  const ReferencePoint ref = RandomReference(rng, p);
  const State x = RandomState(rng);
  const Input u = RandomInput(rng);
  const FlatInput nu = RandomFlatInput(rng);
  double sink = 0.0;
  fmpc::testing::HeapCounter counter;
  const TrackingStates t = FromMeasurement({1.0, 2.0, 0.3, 10.0, 0.2, 0.1}, {5.0, 0.2, 0.25}, ref);
  sink += t.x.sum() + t.xp.sum();
  const FlatState xp = StateToFlat(x, ref);
  sink += FlatToState(xp, ref).sum();
  sink += InputToFlat(xp, u, ref, p).sum();
  sink += FlatToInput(xp, nu, ref, p).sum();
  sink += ReferenceInput(ref, p).sum();
  sink += LateralVelocityRow(xp, ref).gradient.sum() + YawRateRow(xp, ref).value;
  sink += WrapAngle(7.0);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace fmpc::model
