// Control allocation (paper §IV.C, (30)-(33); docs/allocation.md): checks
// against independent truth — the plant's own force resultant, the literal 8×8
// normal equations (31), the closed-form pseudo-inverse, closed-form responses
// of the steering loop, the brush model's round trip, mirror symmetry.
#include "fmpc/control/allocation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>
#include <vector>

#include "fmpc/common/error.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::control {
namespace {

using vehicle::kFL;
using vehicle::kFR;
using vehicle::kNumWheels;
using vehicle::kRL;
using vehicle::kRR;
using vehicle::VehicleParams;

constexpr double kMu = 1.0;
constexpr double kSpeed = 20.0;  // [m/s]

// The measured state of a car driving at `speed` with body-frame wheel-centre
// velocity angles `heading` [rad] (positive: the wheel centre moves to the
// left), road-wheel angles `steer`, slips (κ, α = steer − heading) and static
// loads. Every wheel quantity the allocator reads is set consistently.
AllocationFeedback Measured(const VehicleParams& p, double speed,
                            const std::array<double, 4>& steer,
                            const std::array<double, 4>& heading = {},
                            const std::array<double, 4>& kappa = {}) {
  AllocationFeedback m;
  const auto fz = vehicle::StaticWheelLoads(p);
  for (int i = 0; i < kNumWheels; ++i) {
    WheelFeedback& w = m.wheels[i];
    w.steer = steer[i];
    w.fz = fz[i];
    w.kappa = kappa[i];
    w.alpha = steer[i] - heading[i];
    const double ub = speed * std::cos(heading[i]), vb = speed * std::sin(heading[i]);
    w.u = ub * std::cos(steer[i]) + vb * std::sin(steer[i]);
    w.v = -ub * std::sin(steer[i]) + vb * std::cos(steer[i]);
    w.omega = (1.0 + kappa[i]) * w.u / p.wheel_radius;
  }
  return m;
}

// Mirror image (y → −y): FL ↔ FR, RL ↔ RR, angles and lateral quantities negated.
AllocationFeedback Mirror(const AllocationFeedback& m) {
  AllocationFeedback r = m;
  for (int i = 0; i < kNumWheels; ++i) {
    const WheelFeedback& w = m.wheels[vehicle::MirrorWheel(i)];
    WheelFeedback& o = r.wheels[i];
    o = w;
    o.steer = -w.steer;
    o.alpha = -w.alpha;
    o.v = -w.v;
    o.fy = -w.fy;
  }
  return r;
}

double RelDiff(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

TyreForceVector Solve31(const AllocationMatrix& b, const Eigen::Vector3d& q,
                        const TyreForceVector& w, const Eigen::Vector3d& u) {
  // The literal normal equations (31), 8×8, full-pivot LU.
  const Eigen::Matrix<double, 8, 8> h =
      b.transpose() * q.asDiagonal() * b + Eigen::Matrix<double, 8, 8>(w.asDiagonal());
  return h.fullPivLu().solve(b.transpose() * q.asDiagonal() * u);
}

TyreForceVector MinimumNorm(const AllocationMatrix& b, const Eigen::Vector3d& q,
                            const Eigen::Vector3d& u,
                            const TyreForceVector& w = TyreForceVector::Ones()) {
  // Pseudo-inverse of √Q B D, D = W^(−1/2): the W-weighted minimum-norm exact
  // solution F = D (√Q B D)⁺ √Q u (W = I: the plain minimum norm).
  const TyreForceVector d = w.cwiseSqrt().cwiseInverse();
  const Eigen::Matrix<double, 3, 8> sb = q.cwiseSqrt().asDiagonal() * b * d.asDiagonal();
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(sb);
  const Eigen::VectorXd x = cod.solve(Eigen::VectorXd(q.cwiseSqrt().cwiseProduct(u)));
  return d.cwiseProduct(TyreForceVector(x));
}

double WheelForce(const TyreForceVector& f, int i) {
  return std::hypot(f[FxIndex(i)], f[FyIndex(i)]);
}

// ---------------------------------------------------------------------------
// B(δ) and (31)

TEST(AllocationMatrix, MapsWheelForcesLikeThePlant) {
  // The plant's resultant: rotate each wheel force by δ, sum, moment x f_y − y f_x.
  const VehicleParams p;
  const std::array<double, 4> steer = {0.3, -0.2, 0.1, -0.05};
  const AllocationMatrix b = AllocationMatrixAt(p, steer);
  TyreForceVector f;
  f << 1200, -300, 800, 2500, -400, 900, 100, -1700;
  Eigen::Vector3d expected = Eigen::Vector3d::Zero();
  for (int i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(steer[i]), s = std::sin(steer[i]);
    const double fx = f[2 * i] * c - f[2 * i + 1] * s, fy = f[2 * i] * s + f[2 * i + 1] * c;
    expected += Eigen::Vector3d(fx, fy, p.WheelX(i) * fy - p.WheelY(i) * fx);
  }
  EXPECT_LT((b * f - expected).norm(), 1e-9);
}

TEST(Allocation, FeasibleDemandsAreReproducedByTheMinimumNormSolution) {
  const VehicleParams p;
  const std::array<double, 4> steer = {0.05, 0.04, -0.02, -0.03};
  const AllocationFeedback m = Measured(p, kSpeed, steer, steer);  // zero slip: W at its floor
  const double budget = 0.5 * kMu * p.mass * vehicle::kGravity;    // |F| ≤ 0.5 μ m g
  const std::vector<Eigen::Vector3d> demands = {{0.5 * budget, 0, 0},
                                                {0, budget, 0},
                                                {-budget, 0.2 * budget, 1500},
                                                {0.3 * budget, -0.8 * budget, -2500},
                                                {0.6 * budget, 0.6 * budget, 3000},
                                                {0, 0, 4000}};
  const AllocationMatrix b = AllocationMatrixAt(p, steer);
  const double fz_ref = 0.25 * p.mass * vehicle::kGravity;
  for (const double n : {0.0, 2.0}) {  // the paper's W; W scaled by load (default)
    AllocationOptions o;
    o.load_scaling = n;
    for (const Eigen::Vector3d& u : demands) {
      Allocator a(p, o);
      const AllocationResult& r = a.Allocate(u, m, kMu);
      ASSERT_EQ(r.status, AllocationStatus::kOk);
      for (int j = 0; j < 8; ++j) {
        EXPECT_DOUBLE_EQ(r.weights[j], o.w_min * std::pow(fz_ref / m.wheels[j / 2].fz, n));
      }
      // Residual: only from the floor of W. Independent path: the literal 8×8
      // normal equations; for W = w I it is ≈ w_min / (4 q_force) relative.
      const TyreForceVector f31 = Solve31(b, a.q(), r.weights, u);
      EXPECT_LT((r.residual - (b * f31 - u)).norm(), 1e-6 * r.residual.norm());
      const double rel = r.residual.norm() / u.norm();
      EXPECT_LT(rel, 3e-5) << "u = " << u.transpose();
      EXPECT_LT((b * r.forces - u - r.residual).norm(), 1e-9 * u.norm());
      // The W-weighted minimum-norm exact solution, by a pseudo-inverse (COD).
      const TyreForceVector f_pinv = MinimumNorm(b, a.q(), u, r.weights);
      const double dev = (r.forces - f_pinv).norm() / f_pinv.norm();
      EXPECT_LT(dev, 3e-5) << "u = " << u.transpose();
      std::printf(
          "n = %.0f, u* = [%7.0f %7.0f %7.0f]: |B F* - u*|/|u*| = %.2e, "
          "|F* - F_pinv|/|F_pinv| = %.2e\n",
          n, u[0], u[1], u[2], rel, dev);
    }
  }
}

TEST(Allocation, LoadScalingWeighsTyreUtilisation) {
  // Same slips, different loads: W ∝ (F_z,ref / F_z)^n; n = 2 equalises the
  // utilisation penalty W (F/F_z)² between two tyres at the same slip.
  const VehicleParams p;
  AllocationFeedback m = Measured(p, kSpeed, {0.04, 0.04, 0.04, 0.04});
  m.wheels[kFL].fz = 2000.0;
  m.wheels[kFR].fz = 5000.0;
  for (const double n : {0.0, 1.0, 2.0}) {
    AllocationOptions o;
    o.load_scaling = n;
    Allocator a(p, o);
    const AllocationResult& r = a.Allocate({0, 3000, 0}, m, kMu);
    EXPECT_NEAR(r.weights[FyIndex(kFL)] / r.weights[FyIndex(kFR)], std::pow(5000.0 / 2000.0, n),
                1e-12);
    EXPECT_NEAR(r.weights[FxIndex(kFL)] / r.weights[FxIndex(kFR)], std::pow(5000.0 / 2000.0, n),
                1e-12);
    if (n == 2.0) {
      // Lateral utilisation |F_y|/F_z: the lighter FL is not asked for more than FR.
      EXPECT_LT(std::abs(r.forces[FyIndex(kFL)]) / 2000.0,
                std::abs(r.forces[FyIndex(kFR)]) / 5000.0);
    }
  }
  // An unloaded wheel is not asked for force.
  m.wheels[kRL].fz = 0.0;
  Allocator a(p);
  const AllocationResult& r = a.Allocate({1000, 3000, 500}, m, kMu);
  EXPECT_EQ(r.weights[FxIndex(kRL)], a.options().w_max);
  EXPECT_EQ(r.weights[FyIndex(kRL)], a.options().w_max);
  EXPECT_LT(WheelForce(r.forces, kRL), 0.01 * WheelForce(r.forces, kRR));
}

TEST(Allocation, EqualsTheNormalEquationsWithSaturationWeights) {
  // A state with every weight different: F* must solve (31) as printed.
  const VehicleParams p;
  Allocator a(p);
  const std::array<double, 4> steer = {0.12, 0.09, -0.03, 0.02};
  const std::array<double, 4> heading = {0.02, -0.01, 0.04, -0.09};
  const AllocationFeedback m = Measured(p, kSpeed, steer, heading, {0.01, -0.03, 0.05, 0.0});
  const Eigen::Vector3d u(2500, 7000, -1800);
  const AllocationResult& r = a.Allocate(u, m, 0.8);
  ASSERT_EQ(r.status, AllocationStatus::kOk);
  ASSERT_EQ(r.solves, 1);
  for (int j = 0; j < 8; ++j) EXPECT_GT(r.weights[j], 10.0 * a.options().w_min) << j;
  const TyreForceVector f31 = Solve31(AllocationMatrixAt(p, steer), a.q(), r.weights, u);
  EXPECT_LT((r.forces - f31).norm(), 1e-9 * f31.norm());
}

TEST(Allocation, SaturatedWheelShedsForceToWheelsWithMargin) {
  // FL near saturation (high slip angle, or a low load at the slip its share
  // needs): against the same allocation with a healthy FL — for the paper's W
  // (load_scaling 0) that is the unweighted minimum-norm solution — FL's force
  // drops and every other wheel's rises.
  const VehicleParams p;
  const std::array<double, 4> steer = {0.01, 0.01, 0.01, 0.01};
  const Eigen::Vector3d u(1000, 5000, 0);
  const AllocationMatrix b = AllocationMatrixAt(p, steer);
  const AllocationFeedback healthy = Measured(p, kSpeed, steer, steer);  // zero slip
  for (const double n : {0.0, 2.0}) {
    for (const bool low_load : {false, true}) {
      std::array<double, 4> heading = steer;
      heading[kFL] = low_load ? -0.08 : -0.12;
      AllocationFeedback m = Measured(p, kSpeed, steer, heading);
      AllocationFeedback ref = healthy;
      if (low_load) {
        m.wheels[kFL].fz = 800.0;
        if (n != 0.0) ref.wheels[kFL].fz = 800.0;  // the load alone already sheds
      }
      AllocationOptions o;
      o.load_scaling = n;
      Allocator a(p, o), a0(p, o);
      const AllocationResult& r = a.Allocate(u, m, kMu);
      const AllocationResult& r0 = a0.Allocate(u, ref, kMu);
      ASSERT_EQ(r.status, AllocationStatus::kOk);
      if (n == 0.0) {
        const TyreForceVector f0 = MinimumNorm(b, a.q(), u);
        EXPECT_LT((r0.forces - f0).norm(), 1e-4 * f0.norm());
      }
      EXPECT_GT(r.weights[FyIndex(kFL)], 1e3 * r.weights[FyIndex(kFR)]);
      EXPECT_LT(WheelForce(r.forces, kFL), 0.5 * WheelForce(r0.forces, kFL));
      for (const int i : {kFR, kRL, kRR}) {
        EXPECT_GT(WheelForce(r.forces, i), WheelForce(r0.forces, i)) << i;
      }
      EXPECT_LT(r.residual.norm(), 0.02 * u.norm());
      std::printf(
          "n = %.0f, %s FL: |F_FL| %.0f N (healthy %.0f N), W_y,FL = %.1f, |residual| %.1f N\n", n,
          low_load ? "low-load" : "high-slip", WheelForce(r.forces, kFL),
          WheelForce(r0.forces, kFL), r.weights[FyIndex(kFL)], r.residual.norm());
    }
  }
}

// ---------------------------------------------------------------------------
// (32)

TEST(SaturationWeight, MapsTheSlopeRatio) {
  const double w_min = 1e-6, w_max = 1e3, c = 8e4;
  EXPECT_EQ(SaturationWeight(c, c, w_min, w_max), w_min);               // linear range
  EXPECT_EQ(SaturationWeight(1.2 * c, c, w_min, w_max), w_min);         // ratio clamped to 1
  EXPECT_NEAR(SaturationWeight(0.5 * c, c, w_min, w_max), 1.0, 1e-12);  // tan(π/4)
  EXPECT_NEAR(SaturationWeight(0.25 * c, c, w_min, w_max), std::tan(0.375 * std::numbers::pi),
              1e-12);
  EXPECT_EQ(SaturationWeight(0.0, c, w_min, w_max), w_max);       // saturated
  EXPECT_EQ(SaturationWeight(-0.3 * c, c, w_min, w_max), w_max);  // past the peak
  EXPECT_EQ(SaturationWeight(c, 0.0, w_min, w_max), w_max);       // unloaded wheel
  EXPECT_EQ(SaturationWeight(std::nan(""), c, w_min, w_max), w_max);
}

TEST(SaturationWeight, GrowsMonotonicallyWithSlipUntilSliding) {
  const VehicleParams p;
  Allocator a(p);
  const vehicle::BrushTyre& t = a.estimator();
  const double fz = 4000.0, w_min = a.options().w_min, w_max = a.options().w_max;
  const double mu_t = EstimatorBrush(p.tyre).mu;
  // Lateral: sliding starts at tan α_sl = 3 μ F_z / C_y; longitudinal at
  // |κ|/(1 + κ) = 3 μ F_z / C_x.
  const double alpha_sl = std::atan(3.0 * mu_t * fz / t.CorneringStiffness(fz));
  const double s_sl = 3.0 * mu_t * fz / t.LongitudinalStiffness(fz);
  const int n = 400;
  double w_prev = 0.0, wx_plus = 0.0, wx_minus = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double alpha = alpha_sl * k / n;
    const vehicle::TyreForces f = t.Evaluate(fz, 0.0, alpha, kMu);
    const double w = SaturationWeight(f.dfy_dalpha, t.CorneringStiffness(fz), w_min, w_max);
    EXPECT_GE(w, w_prev) << alpha;
    w_prev = w;
    // Longitudinal, driving (κ = s/(1 − s)) and braking (κ = −s/(1 + s)).
    const double s = 0.999 * s_sl * k / n;
    const vehicle::TyreForces fp = t.Evaluate(fz, s / (1.0 - s), 0.0, kMu);
    const vehicle::TyreForces fm = t.Evaluate(fz, -s / (1.0 + s), 0.0, kMu);
    const double cx = t.LongitudinalStiffness(fz);
    const double wp = SaturationWeight(fp.dfx_dkappa, cx, w_min, w_max);
    const double wm = SaturationWeight(fm.dfx_dkappa, cx, w_min, w_max);
    EXPECT_GE(wp, wx_plus) << s;
    EXPECT_GE(wm, wx_minus) << s;
    wx_plus = wp;
    wx_minus = wm;
  }
  EXPECT_EQ(w_prev, w_max);  // at the onset of sliding
  const vehicle::TyreForces f0 = t.Evaluate(fz, 0.0, 0.0, kMu);
  EXPECT_EQ(SaturationWeight(f0.dfy_dalpha, t.CorneringStiffness(fz), w_min, w_max), w_min);
  const vehicle::TyreForces f_half = t.Evaluate(fz, 0.0, 0.3 * alpha_sl, kMu);
  EXPECT_GT(SaturationWeight(f_half.dfy_dalpha, t.CorneringStiffness(fz), w_min, w_max), 0.1);
}

TEST(EstimatorBrush, AgreesWithThePlantTyreInTheLinearRange) {
  VehicleParams p;  // Magic Formula plant tyre
  const vehicle::BrushParams est = EstimatorBrush(p.tyre);
  const vehicle::BrushTyre brush(est, p.tyre.mu_nominal);
  for (const double fz : {800.0, 2500.0, 4403.0, 7000.0}) {
    EXPECT_NEAR(brush.CorneringStiffness(fz) / vehicle::CorneringStiffness(p.tyre, fz), 1.0, 1e-9);
    EXPECT_NEAR(brush.LongitudinalStiffness(fz) / vehicle::LongitudinalStiffness(p.tyre, fz), 1.0,
                1e-9);
  }
  EXPECT_EQ(est.mu, std::min(p.tyre.magic_formula.p_dx1, p.tyre.magic_formula.p_dy1));
  p.tyre.model = vehicle::TyreModel::kBrush;
  const vehicle::BrushParams same = EstimatorBrush(p.tyre);
  EXPECT_EQ(same.cx, p.tyre.brush.cx);
  EXPECT_EQ(same.cy, p.tyre.brush.cy);
  EXPECT_EQ(same.mu, p.tyre.brush.mu);
  EXPECT_EQ(same.load_exponent, p.tyre.brush.load_exponent);
}

// ---------------------------------------------------------------------------
// (33): the integral steering law on a static linear "plant" F̂_y = C (δ − β)

// e(t) of the loop s² + a s + b driven by a step e0 (E(s) = e0 s / (s² + a s + b)).
double SecondOrderError(double e0, double a, double b, double t) {
  const std::complex<double> d = std::sqrt(std::complex<double>(a * a / 4.0 - b, 0.0));
  const std::complex<double> s1 = -a / 2.0 + d, s2 = -a / 2.0 - d;
  return e0 * ((s1 * std::exp(s1 * t) - s2 * std::exp(s2 * t)) / (s1 - s2)).real();
}

TEST(IntegralSteerLaw, FirstOrderLoopHasTimeConstantOneOverCK1) {
  const double c = 1e5, beta = 0.01, target = 3000.0, k1 = 2e-4, dt = 1e-3;
  IntegralSteerLaw law(k1, 0.0, 0.5, 100.0, dt);
  law.Reset(0.0);
  const double tau = 1.0 / (c * k1);  // 0.05 s
  const double e0 = target + c * beta;
  double t63 = -1.0;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * dt;
    const double e = target - c * (law.delta() - beta);
    EXPECT_NEAR(e, e0 * std::exp(-t / tau), 5e-3 * e0) << t;
    if (t63 < 0.0 && e <= e0 * std::exp(-1.0)) t63 = t;
    law.Step(e);
  }
  EXPECT_NEAR(t63, tau, 0.02 * tau);
  EXPECT_NEAR(target - c * (law.delta() - beta), e0 * std::exp(-0.301 / tau), 5e-3 * e0);
}

