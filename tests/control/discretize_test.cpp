#include "fmpc/control/discretize.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "support/heap_counter.hpp"
#include "support/rk4.hpp"

namespace fmpc::control {
namespace {

// Double integrator: the exact ZOH model is A = [[1, T], [0, 1]], B = [T²/2, T].
TEST(Discretize, DoubleIntegratorIsExact) {
  Eigen::Matrix2d a;
  a << 0, 1, 0, 0;
  const Eigen::Vector2d b(0, 1), c(0, 0);
  const double T = 0.05;
  const auto d = Discretize<2, 1>(a, b, c, T);
  EXPECT_NEAR(d.A(0, 1), T, 1e-16);
  EXPECT_NEAR(d.A(0, 0), 1.0, 1e-16);
  EXPECT_NEAR(d.B(0), T * T / 2, 1e-17);
  EXPECT_NEAR(d.B(1), T, 1e-16);
}

// Scalar ẋ = a x + b u + c: A_d = e^{aT}, B_d = b (e^{aT} − 1)/a, with a large
// |a T| so that the scaling and squaring path runs.
TEST(Discretize, ScalarClosedFormWithSquaring) {
  for (double a : {-40.0, -3.0, 0.7, 25.0}) {
    const double T = 0.1, b = 2.0, c = -0.5;
    const auto d = Discretize<1, 1>(Eigen::Matrix<double, 1, 1>(a), Eigen::Matrix<double, 1, 1>(b),
                                    Eigen::Matrix<double, 1, 1>(c), T);
    const double e = std::exp(a * T);
    EXPECT_NEAR(d.A(0, 0), e, 1e-14 * e);
    EXPECT_NEAR(d.B(0, 0), b * (e - 1) / a, 1e-13 * std::abs(b * (e - 1) / a));
    EXPECT_NEAR(d.d(0), c * (e - 1) / a, 1e-13 * std::abs(c * (e - 1) / a));
  }
}

// A random 5-state affine model: the discrete model matches a fine RK4
// integration of the continuous one with the input held.
TEST(Discretize, MatchesFineRk4OfTheContinuousModel) {
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  std::srand(3);
  const Mat5 a = 8.0 * Mat5::Random();
  const Eigen::Matrix<double, 5, 3> b = Eigen::Matrix<double, 5, 3>::Random();
  const Vec5 c = Vec5::Random();
  const Vec5 x0 = Vec5::Random();
  const Eigen::Vector3d u = Eigen::Vector3d::Random();
  const double T = 0.05;
  const auto d = Discretize<5, 3>(a, b, c, T);
  const Vec5 discrete = d.A * x0 + d.B * u + d.d;
  auto f = [&](const Vec5& x) -> Vec5 { return a * x + b * u + c; };
  const Vec5 x = testing::IntegrateRk4(f, Vec5(x0), T, 4000);
  EXPECT_LT((discrete - x).norm(), 1e-11 * (1 + x.norm()));
  // Forward Euler is first order: its error is visible at this step.
  const auto euler = Discretize<5, 3>(a, b, c, T, Discretization::kEuler);
  const Vec5 xe = euler.A * x0 + euler.B * u + euler.d;
  EXPECT_GT((xe - x).norm(), 1e-4);
}

TEST(Discretize, UsesNoHeap) {
  const Eigen::Matrix<double, 5, 5> a = Eigen::Matrix<double, 5, 5>::Random() * 30;
  const Eigen::Matrix<double, 5, 3> b = Eigen::Matrix<double, 5, 3>::Random();
  const Eigen::Matrix<double, 5, 1> c = Eigen::Matrix<double, 5, 1>::Random();
  fmpc::testing::HeapCounter counter;
  const auto d = Discretize<5, 3>(a, b, c, 0.05);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(d.A.allFinite());
}

}  // namespace
}  // namespace fmpc::control
