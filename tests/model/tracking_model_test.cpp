#include "fmpc/model/tracking_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fmpc/model/flat_maps.hpp"
#include "model_test_util.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::model {
namespace {

using testing::AnalyticReference;
using testing::NearElementwise;
using testing::NearRelative;
using testing::RandomInput;
using testing::RandomReference;
using testing::RandomState;
using testing::TestParams;

using Matrix5 = Eigen::Matrix<double, 5, 5>;
using Matrix53 = Eigen::Matrix<double, 5, 3>;

// Central differences of Derivative (v_x fixed, or consistent when vx is NaN).
struct FiniteDifferenceJacobians {
  Matrix5 df_dx;
  Matrix53 df_du;
};
FiniteDifferenceJacobians CentralDifferences(const State& x, const Input& u,
                                             const ReferencePoint& ref, const ModelParams& p,
                                             const double* vx) {
  auto f = [&](const State& xx, const Input& uu) {
    return vx != nullptr ? Derivative(xx, uu, ref, p, *vx) : Derivative(xx, uu, ref, p);
  };
  FiniteDifferenceJacobians fd;
  for (Eigen::Index j = 0; j < 5; ++j) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[j]));
    State xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    fd.df_dx.col(j) = (f(xp, u) - f(xm, u)) / (2.0 * h);
  }
  for (Eigen::Index j = 0; j < 3; ++j) {
    const double h = 1e-3 * std::max(1.0, std::abs(u[j]));
    Input up = u, um = u;
    up[j] += h;
    um[j] -= h;
    fd.df_du.col(j) = (f(x, up) - f(x, um)) / (2.0 * h);
  }
  return fd;
}

TEST(TrackingModel, JacobiansWithMeasuredVxMatchCentralDifferences) {
  std::mt19937 rng(11);
  for (const bool sideslip : {false, true}) {
    const ModelParams p = TestParams(sideslip);
    for (int trial = 0; trial < 200; ++trial) {
      const ReferencePoint ref = RandomReference(rng, p);
      const State x = RandomState(rng);
      const Input u = RandomInput(rng);
      const double vx = testing::Uniform(rng, 3.0, 40.0);
      const ModelJacobians j = Jacobians(x, u, ref, p, vx);
      const FiniteDifferenceJacobians fd = CentralDifferences(x, u, ref, p, &vx);
      ASSERT_TRUE(NearElementwise(j.df_dx, fd.df_dx, 1e-6)) << "trial " << trial;
      ASSERT_TRUE(NearElementwise(j.df_du, fd.df_du, 1e-6)) << "trial " << trial;
      // The tracking model does not depend on e (assumption e ≪ 1/κ).
      EXPECT_TRUE(j.df_dx.col(State::kE).isZero(0.0));
    }
  }
}

TEST(TrackingModel, JacobiansOfFullModelMatchCentralDifferences) {
  std::mt19937 rng(12);
  const ModelParams p = TestParams(true);
  for (int trial = 0; trial < 200; ++trial) {
    const ReferencePoint ref = RandomReference(rng, p);
    const State x = RandomState(rng);
    const Input u = RandomInput(rng);
    const ModelJacobians j = Jacobians(x, u, ref, p);
    const FiniteDifferenceJacobians fd = CentralDifferences(x, u, ref, p, nullptr);
    ASSERT_TRUE(NearElementwise(j.df_dx, fd.df_dx, 1e-6)) << "trial " << trial;
    ASSERT_TRUE(NearElementwise(j.df_du, fd.df_du, 1e-6)) << "trial " << trial;
  }
}

// Independent truth: a planar rigid body in the world frame
//   Ẋ = v_x cos ψ − v_y sin ψ, Ẏ = v_x sin ψ + v_y cos ψ, ψ̇ = γ,
//   v̇_x = F_x/m + v_y γ, v̇_y = F_y/m − v_x γ, γ̇ = M_z/I_z,
// projected exactly onto a circle (centre (0, R), start at the origin heading
// +x, κ = 1/R) with a speed profile varying in s. On the path (e = 0) the
// model's ṡ = V is exact, so ẋ of (3)-(7) must equal the time derivative of
// the projected state, taken by central differences along the world flow.
struct WorldState {
  double x, y, psi, vx, vy, gamma;
};