TEST(IntegralSteerLaw, SecondOrderLoopMatchesTheClosedForm) {
  const double c = 1e5, beta = -0.02, target = 2000.0, dt = 1e-4;
  const AllocationOptions defaults;
  for (const double k2 : {defaults.k2, 3e-3}) {  // overdamped (default), underdamped
    IntegralSteerLaw law(defaults.k1, k2, 0.5, 100.0, dt);
    law.Reset(0.0);
    const double a = c * defaults.k1, b = c * k2, e0 = target + c * beta;
    for (int k = 0; k <= 20000; ++k) {
      const double e = target - c * (law.delta() - beta);
      if (k % 10 == 0) {
        EXPECT_NEAR(e, SecondOrderError(e0, a, b, k * dt), 3e-3 * std::abs(e0)) << k * dt;
      }
      law.Step(e);
    }
    EXPECT_NEAR(c * (law.delta() - beta), target, 1e-3);
  }
}

TEST(IntegralSteerLaw, DoubleIntegralRejectsARampingSlipAngle) {
  // β = β̇ t: steady error β̇ / K_1 with K_2 = 0, zero with K_2 > 0.
  const double c = 1e5, target = 1500.0, beta_rate = 0.05, dt = 1e-3;
  const AllocationOptions d;
  for (const double k2 : {0.0, d.k2}) {
    IntegralSteerLaw law(d.k1, k2, 1.0, 100.0, dt);
    law.Reset(0.0);
    double e = 0.0;
    for (int k = 0; k <= 4000; ++k) {
      e = target - c * (law.delta() - beta_rate * k * dt);
      law.Step(e);
    }
    if (k2 == 0.0) {
      EXPECT_NEAR(e, beta_rate / d.k1, 0.01 * beta_rate / d.k1);
    } else {
      EXPECT_LT(std::abs(e), 1.0);
    }
  }
}

