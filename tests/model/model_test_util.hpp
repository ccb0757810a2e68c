// Shared fixtures for the model tests: an analytic reference (no geometry
// layer), random points, and tolerance helpers.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "fmpc/model/sideslip.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::model::testing {

/// DESIGN §8 default car, sideslip amendment as requested.
inline ModelParams TestParams(bool sideslip = true) {
  ModelParams p;
  p.mass = 1412.0;
  p.yaw_inertia = 1536.7;
  p.lf = 1.06;
  p.lr = 1.85;
  p.cornering_stiffness = 55000.0;
  p.sideslip_amendment = sideslip;
  return p;
}

/// κ(s) = κ0 + κ1 sin(s/λκ), v_r(s) = v0 + v1 sin(s/λv), ψ_p(s) = ∫0^s κ,
/// all derivatives exact. The path point (x, y) is not integrated (left 0).
struct AnalyticReference {
  double kappa0 = 0.02;
  double kappa1 = 0.015;
  double lambda_kappa = 25.0;
  double v0 = 15.0;
  double v1 = 3.0;
  double lambda_v = 40.0;

  ReferencePoint At(double s, const ModelParams& params) const {
    ReferencePoint r;
    const double a = s / lambda_kappa;
    const double b = s / lambda_v;
    r.s = s;
    r.psi_p = kappa0 * s + kappa1 * lambda_kappa * (1.0 - std::cos(a));
    r.kappa = kappa0 + kappa1 * std::sin(a);
    r.dkappa = kappa1 / lambda_kappa * std::cos(a);
    r.ddkappa = -kappa1 / (lambda_kappa * lambda_kappa) * std::sin(a);
    r.v = v0 + v1 * std::sin(b);
    r.dv = v1 / lambda_v * std::cos(b);
    r.ddv = -v1 / (lambda_v * lambda_v) * std::sin(b);
    return WithSideslip(r, params);
  }
};

inline double Uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// A reference point with |κ| ≤ 0.05 1/m, v_r in [5, 35] m/s and random
/// derivatives; sideslip filled from `params`.
inline ReferencePoint RandomReference(std::mt19937& rng, const ModelParams& params) {
  ReferencePoint r;
  r.s = Uniform(rng, 0.0, 500.0);
  r.psi_p = Uniform(rng, -3.0, 3.0);
  r.kappa = Uniform(rng, -0.05, 0.05);
  r.dkappa = Uniform(rng, -0.01, 0.01);
  r.ddkappa = Uniform(rng, -0.002, 0.002);
  r.v = Uniform(rng, 5.0, 35.0);
  r.dv = Uniform(rng, -0.3, 0.3);
  r.ddv = Uniform(rng, -0.02, 0.02);
  return WithSideslip(r, params);
}

inline State RandomState(std::mt19937& rng) {
  State x;
  x << Uniform(rng, -1.0, 1.0), Uniform(rng, -0.3, 0.3), Uniform(rng, -3.0, 3.0),
      Uniform(rng, -1.0, 1.0), Uniform(rng, -0.5, 0.5);
  return x;
}

inline Input RandomInput(std::mt19937& rng) {
  return Input(Uniform(rng, -5000.0, 5000.0), Uniform(rng, -8000.0, 8000.0),
               Uniform(rng, -3000.0, 3000.0));
}

inline FlatInput RandomFlatInput(std::mt19937& rng) {
  return FlatInput(Uniform(rng, -3.0, 3.0), Uniform(rng, -1.0, 1.0), Uniform(rng, -3.0, 3.0));
}

/// max |a − b| ≤ tol · max(1, max |b|): relative to the vector's magnitude.
template <class A, class B>
::testing::AssertionResult NearRelative(const A& a, const B& b, double tol) {
  const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
  const double err = (a - b).cwiseAbs().maxCoeff();
  if (err <= tol * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max error " << err << " > " << tol << " * " << scale
                                       << "\n a = " << a.transpose() << "\n b = " << b.transpose();
}

/// Element-wise |a − b| ≤ tol · (|b_ij| + floor · max|b|): relative per entry,
/// with a small floor for entries that are (near) zero.
template <class A, class B>
::testing::AssertionResult NearElementwise(const A& a, const B& b, double tol,
                                           double floor = 1e-3) {
  const double scale = std::max(1e-12, b.cwiseAbs().maxCoeff());
  for (Eigen::Index i = 0; i < b.rows(); ++i) {
    for (Eigen::Index j = 0; j < b.cols(); ++j) {
      const double err = std::abs(a(i, j) - b(i, j));
      if (err > tol * (std::abs(b(i, j)) + floor * scale)) {
        return ::testing::AssertionFailure()
               << "entry (" << i << "," << j << "): " << a(i, j) << " vs " << b(i, j) << "\n a =\n"
               << a << "\n b =\n"
               << b;
      }
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace fmpc::model::testing
