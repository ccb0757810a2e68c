// Tyre models: published reference values (CommonRoad), the convention
// mapping, brush closed form against a numerical contact-patch integration,
// the friction bound, and every partial against central differences.
#include "fmpc/vehicle/tyre.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace fmpc::vehicle {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// parameters_tire.yaml of CommonRoad vehiclemodels 3.0 (the struct defaults are
// that file; spelled out here so that the test states its truth).
MagicFormulaParams CommonRoadTire() {
  MagicFormulaParams p;
  EXPECT_EQ(p.p_cx1, 1.6411);
  EXPECT_EQ(p.p_kx1, 22.303);
  EXPECT_EQ(p.p_ky1, -21.92);
  EXPECT_EQ(p.r_vy6, -10.704);
  return p;
}

void ExpectRel(double actual, double expected, double rel, const char* what) {
  EXPECT_NEAR(actual, expected, rel * std::abs(expected)) << what;
}

// Reference values of CommonRoad's tireModel.py (formula_lateral,
// formula_longitudinal, *_comb) at F_z = 4000 N, camber 0, in ITS convention.
TEST(MagicFormulaCommonRoad, PureLateralMatchesReference) {
  const MagicFormulaParams p = CommonRoadTire();
  const double alpha_deg[] = {1, 4, 8, 15};
  const double fy_ref[] = {-1463.47, -3765.52, -4193.33, -4089.35};
  for (int i = 0; i < 4; ++i) {
    const auto f = MagicFormulaCommonRoad(p, 0.0, alpha_deg[i] * kDeg, 0.0, 4000.0);
    ExpectRel(f.fy0, fy_ref[i], 1e-3, "Fy0");
    // At s = 0 the combined force equals the pure one (G = 1, S_vyk = 0).
    ExpectRel(f.fy, f.fy0, 1e-12, "Fy at s = 0");
  }
}

TEST(MagicFormulaCommonRoad, PureLongitudinalMatchesReference) {
  const MagicFormulaParams p = CommonRoadTire();
  const double s[] = {-0.05, -0.15, -0.5, 0.1};
  const double fx_ref[] = {3402.10, 4693.25, 4014.87, -4561.20};
  for (int i = 0; i < 4; ++i) {
    const auto f = MagicFormulaCommonRoad(p, s[i], 0.0, 0.0, 4000.0);
    ExpectRel(f.fx0, fx_ref[i], 1e-3, "Fx0");
    ExpectRel(f.fx, f.fx0, 1e-12, "Fx at alpha = 0");
  }
}

TEST(MagicFormulaCommonRoad, CombinedMatchesReference) {
  const MagicFormulaParams p = CommonRoadTire();
  const auto a = MagicFormulaCommonRoad(p, -0.1, 4.0 * kDeg, 0.0, 4000.0);
  ExpectRel(a.fx, 3636.8, 1e-3, "Fx(-0.1, 4deg)");
  ExpectRel(a.fy, -3331.3, 1e-3, "Fy(-0.1, 4deg)");
  const auto b = MagicFormulaCommonRoad(p, -0.2, 6.0 * kDeg, 0.0, 4000.0);
  ExpectRel(b.fx, 3953.0, 1e-3, "Fx(-0.2, 6deg)");
  ExpectRel(b.fy, -2880.3, 1e-3, "Fy(-0.2, 6deg)");
}

TEST(MagicFormulaTyre, MapsCommonRoadConventionToOurs) {
  const MagicFormulaParams p = CommonRoadTire();
  const MagicFormulaTyre tyre(p, 1.0);
  for (const double kappa : {-0.3, -0.05, 0.0, 0.1}) {
    for (const double alpha : {-0.1, 0.0, 0.07}) {
      const TyreForces ours = tyre.Evaluate(4000.0, kappa, alpha, 1.0);
      const auto cr = MagicFormulaCommonRoad(p, -kappa, -alpha, 0.0, 4000.0);
      EXPECT_DOUBLE_EQ(ours.fx, cr.fx);
      EXPECT_DOUBLE_EQ(ours.fy, cr.fy);
    }
  }
  // ISO: driving slip pushes forward, positive slip angle pushes left.
  EXPECT_GT(tyre.Evaluate(4000.0, 0.05, 0.0, 1.0).fx, 3000.0);
  EXPECT_LT(tyre.Evaluate(4000.0, -0.05, 0.0, 1.0).fx, -3000.0);
  EXPECT_NEAR(tyre.Evaluate(4000.0, 0.0, 4.0 * kDeg, 1.0).fy, 3765.52, 3.8);
  EXPECT_LT(tyre.Evaluate(4000.0, 0.0, -4.0 * kDeg, 1.0).fy, -3700.0);
}