TEST(IntegralSteerLaw, AntiWindupHoldsTheLimitAndRecovers) {
  const double c = 1e5, beta = 0.0, dt = 1e-3, angle_max = 0.1, rate_max = 2.0;
  const AllocationOptions d;
  IntegralSteerLaw law(d.k1, d.k2, angle_max, rate_max, dt);
  law.Reset(0.0);
  double z_at_limit = 0.0;
  bool reached = false;
  // 2 s demanding δ = 0.3 (beyond the range), then δ = 0.05.
  for (int k = 0; k < 2000; ++k) {
    const double before = law.delta();
    const bool limited = law.Step(c * 0.3 - c * (law.delta() - beta));
    EXPECT_LE(std::abs(law.delta()), angle_max);
    EXPECT_LE(std::abs(law.delta() - before), rate_max * dt * (1 + 1e-12));
    if (!reached && law.delta() == angle_max) {
      reached = true;
      z_at_limit = law.z();
    }
    if (reached) {
      EXPECT_TRUE(limited);
    }
  }
  ASSERT_TRUE(reached);
  EXPECT_EQ(law.delta(), angle_max);
  EXPECT_EQ(law.z(), z_at_limit);  // frozen while saturated
  int left = -1, settled = -1;
  for (int k = 0; k < 2000; ++k) {
    law.Step(c * 0.05 - c * (law.delta() - beta));
    if (left < 0 && law.delta() < angle_max) left = k;
    if (settled < 0 && std::abs(law.delta() - 0.05) < 0.01 * 0.05) settled = k;
  }
  EXPECT_EQ(left, 0);  // leaves the limit at once
  EXPECT_GE(settled, 0);
  EXPECT_LT(settled * dt, 0.6);  // ~ the unsaturated loop's settling
  EXPECT_NEAR(law.delta(), 0.05, 1e-5);
  std::printf("anti-windup: settled to 1%% in %.3f s after 2 s at the limit\n", settled * dt);
}

