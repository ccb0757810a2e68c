// Exact linearisation: forces from (15)-(17) for a known flat trajectory η(t)
// drive the nonlinear model (3)-(7) along exactly that trajectory.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "model_test_util.hpp"

namespace fmpc::model {
namespace {

using testing::AnalyticReference;
using testing::TestParams;

/// f(t) = Σ a_k sin(w_k t + φ_k) with exact derivatives.
struct Sines {
  std::array<double, 2> a, w, phi;
  double Value(double t) const { return Sum(t, 0); }
  double D1(double t) const { return Sum(t, 1); }
  double D2(double t) const { return Sum(t, 2); }
  double Sum(double t, int order) const {
    double r = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      const double arg = w[k] * t + phi[k];
      if (order == 0) r += a[k] * std::sin(arg);
      if (order == 1) r += a[k] * w[k] * std::cos(arg);
      if (order == 2) r -= a[k] * w[k] * w[k] * std::sin(arg);
    }
    return r;
  }
};

struct FlatTrajectory {
  Sines e{{0.3, 0.1}, {0.7, 2.1}, {0.0, 0.4}};
  Sines psi{{0.05, 0.02}, {1.3, 3.0}, {0.2, 1.5707963}};
  Sines v{{1.0, 0.3}, {0.5, 1.7}, {0.0, 0.9}};

  FlatState Xp(double t) const {
    return (FlatState() << e.Value(t), e.D1(t), psi.Value(t), psi.D1(t), v.Value(t)).finished();
  }
  FlatInput Nu(double t) const { return FlatInput(e.D2(t), psi.D2(t), v.D1(t)); }
};

struct Augmented {
  State x;
  double s;
};

class Exactness : public ::testing::TestWithParam<bool> {};

TEST_P(Exactness, ModelDrivenByFlatForcesFollowsTheFlatTrajectory) {
  const ModelParams p = TestParams(GetParam());
  const AnalyticReference reference;  // κ = 0.02 + 0.015 sin(s/25), v_r = 15 + 3 sin(s/40)
  const FlatTrajectory eta;

  // ż = (ẋ, ṡ) with u from (15)-(17) at the known η(t), η̇(t), η̈(t) and the
  // reference at the integrated s.
  auto rhs = [&](double t, const Augmented& z) {
    const ReferencePoint ref = reference.At(z.s, p);
    const Input u = FlatToInput(eta.Xp(t), eta.Nu(t), ref, p);
    return Augmented{Derivative(z.x, u, ref, p), StationRate(z.x, ref)};
  };
  auto axpy = [](const Augmented& z, double h, const Augmented& k) {
    return Augmented{z.x + h * k.x, z.s + h * k.s};
  };

  const double dt = 1e-3;
  const int steps = 10000;  // 10 s
  Augmented z{FlatToState(eta.Xp(0.0), reference.At(0.0, p)), 0.0};
  double max_e = 0.0, max_psi = 0.0, max_v = 0.0, max_vy = 0.0, max_gamma = 0.0, max_nu = 0.0;
  double max_abs_ddpsi_pv = 0.0;
  for (int i = 0; i < steps; ++i) {
    const double t = i * dt;
    const Augmented k1 = rhs(t, z);
    const Augmented k2 = rhs(t + 0.5 * dt, axpy(z, 0.5 * dt, k1));
    const Augmented k3 = rhs(t + 0.5 * dt, axpy(z, 0.5 * dt, k2));
    const Augmented k4 = rhs(t + dt, axpy(z, dt, k3));
    z.x += dt / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x);
    z.s += dt / 6.0 * (k1.s + 2.0 * k2.s + 2.0 * k3.s + k4.s);

    const double t1 = t + dt;
    const FlatState xp_true = eta.Xp(t1);
    const ReferencePoint ref = reference.At(z.s, p);
    max_e = std::max(max_e, std::abs(z.x.e() - xp_true.e()));
    max_psi = std::max(max_psi, std::abs(z.x.psi() - xp_true.psi()));
    max_v = std::max(max_v, std::abs(z.x.v() - xp_true.v()));
    const State x_true = FlatToState(xp_true, ref);
    max_vy = std::max(max_vy, std::abs(z.x.vy() - x_true.vy()));
    max_gamma = std::max(max_gamma, std::abs(z.x.gamma() - x_true.gamma()));
    max_abs_ddpsi_pv = std::max(max_abs_ddpsi_pv, std::abs(ref.ddpsi_pv));
    // Converse: ν computed from the integrated state and the applied input is η̈.
    if (i % 100 == 99) {
      const Input u = FlatToInput(xp_true, eta.Nu(t1), ref, p);
      const FlatInput nu = InputToFlat(StateToFlat(z.x, ref), u, ref, p);
      max_nu = std::max(max_nu, (nu - eta.Nu(t1)).cwiseAbs().maxCoeff());
    }
  }
  EXPECT_GT(z.s, 100.0);  // the run covered several curvature and speed periods' worth
  EXPECT_LT(max_e, 1e-6);
  EXPECT_LT(max_psi, 1e-6);
  EXPECT_LT(max_v, 1e-6);
  EXPECT_LT(max_vy, 1e-6);
  EXPECT_LT(max_gamma, 1e-6);
  EXPECT_LT(max_nu, 1e-6);
  if (GetParam()) {
    EXPECT_GT(max_abs_ddpsi_pv, 0.0);  // ψ_pv'' really was exercised
  }
  std::ostringstream errors;
  errors << std::scientific << std::setprecision(2) << "e " << max_e << " psi " << max_psi << " v "
         << max_v << " vy " << max_vy << " gamma " << max_gamma << " nu " << max_nu;
  RecordProperty("max_errors", errors.str());
}

INSTANTIATE_TEST_SUITE_P(Sideslip, Exactness, ::testing::Values(false, true),
                         [](const auto& param_info) { return param_info.param ? "On" : "Off"; });

// A sanity check that the exactness test can fail: a 1% error in the yaw
// inertia used for the forces makes ψ̃ leave η_ψ by far more than 1e-6.
TEST(ExactnessNegative, WrongInertiaIsDetected) {
  const ModelParams p = TestParams(true);
  ModelParams wrong = p;
  wrong.yaw_inertia *= 1.01;
  const AnalyticReference reference;
  const FlatTrajectory eta;
  State x = FlatToState(eta.Xp(0.0), reference.At(0.0, p));
  double s = 0.0;
  const double dt = 1e-3;
  for (int i = 0; i < 3000; ++i) {  // forward Euler is enough to see a 1% model error
    const double t = i * dt;
    const ReferencePoint ref = reference.At(s, p);
    const Input u = FlatToInput(eta.Xp(t), eta.Nu(t), ref, wrong);
    const State dx = Derivative(x, u, ref, p);
    s += dt * StationRate(x, ref);
    x += dt * dx;
  }
  EXPECT_GT(std::abs(x.psi() - eta.psi.Value(3.0)), 1e-4);
}

}  // namespace
}  // namespace fmpc::model