TEST(MagicFormulaTyre, ForcesOnlyPathEqualsFullPath) {
  const MagicFormulaTyre tyre(CommonRoadTire(), 1.0);
  for (const double kappa : {-0.4, -0.01, 0.0, 0.03, 0.6}) {
    for (const double alpha : {-0.3, 0.0, 0.02, 0.2}) {
      const TyreForces a = tyre.Evaluate(5200.0, kappa, alpha, 0.8);
      const TyreForces b = tyre.EvaluateForces(5200.0, kappa, alpha, 0.8);
      EXPECT_NEAR(a.fx, b.fx, 1e-9 * (1.0 + std::abs(a.fx)));
      EXPECT_NEAR(a.fy, b.fy, 1e-9 * (1.0 + std::abs(a.fy)));
    }
  }
}

// Peak lateral force p_dy1 λ_μ F_z with λ_μ = μ / mu_nominal; stiffness unchanged.
TEST(MagicFormulaTyre, RoadMuScalesThePeakNotTheStiffness) {
  const MagicFormulaParams p = CommonRoadTire();
  const MagicFormulaTyre tyre(p, 1.0);
  const double fz = 4000.0;
  for (const double mu : {1.0, 0.5, 0.3}) {
    double peak = 0.0;
    for (double alpha = 0.0; alpha < 0.6; alpha += 1e-4) {
      peak = std::max(peak, tyre.EvaluateForces(fz, 0.0, alpha, mu).fy);
    }
    ExpectRel(peak, p.p_dy1 * mu * fz, 1e-4, "lateral peak");
    ExpectRel(tyre.Evaluate(fz, 0.0, 0.0, mu).dfy_dalpha, -p.p_ky1 * fz, 1e-9, "C_y");
  }
  EXPECT_EQ(tyre.Evaluate(fz, 0.1, 0.1, 0.0).fx, 0.0);
  EXPECT_EQ(tyre.Evaluate(0.0, 0.1, 0.1, 1.0).fy, 0.0);
  EXPECT_EQ(tyre.Evaluate(-10.0, 0.1, 0.1, 1.0).fx, 0.0);
}

template <class T>
void ExpectPartialsMatchCentralDifferences(const T& tyre, double fz, double mu, double kappa,
                                           double alpha, double rel, double h = 1e-6) {
  const TyreForces f = tyre.Evaluate(fz, kappa, alpha, mu);
  const double dfx =
      (tyre.Evaluate(fz, kappa + h, alpha, mu).fx - tyre.Evaluate(fz, kappa - h, alpha, mu).fx) /
      (2 * h);
  const double dfy =
      (tyre.Evaluate(fz, kappa, alpha + h, mu).fy - tyre.Evaluate(fz, kappa, alpha - h, mu).fy) /
      (2 * h);
  const double scale = fz * 20.0;  // slip stiffness scale [N]
  EXPECT_NEAR(f.dfx_dkappa, dfx, rel * scale) << "kappa " << kappa << " alpha " << alpha;
  EXPECT_NEAR(f.dfy_dalpha, dfy, rel * scale) << "kappa " << kappa << " alpha " << alpha;
}

TEST(MagicFormulaTyre, PartialsMatchCentralDifferences) {
  const MagicFormulaTyre full(CommonRoadTire(), 1.0);
  const MagicFormulaTyre symmetric(Pac2002Symmetric(), 1.0);
  for (const double fz : {1500.0, 4000.0, 7000.0}) {
    for (const double mu : {1.0, 0.4}) {
      for (const double kappa : {-0.6, -0.12, -0.02, 0.0, 0.015, 0.08, 0.4}) {
        for (const double alpha : {-0.35, -0.05, 0.0, 0.01, 0.12, 0.5}) {
          ExpectPartialsMatchCentralDifferences(full, fz, mu, kappa, alpha, 1e-6);
          ExpectPartialsMatchCentralDifferences(symmetric, fz, mu, kappa, alpha, 1e-6);
        }
      }
    }
  }
}

TEST(MagicFormulaTyre, SymmetricSetIsOddInAlphaAndForceFreeAtZeroSlip) {
  const MagicFormulaTyre tyre(Pac2002Symmetric(), 1.0);
  for (const double kappa : {-0.3, 0.0, 0.05}) {
    for (const double alpha : {0.01, 0.1, 0.4}) {
      const TyreForces a = tyre.Evaluate(4500.0, kappa, alpha, 1.0);
      const TyreForces b = tyre.Evaluate(4500.0, kappa, -alpha, 1.0);
      EXPECT_EQ(a.fx, b.fx);
      EXPECT_EQ(a.fy, -b.fy);
    }
  }
  const TyreForces zero = tyre.Evaluate(4500.0, 0.0, 0.0, 1.0);
  EXPECT_EQ(zero.fx, 0.0);
  EXPECT_EQ(zero.fy, 0.0);
}