TEST(IntegralSteerLaw, HoldsAtStandstill) {
  IntegralSteerLaw law(2e-4, 8e-4, 0.5, 2.0, 1e-3);
  law.Reset(0.02);
  for (int k = 0; k < 1000; ++k) law.Step(5000.0, 0.0);
  EXPECT_EQ(law.delta(), 0.02);
  EXPECT_EQ(law.z(), 0.0);
}

// ---------------------------------------------------------------------------
// (33): the inverse-tyre steering law

TEST(Allocation, InverseTyreLawRoundTripsTheBrushModel) {
  const VehicleParams p;
  AllocationOptions o;
  o.steer_law = SteerLaw::kInverseTyre;
  o.peak_fraction = 1.0;
  const std::array<double, 4> steer = {0.03, 0.02, 0.01, -0.01};
  const std::array<double, 4> heading = {0.015, 0.012, -0.02, -0.025};
  const std::array<double, 4> kappa = {0.02, -0.01, 0.0, 0.03};
  const AllocationFeedback m = Measured(p, kSpeed, steer, heading, kappa);
  for (const double scale : {1.0, 10.0}) {  // within, then far beyond, the friction budget
    Allocator a(p, o);
    const Eigen::Vector3d u = scale * Eigen::Vector3d(800, 4000, 600);
    const AllocationResult& r = a.Allocate(u, m, kMu);
    ASSERT_EQ(r.status, AllocationStatus::kOk);
    for (int i = 0; i < kNumWheels; ++i) {
      const double fz = m.wheels[i].fz;
      const double alpha = r.command.steer[i] - heading[i];  // δ − velocity angle
      const double fy = a.estimator().Evaluate(fz, kappa[i], alpha, kMu).fy;
      const double f_max = EstimatorBrush(p.tyre).mu * fz;
      if (scale == 1.0) {
        EXPECT_NEAR(fy, r.forces[FyIndex(i)], 1e-9 * f_max) << i;
      } else {
        // Clamped at the onset of sliding: |F| = F_max there, and more slip
        // gives no adhesion-range force.
        const vehicle::TyreForces f = a.estimator().Evaluate(fz, kappa[i], alpha, kMu);
        EXPECT_GT(std::abs(r.forces[FyIndex(i)]), std::abs(fy)) << i;
        EXPECT_NEAR(std::hypot(f.fx, f.fy), f_max, 1e-6 * f_max) << i;
        const vehicle::TyreForces below = a.estimator().Evaluate(fz, kappa[i], 0.9 * alpha, kMu);
        EXPECT_LT(std::hypot(below.fx, below.fy), f_max * (1 - 1e-4)) << i;
        if (kappa[i] == 0.0) {
          EXPECT_NEAR(alpha, std::atan(3.0 * f_max / a.estimator().CorneringStiffness(fz)), 1e-12);
        }
      }
    }
  }
  // The default peak_fraction caps targets at 0.95 of the peak.
  AllocationOptions o95;
  o95.steer_law = SteerLaw::kInverseTyre;
  Allocator a(p, o95);
  const AllocationFeedback straight = Measured(p, kSpeed, {0, 0, 0, 0});
  const AllocationResult& r = a.Allocate({0, 40000, 0}, straight, kMu);
  for (int i = 0; i < kNumWheels; ++i) {
    const double fz = straight.wheels[i].fz;
    const double fy = a.estimator().Evaluate(fz, 0.0, r.command.steer[i], kMu).fy;
    EXPECT_NEAR(fy, 0.95 * EstimatorBrush(p.tyre).mu * fz, 1e-6 * fz) << i;
  }
}