TEST(TrackingModel, DerivativeEqualsProjectedRigidBodyDynamicsOnThePath) {
  for (const bool sideslip : {false, true}) {
    const ModelParams p = TestParams(sideslip);
    AnalyticReference reference;
    reference.kappa1 = 0.0;  // a circle
    const double radius = 1.0 / reference.kappa0;
    auto project = [&](const WorldState& w, ReferencePoint* ref_out) {
      const double alpha = std::atan2(w.x, -(w.y - radius));
      const double s = radius * alpha;
      const double e = radius - std::hypot(w.x, w.y - radius);
      const ReferencePoint ref = reference.At(s, p);
      if (ref_out != nullptr) *ref_out = ref;
      const TrackingStates t =
          FromMeasurement({w.x, w.y, w.psi, w.vx, w.vy, w.gamma}, {s, e, ref.psi_p}, ref);
      return std::pair<State, double>(t.x, s);
    };
    const Input u(1200.0, -2500.0, 800.0);
    for (const double s0 : {5.0, 40.0, 90.0}) {
      const ReferencePoint r0 = reference.At(s0, p);
      const double alpha = s0 / radius;
      WorldState w{radius * std::sin(alpha),
                   radius - radius * std::cos(alpha),
                   r0.psi_p + r0.psi_pv + 0.08,
                   14.0,
                   0.6,
                   0.35};
      const WorldState dw{w.vx * std::cos(w.psi) - w.vy * std::sin(w.psi),
                          w.vx * std::sin(w.psi) + w.vy * std::cos(w.psi),
                          w.gamma,
                          u.fx() / p.mass + w.vy * w.gamma,
                          u.fy() / p.mass - w.vx * w.gamma,
                          u.mz() / p.yaw_inertia};
      const double h = 1e-5;
      auto advance = [&](double dt) {
        return WorldState{w.x + dt * dw.x,   w.y + dt * dw.y,   w.psi + dt * dw.psi,
                          w.vx + dt * dw.vx, w.vy + dt * dw.vy, w.gamma + dt * dw.gamma};
      };
      ReferencePoint ref;
      const auto [x, s] = project(w, &ref);
      ASSERT_NEAR(x.e(), 0.0, 1e-12);
      ASSERT_NEAR(s, s0, 1e-9);
      const auto [xp, sp] = project(advance(h), nullptr);
      const auto [xm, sm] = project(advance(-h), nullptr);
      const State numeric = (xp - xm) / (2.0 * h);
      const State model = Derivative(x, u, ref, p);
      EXPECT_TRUE(NearElementwise(model, numeric, 1e-6, 1e-4)) << "s0 " << s0;
      EXPECT_NEAR(StationRate(x, ref), (sp - sm) / (2.0 * h), 1e-6 * StationRate(x, ref));
      EXPECT_NEAR(ConsistentVx(x, ref), w.vx, 1e-12 * w.vx);
    }
  }
}

// With the measured v_x equal to the consistent one, both variants agree; a
// different v_x changes exactly the rows that contain it: (3), (5), (6).
TEST(TrackingModel, MeasuredVxEntersOnlyRowsThreeFiveSix) {
  std::mt19937 rng(13);
  const ModelParams p = TestParams(true);
  const ReferencePoint ref = RandomReference(rng, p);
  const State x = RandomState(rng);
  const Input u = RandomInput(rng);
  const double vx = ConsistentVx(x, ref);
  EXPECT_TRUE(NearRelative(Derivative(x, u, ref, p, vx), Derivative(x, u, ref, p), 1e-14));
  const State d0 = Derivative(x, u, ref, p, vx);
  const State d1 = Derivative(x, u, ref, p, vx + 1.0);
  EXPECT_EQ(d0.psi(), d1.psi());
  EXPECT_EQ(d0.gamma(), d1.gamma());
  const double theta = x.psi() + ref.psi_pv;
  EXPECT_NEAR(d1.e() - d0.e(), std::sin(theta), 1e-12);
  EXPECT_NEAR(d1.vy() - d0.vy(), -x.gamma(), 1e-12);
  EXPECT_NEAR(d1.v() - d0.v(), ref.kappa * (x.v() + ref.v) * std::sin(theta), 1e-12);
}

