// The disturbance estimator's design against the Riccati equation it
// solves and a scalar closed form.
#include "fmpc/control/estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "fmpc/control/mpc.hpp"

namespace fmpc::control {
namespace {

using Matrix53d = Eigen::Matrix<double, 5, 3>;
using Matrix5d = Eigen::Matrix<double, 5, 5>;

TEST(DisturbanceGain, SolvesTheRiccatiEquationAndIsStable) {
  const Matrix53d b = FmpcController::BrunovskyModel(0.05).B;
  const Eigen::Matrix3d w = Eigen::Vector3d(0.2, 0.05, 0.3).asDiagonal();
  const Matrix5d v = 2e-4 * Matrix5d::Identity();
  const DisturbanceGain g = DesignDisturbanceGain(b, w, v);
  const Eigen::Matrix3d& p = g.covariance;
  // P = P − P Bᵀ (B P Bᵀ + V)⁻¹ B P + W.
  const Matrix5d s = b * p * b.transpose() + v;
  const Eigen::Matrix3d residual =
      -p * b.transpose() * s.inverse() * b * p + w;  // P − (that) − P = 0 ⇔ this = 0
  EXPECT_LT(residual.norm(), 1e-10 * p.norm());
  EXPECT_LT((g.gain - p * b.transpose() * s.inverse()).norm(), 1e-10 * g.gain.norm());
  // The estimation error d̃⁺ = (I − L B) d̃ decays.
  const Eigen::Vector3cd eig = (Eigen::Matrix3d::Identity() - g.gain * b).eigenvalues();
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(std::abs(eig(k)), 1.0);
    EXPECT_GE(eig(k).real(), 0.0);
  }
}

TEST(DisturbanceGain, ScalarChannelMatchesTheClosedForm) {
  // One channel seen through r = h d + v, d⁺ = d + w: P² h² = q (h² P + r),
  // P = (q + √(q² + 4 q r / h²)) / 2, L = P h / (h² P + r).
  const double h = 0.05, q = 0.01, r = 1e-4;
  Matrix53d b = Matrix53d::Zero();
  b(0, 0) = h;
  b(1, 1) = h;
  b(2, 2) = h;
  Matrix5d v = r * Matrix5d::Identity();
  const DisturbanceGain g = DesignDisturbanceGain(b, q * Eigen::Matrix3d::Identity(), v);
  const double p = 0.5 * (q + std::sqrt(q * q + 4.0 * q * r / (h * h)));
  EXPECT_NEAR(g.covariance(0, 0), p, 1e-12 * p);
  EXPECT_NEAR(g.gain(0, 0), p * h / (h * h * p + r), 1e-10);
  EXPECT_NEAR(g.gain(0, 3), 0.0, 1e-15);
}

}  // namespace
}  // namespace fmpc::control