// ---------------------------------------------------------------------------
// (33): torques

TEST(Allocation, TorquesAreRadiusTimesForceWithinTheLimits) {
  VehicleParams p;
  const std::array<double, 4> steer = {0.02, 0.02, 0.0, 0.0};
  const AllocationFeedback m = Measured(p, kSpeed, steer, steer);
  {
    Allocator a(p);
    const AllocationResult& r = a.Allocate({3000, 1000, 500}, m, kMu);
    for (int i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(r.command.torque[i], p.wheel_radius * r.forces[FxIndex(i)], 1e-9);
      EXPECT_FALSE(r.torque_limited[i]);
    }
  }
  {
    // Beyond the motors: at 20 m/s the power limit gives T ≤ P/ω per wheel.
    Allocator a(p);
    const AllocationResult& r = a.Allocate({14000, 0, 0}, m, kMu);
    const double t_max = p.torque_front.drive_power_max / (kSpeed / p.wheel_radius);
    for (int i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(r.command.torque[i], t_max, 1e-9) << i;
      EXPECT_TRUE(r.torque_limited[i]);
    }
    EXPECT_NEAR(r.residual[0], 4 * t_max / p.wheel_radius - 14000, 5.0);
    // The lateral forces keep their first-pass values (no chase of the lost
    // F_x through opposed lateral forces): F_y, M_z miss by ~ sin δ ΔF_x.
    std::printf("power limit: residual [%.0f %.0f %.0f], F*_y [%.0f %.0f %.0f %.0f]\n",
                r.residual[0], r.residual[1], r.residual[2], r.forces[1], r.forces[3], r.forces[5],
                r.forces[7]);
    for (int i = 0; i < kNumWheels; ++i) EXPECT_LT(std::abs(r.forces[FyIndex(i)]), 300.0) << i;
  }
  // Front-driven car: the rear wheels only brake.
  p.torque_rear.driven = false;
  {
    Allocator a(p);
    const Eigen::Vector3d u(3000, 1000, 500);
    const AllocationResult& r = a.Allocate(u, m, kMu);
    EXPECT_EQ(r.forces[FxIndex(kRL)], 0.0);
    EXPECT_EQ(r.forces[FxIndex(kRR)], 0.0);
    EXPECT_EQ(r.command.torque[kRL], 0.0);
    EXPECT_EQ(r.command.torque[kRR], 0.0);
    EXPECT_GT(r.solves, 1);
    EXPECT_NEAR(r.forces[FxIndex(kFL)] + r.forces[FxIndex(kFR)], u[0],
                0.01 * u[0]);  // the front takes it all
    EXPECT_LT(r.residual.norm(), 0.02 * u.norm());
    const AllocationResult& brake = a.Allocate({-4000, 0, 0}, m, kMu);
    EXPECT_LT(brake.command.torque[kRL], 0.0);
    EXPECT_LT(brake.command.torque[kRR], 0.0);
  }
  {
    AllocationOptions o;
    o.redistribute = false;  // the paper: clamp the torque only
    Allocator a(p, o);
    const AllocationResult& r = a.Allocate({3000, 1000, 500}, m, kMu);
    EXPECT_GT(r.forces[FxIndex(kRL)], 0.0);
    EXPECT_EQ(r.command.torque[kRL], 0.0);
    EXPECT_EQ(r.command.torque[kRR], 0.0);
    EXPECT_TRUE(r.torque_limited[kRL]);
    EXPECT_EQ(r.solves, 1);
  }
}