// ---------------------------------------------------------------------------
// Brush model.

// Independent truth: integrate the bristle forces over a contact patch of
// half-length a with parabolic pressure q(x) = 3 F_z / (4 a) (1 − x²/a²) and
// bristle stiffness c = C / (2 a²) per length. A bristle entering at x = a
// deflects as σ (a − x) while it adheres; the local force is the smaller of
// c |σ| (a − x) and μ q(x), along σ (isotropic stiffness, so sliding and
// deflection share the direction). Returns |F|.
double PatchIntegral(double c_stiff, double sigma, double mu, double fz) {
  constexpr double a = 0.1;
  constexpr int n = 200000;
  const double c = c_stiff / (2 * a * a);
  double f = 0.0;
  const double dx = 2 * a / n;
  for (int i = 0; i < n; ++i) {
    const double x = -a + (i + 0.5) * dx;
    const double q = 3.0 * fz / (4.0 * a) * (1.0 - x * x / (a * a));
    f += std::min(c * std::abs(sigma) * (a - x), mu * q) * dx;
  }
  return f;
}

BrushParams Brush(double cx, double cy, double mu) {
  BrushParams b;
  b.cx = cx;
  b.cy = cy;
  b.fz0 = 4000.0;
  b.mu = mu;
  return b;
}

TEST(BrushTyre, PureSlipMatchesContactPatchIntegral) {
  const BrushParams b = Brush(80000.0, 60000.0, 0.9);
  const BrushTyre tyre(b, 1.0);
  const double fz = 4000.0;
  for (const double kappa : {0.002, 0.01, 0.03, 0.06, -0.02, -0.08}) {
    const double sigma = kappa / (1 + kappa);
    const double expected = PatchIntegral(b.cx, sigma, b.mu, fz);
    const TyreForces f = tyre.Evaluate(fz, kappa, 0.0, 1.0);
    EXPECT_NEAR(std::abs(f.fx), expected, 1e-5 * b.mu * fz) << kappa;
    EXPECT_EQ(std::signbit(f.fx), kappa < 0);
    EXPECT_EQ(f.fy, 0.0);
  }
  for (const double alpha : {0.002, 0.02, 0.05, -0.04, 0.1}) {
    const double expected = PatchIntegral(b.cy, std::tan(alpha), b.mu, fz);
    const TyreForces f = tyre.Evaluate(fz, 0.0, alpha, 1.0);
    EXPECT_NEAR(std::abs(f.fy), expected, 1e-5 * b.mu * fz) << alpha;
    EXPECT_EQ(std::signbit(f.fy), alpha < 0);
  }
}

TEST(BrushTyre, CombinedIsotropicMatchesContactPatchIntegral) {
  const BrushParams b = Brush(70000.0, 70000.0, 1.0);
  const BrushTyre tyre(b, 1.0);
  const double fz = 3000.0;
  for (const double kappa : {-0.05, 0.01, 0.04}) {
    for (const double alpha : {0.01, -0.03, 0.06}) {
      const double sx = kappa / (1 + kappa), sy = std::tan(alpha) / (1 + kappa);
      const double sigma = std::hypot(sx, sy);
      const double expected = PatchIntegral(tyre.LongitudinalStiffness(fz), sigma, b.mu, fz);
      const TyreForces f = tyre.Evaluate(fz, kappa, alpha, 1.0);
      EXPECT_NEAR(std::hypot(f.fx, f.fy), expected, 1e-5 * fz);
      // Along the slip direction.
      EXPECT_NEAR(f.fx * sy - f.fy * sx, 0.0, 1e-9 * fz);
    }
  }
}