// Mirror symmetry: κ → −κ (and its derivatives), e, ψ̃, v_y, γ → −, F_y, M_z → −
// leaves the dynamics mirrored.
TEST(TrackingModel, MirroredReferenceAndStateGiveMirroredDerivative) {
  std::mt19937 rng(14);
  const ModelParams p = TestParams(true);
  const State mx = (State() << -1, -1, 1, -1, -1).finished();
  const Input mu(1, -1, -1);
  for (int trial = 0; trial < 50; ++trial) {
    const ReferencePoint ref = RandomReference(rng, p);
    ReferencePoint mirrored = ref;
    mirrored.psi_p = -ref.psi_p;
    mirrored.kappa = -ref.kappa;
    mirrored.dkappa = -ref.dkappa;
    mirrored.ddkappa = -ref.ddkappa;
    mirrored = WithSideslip(mirrored, p);
    ASSERT_EQ(mirrored.psi_pv, -ref.psi_pv);
    const State x = RandomState(rng);
    const Input u = RandomInput(rng);
    const State d = Derivative(x, u, ref, p);
    const State dm = Derivative(mx.cwiseProduct(x), mu.cwiseProduct(u), mirrored, p);
    EXPECT_TRUE(NearRelative(dm, mx.cwiseProduct(d), 1e-14));
    const ModelJacobians j = Jacobians(x, u, ref, p, 12.0);
    const ModelJacobians jm = Jacobians(mx.cwiseProduct(x), mu.cwiseProduct(u), mirrored, p, 12.0);
    const Matrix5 expected = mx.asDiagonal() * j.df_dx * mx.asDiagonal();
    EXPECT_TRUE(NearRelative(jm.df_dx, expected, 1e-14));
    const Matrix53 expected_u = mx.asDiagonal() * j.df_du * mu.asDiagonal();
    EXPECT_TRUE(NearRelative(jm.df_du, expected_u, 1e-14));
  }
}

// θ = ±90° (vehicle across the path) is outside the domain; results stay finite.
TEST(TrackingModel, FiniteAcrossThePath) {
  const ModelParams p = TestParams(true);
  ReferencePoint ref;
  ref.kappa = 0.01;
  ref.v = 10.0;
  ref = WithSideslip(ref, p);
  State x = State::Zero();
  x.psi() = std::numbers::pi / 2.0 - ref.psi_pv;
  x.vy() = 0.5;
  const Input u(100.0, 200.0, 300.0);
  EXPECT_TRUE(Derivative(x, u, ref, p).allFinite());
  EXPECT_TRUE(Jacobians(x, u, ref, p).df_dx.allFinite());
  EXPECT_TRUE(std::isfinite(ConsistentVx(x, ref)));
  EXPECT_TRUE(StateToFlat(x, ref).allFinite());
}

TEST(TrackingModel, NoHeapAllocation) {
  std::mt19937 rng(15);
  const ModelParams p = TestParams(true);
  const ReferencePoint ref = RandomReference(rng, p);
  const State x = RandomState(rng);
  const Input u = RandomInput(rng);
  double sink = 0.0;
  fmpc::testing::HeapCounter counter;
  sink += Derivative(x, u, ref, p).sum();
  sink += Derivative(x, u, ref, p, 12.0).sum();
  sink += Jacobians(x, u, ref, p).df_dx.sum();
  sink += Jacobians(x, u, ref, p, 12.0).df_du.sum();
  sink += ConsistentVx(x, ref) + StationRate(x, ref);
  sink += WithSideslip(ref, p).ddpsi_pv;
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace fmpc::model