TEST(Allocation, UnsteeredWheelsKeepTheirEstimatedLateralForce) {
  VehicleParams p;
  p.steer_rear.steered = false;
  Allocator a(p);
  const std::array<double, 4> heading = {-0.01, -0.01, -0.02, -0.02};
  const AllocationFeedback m = Measured(p, kSpeed, {0.0, 0.0, 0.0, 0.0}, heading);
  const Eigen::Vector3d u(500, 3000, 200);
  for (int k = 0; k < 20; ++k) a.Allocate(u, m, kMu);
  const AllocationResult& r = a.result();
  for (const int i : {kRL, kRR}) {
    EXPECT_EQ(r.command.steer[i], 0.0);
    EXPECT_EQ(r.forces[FyIndex(i)], r.estimated[FyIndex(i)]);
    EXPECT_GT(r.estimated[FyIndex(i)], 100.0);  // it acts
  }
  EXPECT_LT(r.residual.norm(), 0.01 * u.norm());  // FL, FR steer for the rest
  for (const int i : {kFL, kFR}) {                // and steer towards F̂_y = F*_y
    EXPECT_EQ(r.command.steer[i] > 0.0, r.forces[FyIndex(i)] > r.estimated[FyIndex(i)]) << i;
  }
}

// ---------------------------------------------------------------------------
// Symmetry, determinism, real-time contract

TEST(Allocation, MirroredDemandAndStateGiveMirroredCommands) {
  const VehicleParams p;
  const std::array<double, 4> steer = {0.05, 0.035, -0.01, 0.02};
  const std::array<double, 4> heading = {0.01, -0.02, 0.03, -0.04};
  const AllocationFeedback m = Measured(p, kSpeed, steer, heading, {0.01, -0.02, 0.04, 0.0});
  AllocationFeedback mm = Mirror(m);
  const Eigen::Vector3d u(1500, 4500, -2000);
  const Eigen::Vector3d um(u[0], -u[1], -u[2]);
  for (const SteerLaw law : {SteerLaw::kIntegral, SteerLaw::kInverseTyre}) {
    AllocationOptions o;
    o.steer_law = law;
    Allocator a(p, o), b(p, o);
    for (int k = 0; k < 50; ++k) {
      const AllocationResult& r = a.Allocate(u, m, kMu);
      const AllocationResult& s = b.Allocate(um, mm, kMu);
      for (int i = 0; i < kNumWheels; ++i) {
        const int j = vehicle::MirrorWheel(i);
        EXPECT_LE(RelDiff(s.command.steer[j], -r.command.steer[i]), 1e-12);
        EXPECT_LE(RelDiff(s.command.torque[j], r.command.torque[i]), 1e-12);
        EXPECT_LE(RelDiff(s.forces[FxIndex(j)], r.forces[FxIndex(i)]), 1e-12);
        EXPECT_LE(RelDiff(s.forces[FyIndex(j)], -r.forces[FyIndex(i)]), 1e-12);
      }
    }
  }
}

TEST(Allocation, UsesNoHeapAndRepeats) {
  const VehicleParams p;
  for (const SteerLaw law : {SteerLaw::kIntegral, SteerLaw::kInverseTyre}) {
    AllocationOptions o;
    o.steer_law = law;
    Allocator a(p, o);
    std::vector<AllocationResult> first(300);
    AllocationFeedback m = Measured(p, kSpeed, {0.02, 0.01, 0.0, -0.01}, {0.0, 0.0, 0.01, 0.0});
    auto run = [&](std::vector<AllocationResult>* out) {
      for (int k = 0; k < 300; ++k) {
        m.wheels[kFL].alpha = 0.001 * (k % 90);
        m.wheels[kRR].kappa = -0.0005 * (k % 70);
        const Eigen::Vector3d u(20.0 * k, 4000.0 - 15.0 * k, 1000.0 * std::sin(0.05 * k));
        (*out)[k] = a.Allocate(u, m, k % 3 == 0 ? 0.6 : 1.0);
      }
    };
    {
      testing::HeapCounter counter;
      run(&first);
      EXPECT_EQ(counter.count(), 0u);
    }
    a.Reset();
    std::vector<AllocationResult> second(300);
    run(&second);
    for (int k = 0; k < 300; ++k) {
      EXPECT_EQ(first[k].forces, second[k].forces);
      EXPECT_EQ(first[k].command.steer, second[k].command.steer);
      EXPECT_EQ(first[k].command.torque, second[k].command.torque);
    }
  }
}