TEST(BrushTyre, CombinedForceNeverExceedsMuFz) {
  const BrushTyre tyre(Brush(90000.0, 50000.0, 1.05), 1.0);
  for (const double mu : {1.0, 0.3}) {
    for (const double fz : {500.0, 4000.0, 9000.0}) {
      const double f_max = 1.05 * mu * fz;
      double largest = 0.0;
      for (double kappa = -1.5; kappa <= 2.0; kappa += 0.01) {
        for (double alpha = -1.5; alpha <= 1.5; alpha += 0.01) {
          const TyreForces f = tyre.Evaluate(fz, kappa, alpha, mu);
          ASSERT_TRUE(std::isfinite(f.fx) && std::isfinite(f.fy) && std::isfinite(f.dfx_dkappa) &&
                      std::isfinite(f.dfy_dalpha));
          largest = std::max(largest, std::hypot(f.fx, f.fy));
          ASSERT_LE(std::hypot(f.fx, f.fy), f_max * (1 + 1e-12)) << kappa << " " << alpha;
        }
      }
      EXPECT_NEAR(largest, f_max, 1e-9 * f_max);  // full sliding reaches the bound
    }
  }
  // A locked wheel slides at μ F_z against the motion.
  const TyreForces locked = tyre.Evaluate(4000.0, -1.0, 0.0, 1.0);
  EXPECT_NEAR(locked.fx, -1.05 * 4000.0, 1e-9);
}

TEST(BrushTyre, PartialsMatchCentralDifferences) {
  for (const double n : {1.0, 0.0, 0.7}) {
    BrushParams b = Brush(90000.0, 60000.0, 1.0);
    b.load_exponent = n;
    const BrushTyre tyre(b, 1.0);
    for (const double fz : {2000.0, 5000.0}) {
      for (const double kappa : {-0.9, -0.2, -0.03, 0.0, 0.004, 0.02, 0.3}) {
        for (const double alpha : {-0.4, -0.03, 0.0, 0.006, 0.05, 0.7}) {
          // The brush force has a |κ| κ term at the origin (second derivative
          // jumps), so the difference step is small enough for O(h) there.
          ExpectPartialsMatchCentralDifferences(tyre, fz, 0.8, kappa, alpha, 1e-6, 1e-8);
        }
      }
    }
  }
}

TEST(BrushTyre, StiffnessScalesWithLoadExponent) {
  BrushParams b = Brush(80000.0, 60000.0, 1.0);
  b.load_exponent = 0.5;
  const BrushTyre tyre(b, 1.0);
  const double fz = 9000.0;
  const double scale = std::sqrt(fz / b.fz0);
  EXPECT_NEAR(tyre.Evaluate(fz, 0.0, 0.0, 1.0).dfx_dkappa, b.cx * scale, 1e-9 * b.cx);
  EXPECT_NEAR(tyre.Evaluate(fz, 0.0, 0.0, 1.0).dfy_dalpha, b.cy * scale, 1e-9 * b.cy);
  EXPECT_NEAR(tyre.CorneringStiffness(fz), b.cy * scale, 1e-9 * b.cy);
  // Road μ scales the friction limit relative to mu_nominal.
  const BrushTyre wet(Brush(80000.0, 60000.0, 1.0), 0.8);
  EXPECT_NEAR(wet.Evaluate(4000.0, 0.0, 1.0, 0.4).fy, 0.5 * 4000.0, 1e-9);
}

// ---------------------------------------------------------------------------
// Stiffness helpers.

TEST(Stiffness, CorneringStiffnessFromEachModel) {
  TyreParams t;
  t.magic_formula = CommonRoadTire();
  EXPECT_NEAR(CorneringStiffness(t, 4000.0), 21.92 * 4000.0, 1e-6);
  t.model = TyreModel::kBrush;
  t.brush.load_exponent = 0.0;
  EXPECT_NEAR(CorneringStiffness(t, 6000.0), t.brush.cy, 1e-6);
  EXPECT_NEAR(LongitudinalStiffness(t, 6000.0), t.brush.cx, 1e-6);
}

TEST(Stiffness, AxleStiffnessAndUndersteerGradient) {
  VehicleParams v;  // C-class, MF: K_y ∝ F_z makes the axles' l C products equal
  const auto fz = StaticWheelLoads(v);
  EXPECT_NEAR(fz[0] + fz[1] + fz[2] + fz[3], v.mass * kGravity, 1e-9);
  EXPECT_NEAR(fz[kFL] * v.lf, fz[kRL] * v.lr, 1e-9);
  const AxleStiffness c = AxleCorneringStiffness(v);
  EXPECT_NEAR(c.front, 2 * 21.92 * fz[kFL], 1e-6);
  EXPECT_NEAR(c.rear, 2 * 21.92 * fz[kRL], 1e-6);
  EXPECT_NEAR(UndersteerGradient(v), 0.0, 1e-12);
  // Constant-stiffness brush tyres: understeer m (l_r − l_f) / (2 L C_y).
  v.tyre.model = TyreModel::kBrush;
  v.tyre.brush.load_exponent = 0.0;
  EXPECT_NEAR(UndersteerGradient(v), v.mass * (v.lr - v.lf) / (2 * v.wheelbase() * v.tyre.brush.cy),
              1e-12);
}

}  // namespace
}  // namespace fmpc::vehicle
