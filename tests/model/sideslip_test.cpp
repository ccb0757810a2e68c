#include "fmpc/model/sideslip.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/options.hpp"
#include "model_test_util.hpp"

namespace fmpc::model {
namespace {

using testing::AnalyticReference;
using testing::TestParams;

// ψ_pv' and ψ_pv'' against central differences of ψ_pv(s) along an analytic
// κ(s), v_r(s): first difference of ψ_pv (and of the analytic ψ_pv'), second
// difference of ψ_pv. Step h = 1e-3 m: truncation ~h² ψ''' ≈ 1e-10, round-off
// ~eps ψ/h² ≈ 1e-11 relative.
TEST(Sideslip, DerivativesMatchCentralDifferences) {
  const ModelParams p = TestParams(true);
  const AnalyticReference ref;
  const double h = 1e-3;
  for (double s = 0.0; s < 300.0; s += 7.3) {
    const ReferencePoint r0 = ref.At(s, p);
    const ReferencePoint rp = ref.At(s + h, p);
    const ReferencePoint rm = ref.At(s - h, p);
    const double d1 = (rp.psi_pv - rm.psi_pv) / (2.0 * h);
    const double d2 = (rp.psi_pv - 2.0 * r0.psi_pv + rm.psi_pv) / (h * h);
    const double d2_from_d1 = (rp.dpsi_pv - rm.dpsi_pv) / (2.0 * h);
    EXPECT_NEAR(r0.dpsi_pv, d1, 1e-6 * std::abs(r0.dpsi_pv) + 1e-10) << "s = " << s;
    EXPECT_NEAR(r0.ddpsi_pv, d2, 1e-6 * std::abs(r0.ddpsi_pv) + 1e-9) << "s = " << s;
    EXPECT_NEAR(r0.ddpsi_pv, d2_from_d1, 1e-6 * std::abs(r0.ddpsi_pv) + 1e-11) << "s = " << s;
  }
}

// Independent truth for the value: ψ_pv is minus the steady-state sideslip
// β = v_y / v of the linear single-track model on a circle of curvature κ at
// speed v (rear axle stiffness 2 C_y; the front axle stiffness does not
// matter for β). Steady state: γ = v κ, unknowns v_y and the front steer δ:
//   lateral:  m v γ = F_yf + F_yr,   yaw: 0 = l_f F_yf − l_r F_yr,
//   F_yf = C_f (δ − (v_y + l_f γ)/v),  F_yr = 2 C_y (−(v_y − l_r γ)/v).
TEST(Sideslip, EqualsMinusSteadyStateSideslipOfSingleTrackModel) {
  const ModelParams p = TestParams(true);
  const double c_front = 2.0 * 70000.0;  // deliberately different from the rear
  const double c_rear = 2.0 * p.cornering_stiffness;
  for (const double kappa : {-0.04, -0.01, 0.005, 0.02}) {
    for (const double v : {3.0, 12.0, 25.0, 40.0}) {
      const double gamma = v * kappa;
      // Unknowns z = [v_y, δ]. F_yf = C_f δ − C_f (v_y + l_f γ)/v, F_yr = −C_r (v_y − l_r γ)/v.
      Eigen::Matrix2d a;
      Eigen::Vector2d b;
      // F_yf + F_yr = m v γ
      a(0, 0) = -c_front / v - c_rear / v;
      a(0, 1) = c_front;
      b(0) = p.mass * v * gamma + c_front * p.lf * gamma / v - c_rear * p.lr * gamma / v;
      // l_f F_yf − l_r F_yr = 0
      a(1, 0) = -p.lf * c_front / v + p.lr * c_rear / v;
      a(1, 1) = p.lf * c_front;
      b(1) = p.lf * c_front * p.lf * gamma / v + p.lr * c_rear * p.lr * gamma / v;
      const Eigen::Vector2d z = a.partialPivLu().solve(b);
      const double beta = z(0) / v;
      ReferencePoint r;
      r.kappa = kappa;
      r.v = v;
      const ReferencePoint out = WithSideslip(r, p);
      EXPECT_NEAR(out.psi_pv, -beta, 1e-12) << "kappa " << kappa << " v " << v;
      EXPECT_EQ(out.dpsi_pv, 0.0);  // constant κ and v
      EXPECT_EQ(out.ddpsi_pv, 0.0);
    }
  }
}

// The amendment vanishes at the speed where the car's velocity points along
// its heading: v² = 2 C_y (l_f + l_r) l_r / (m l_f).
TEST(Sideslip, VanishesAtNeutralSpeed) {
  const ModelParams p = TestParams(true);
  ReferencePoint r;
  r.kappa = 0.03;
  r.v = std::sqrt(2.0 * p.cornering_stiffness * (p.lf + p.lr) * p.lr / (p.mass * p.lf));
  EXPECT_NEAR(WithSideslip(r, p).psi_pv, 0.0, 1e-15);
  r.v = 1.0;  // slow: ψ_pv → −l_r κ (kinematic sideslip, velocity points inwards)
  EXPECT_NEAR(WithSideslip(r, p).psi_pv, -p.lr * r.kappa, 3e-3 * p.lr * r.kappa);
}

TEST(Sideslip, SwitchOffGivesZeroAndKeepsOtherFields) {
  const ModelParams p = TestParams(false);
  const ReferencePoint r = AnalyticReference{}.At(12.0, TestParams(true));
  ASSERT_NE(r.psi_pv, 0.0);
  const ReferencePoint out = WithSideslip(r, p);
  EXPECT_EQ(out.psi_pv, 0.0);
  EXPECT_EQ(out.dpsi_pv, 0.0);
  EXPECT_EQ(out.ddpsi_pv, 0.0);
  EXPECT_EQ(out.kappa, r.kappa);
  EXPECT_EQ(out.v, r.v);
  EXPECT_EQ(out.psi_p, r.psi_p);
}

TEST(ModelParams, CheckOptionsNamesTheBadField) {
  ModelParams p;
  EXPECT_NO_THROW(CheckOptions(p));
  p.cornering_stiffness = 0.0;  // the listing's minimum is exclusive: > 0
  try {
    CheckOptions(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cornering_stiffness"), std::string::npos) << e.what();
  }
  p = ModelParams{};
  p.mass = std::nan("");
  EXPECT_THROW(CheckOptions(p), InputError);
  p = ModelParams{};
  p.lr = -1.0;
  EXPECT_THROW(CheckOptions(p), InputError);
}

}  // namespace
}  // namespace fmpc::model

namespace fmpc::model {
namespace {

// A visitor that records the keys: each field is named exactly once.
struct KeyRecorder {
  std::vector<std::string> keys;
  std::vector<std::string> units;
  template <class T>
  void Field(const char* key, T& /*value*/, const FieldSpec& spec) {
    keys.emplace_back(key);
    units.emplace_back(spec.unit);
  }
};

TEST(ModelParams, VisitFieldsNamesEachFieldOnce) {
  ModelParams p;
  KeyRecorder r;
  fmpc::VisitFields(p, r);
  EXPECT_EQ(r.keys, (std::vector<std::string>{"mass", "yaw_inertia", "lf", "lr",
                                              "cornering_stiffness", "sideslip_amendment"}));
  EXPECT_EQ(r.units[0], "kg");
  EXPECT_EQ(r.units[4], "N/rad");
}

}  // namespace
}  // namespace fmpc::model