TEST(Allocation, InvalidInputHoldsThePreviousCommand) {
  const VehicleParams p;
  Allocator a(p);
  const AllocationFeedback m = Measured(p, kSpeed, {0.02, 0.02, 0.0, 0.0});
  const vehicle::ActuatorCommand good = a.Allocate({1000, 2000, 300}, m, kMu).command;
  const double nan = std::nan("");
  AllocationFeedback bad = m;
  bad.wheels[kRL].fz = nan;
  for (int c = 0; c < 3; ++c) {
    const AllocationResult& r = c == 0   ? a.Allocate({nan, 0, 0}, m, kMu)
                                : c == 1 ? a.Allocate({0, 0, 0}, bad, kMu)
                                         : a.Allocate({0, 0, 0}, m, nan);
    EXPECT_EQ(r.status, AllocationStatus::kInvalidInput);
    EXPECT_EQ(r.command.steer, good.steer);
    EXPECT_EQ(r.command.torque, good.torque);
  }
  // A demand so large that the solve overflows: held and flagged.
  const AllocationResult& r = a.Allocate({1e308, 1e308, 1e308}, m, kMu);
  EXPECT_EQ(r.status, AllocationStatus::kSolveFailed);
  EXPECT_EQ(r.command.steer, good.steer);
  EXPECT_EQ(r.command.torque, good.torque);
  EXPECT_EQ(a.Allocate({1000, 2000, 300}, m, kMu).status, AllocationStatus::kOk);
}

// The simulator's converter copies the same-named wheel outputs, wheel by wheel.
TEST(Allocation, FeedbackFromCopiesThePlantsWheelOutputs) {
  vehicle::PlantOutput plant;
  for (int i = 0; i < kNumWheels; ++i) {
    vehicle::WheelOutput& w = plant.wheels[i];
    const double b = 10.0 * i;
    w = {.steer = b + 1,
         .torque = b + 2,
         .wheel_torque = b + 3,
         .omega = b + 4,
         .fz = b + 5,
         .kappa = b + 6,
         .alpha = b + 7,
         .fx = b + 8,
         .fy = b + 9,
         .dfx_dkappa = b + 10,
         .dfy_dalpha = b + 11,
         .u = b + 12,
         .v = b + 13};
  }
  const AllocationFeedback f = FeedbackFrom(plant);
  for (int i = 0; i < kNumWheels; ++i) {
    const vehicle::WheelOutput& w = plant.wheels[i];
    const WheelFeedback& m = f.wheels[i];
    EXPECT_EQ(m.steer, w.steer);
    EXPECT_EQ(m.omega, w.omega);
    EXPECT_EQ(m.fz, w.fz);
    EXPECT_EQ(m.kappa, w.kappa);
    EXPECT_EQ(m.alpha, w.alpha);
    EXPECT_EQ(m.fy, w.fy);
    EXPECT_EQ(m.u, w.u);
    EXPECT_EQ(m.v, w.v);
  }
}

TEST(Allocation, ConstructionValidates) {
  const VehicleParams p;
  AllocationOptions o;
  o.w_min = 10.0;
  o.w_max = 1.0;
  EXPECT_THROW(Allocator(p, o), InputError);
  o = {};
  o.k1 = 0.0;
  EXPECT_THROW(Allocator(p, o), InputError);
  o = {};
  o.q_force = std::nan("");
  EXPECT_THROW(Allocator(p, o), InputError);
  EXPECT_THROW(Allocator(p, {}, 0.0), InputError);
  o = {};
  o.load_scaling = -1.0;
  EXPECT_THROW(Allocator(p, o), InputError);
  try {
    o = {};
    o.peak_fraction = 2.0;
    Allocator bad(p, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("peak_fraction"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------
// Closed loop with the twin-track plant at 1 kHz

struct LoopStats {
  double rms = 0.0;  // RMS of ‖achieved − u*‖ (M_z over the moment arm) over [0.5, 1.5] s [N]
  double max_steer = 0.0;
};

LoopStats RunLoop(const VehicleParams& p, const AllocationOptions& o, const Eigen::Vector3d& u,
                  double v0) {
  vehicle::Plant plant(p);
  plant.Reset(vehicle::RollingState(p, v0), kMu);
  Allocator a(p, o, plant.step_size());
  LoopStats s;
  int n = 0;
  for (int k = 0; k < 1500; ++k) {
    const AllocationResult& r = a.Allocate(u, FeedbackFrom(plant.output()), kMu);
    EXPECT_EQ(r.status, AllocationStatus::kOk);
    EXPECT_EQ(plant.Step(r.command, kMu), vehicle::PlantStatus::kOk);
    Eigen::Vector3d err = plant.output().resultant - u;
    err[2] *= std::sqrt(a.q()[2] / a.q()[0]);
    if (plant.time() > 0.5) {
      s.rms += err.squaredNorm();
      ++n;
    }
    for (const double d : r.command.steer) s.max_steer = std::max(s.max_steer, std::abs(d));
  }
  s.rms = std::sqrt(s.rms / n);
  return s;
}

TEST(AllocationClosedLoop, RealisesTheDemandOnThePlant) {
  // Constant demand from straight running at 20 m/s: no yaw moment, so the
  // car accelerates sideways and the needed road-wheel angles ramp.
  VehicleParams mf;
  VehicleParams brush = mf;
  brush.tyre.model = vehicle::TyreModel::kBrush;  // the estimator is then exact
  const Eigen::Vector3d u(300, 4000, 0);
  AllocationOptions integral, inverse;
  inverse.steer_law = SteerLaw::kInverseTyre;
  const LoopStats bi = RunLoop(brush, integral, u, kSpeed);
  const LoopStats mi = RunLoop(mf, integral, u, kSpeed);
  const LoopStats bv = RunLoop(brush, inverse, u, kSpeed);
  std::printf(
      "closed loop, |u*| = %.0f N: RMS force error integral law %.0f N (brush plant), "
      "%.0f N (MF plant); inverse-tyre law %.0f N (brush plant)\n",
      u.norm(), bi.rms, mi.rms, bv.rms);
  EXPECT_LT(bi.rms, 0.03 * u.norm());  // the settling transient of the steering loops
  EXPECT_LT(mi.rms, 0.15 * u.norm());  // + brush vs MF shape (MF up to 9% above in F_y)
  EXPECT_LT(bv.rms, 0.30 * u.norm());  // static law: actuator lag on a ramp
  EXPECT_LT(bi.max_steer, 0.2);
  // With the measured tyre force as F̂_y the law is as exact on the MF plant
  // as the estimate is on the brush plant: the model mismatch is gone.
  AllocationOptions measured;
  measured.force_feedback = ForceFeedback::kMeasured;
  const LoopStats mm = RunLoop(mf, measured, u, kSpeed);
  std::printf("closed loop, MF plant, measured force feedback: %.0f N\n", mm.rms);
  EXPECT_LT(mm.rms, 0.5 * mi.rms);
  EXPECT_LT(mm.rms, 0.03 * u.norm());
}

// Steady turn at 20 m/s under a simple outer loop standing in for the MPC:
// u* = [m k_v (v − v_x) + resistances, m (v_x γ_ref − k_vy v_y), I_z k_γ (γ_ref − γ)].
struct TurnStats {
  double yaw_rate_error = 0.0;    // max |γ − γ_ref| over [3, 5] s [rad/s]
  double lateral_velocity = 0.0;  // max |v_y| over [3, 5] s [m/s]
};
TurnStats SteadyTurn(const AllocationOptions& o, double radius, double mu) {
  const VehicleParams p;
  vehicle::Plant plant(p);
  plant.Reset(vehicle::RollingState(p, kSpeed), mu);
  Allocator a(p, o);
  const double yaw_rate = kSpeed / radius, ramp = 1.0;  // γ_ref ramps in over 1 s
  TurnStats s;
  for (int k = 0; k < 5000; ++k) {
    const vehicle::PlantState& x = plant.state();
    const double t = plant.time();
    const double ref = yaw_rate * std::min(1.0, t / ramp);
    const Eigen::Vector3d u(
        p.mass * (kSpeed - x.vx) + plant.output().drag + plant.output().rolling,
        p.mass * (x.vx * ref - 5.0 * x.vy),
        p.yaw_inertia * (8.0 * (ref - x.yaw_rate) + (t < ramp ? yaw_rate / ramp : 0.0)));
    const AllocationResult& r = a.Allocate(u, FeedbackFrom(plant.output()), mu);
    EXPECT_EQ(r.status, AllocationStatus::kOk);
    plant.Step(r.command, mu);
    if (t > 3.0) {
      s.yaw_rate_error = std::max(s.yaw_rate_error, std::abs(x.yaw_rate - yaw_rate));
      s.lateral_velocity = std::max(s.lateral_velocity, std::abs(x.vy));
    }
  }
  return s;
}

TEST(AllocationClosedLoop, HoldsASteadyTurnNearTheFrictionLimit) {
  struct Case {
    double radius, mu;
  };
  for (const Case c : {Case{100.0, 1.0}, Case{42.0, 1.0}, Case{90.0, 0.5}}) {
    const double utilisation = kSpeed * kSpeed / c.radius / (c.mu * vehicle::kGravity);
    for (const SteerLaw law : {SteerLaw::kIntegral, SteerLaw::kInverseTyre}) {
      AllocationOptions o;
      o.steer_law = law;
      const TurnStats s = SteadyTurn(o, c.radius, c.mu);
      std::printf(
          "turn a_y = %.2f mu g, %s law: max |yaw rate error| %.4f rad/s, max |v_y| %.3f m/s\n",
          utilisation, law == SteerLaw::kIntegral ? "integral" : "inverse-tyre", s.yaw_rate_error,
          s.lateral_velocity);
      EXPECT_LT(s.yaw_rate_error, 0.02);
      EXPECT_LT(s.lateral_velocity, 0.3);
    }
  }
}

TEST(AllocationClosedLoop, StartsFromRest) {
  const VehicleParams p;
  vehicle::Plant plant(p);
  plant.Reset(vehicle::RollingState(p, 0.0), kMu);
  for (const SteerLaw law : {SteerLaw::kIntegral, SteerLaw::kInverseTyre}) {
    AllocationOptions o;
    o.steer_law = law;
    Allocator a(p, o);
    plant.Reset(vehicle::RollingState(p, 0.0), kMu);
    const Eigen::Vector3d u(3000, 300, 100);
    double steer_at_walk = 0.0;
    for (int k = 0; k < 3000; ++k) {
      const AllocationResult& r = a.Allocate(u, FeedbackFrom(plant.output()), kMu);
      ASSERT_EQ(r.status, AllocationStatus::kOk);
      ASSERT_EQ(plant.Step(r.command, kMu), vehicle::PlantStatus::kOk);
      if (k == 200) steer_at_walk = std::abs(r.command.steer[kFL]);
    }
    // v_x(3 s) from the net force (3000 N minus rolling resistance and drag).
    const double expected =
        (3000.0 - p.rolling_resistance * p.mass * vehicle::kGravity) * 3.0 / p.mass;
    std::printf(
        "from rest, %s law: v_x(3 s) = %.2f m/s (net-force prediction %.2f), |steer_FL(0.2 s)| = "
        "%.4f rad\n",
        law == SteerLaw::kIntegral ? "integral" : "inverse-tyre", plant.state().vx, expected,
        steer_at_walk);
    EXPECT_NEAR(plant.state().vx, expected, 0.1 * expected);
    EXPECT_LT(steer_at_walk, 0.05);  // no wind-up while slip angles were undefined
  }
}

}  // namespace
}  // namespace fmpc::control
