// The condensed QP must equal the MPC problem it condenses: predictions
// against direct simulation, the cost against its direct evaluation, the
// constraint rows against the constraint definitions.
#include "fmpc/control/horizon.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <vector>

#include "fmpc/common/error.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::control {
namespace {

struct Problem {
  HorizonOptions options;
  std::vector<Matrix5d> a;
  std::vector<Matrix53d> b;
  std::vector<Vector5d> d;
  Vector5d x0 = Vector5d::Random();
  Eigen::Matrix3Xd u_ref;
  Eigen::Vector3d q{2.0, 3.0, 0.5}, r{0.1, 0.2, 0.3};
  Eigen::VectorXd rho = Eigen::VectorXd::Constant(2, 1e3);
  TrackedRows tracked{0, 2, 4};

  explicit Problem(int hp, int hc, InputCostHorizon cost = InputCostHorizon::kPrediction) {
    options.prediction_steps = hp;
    options.control_steps = hc;
    options.input_cost = cost;
    for (int i = 0; i < hp; ++i) {
      a.push_back(Matrix5d::Identity() + 0.1 * Matrix5d::Random());
      b.push_back(Matrix53d::Random());
      d.push_back(0.1 * Vector5d::Random());
    }
    u_ref = Eigen::Matrix3Xd::Random(3, hp);
  }

  // Inputs applied at each step for decision z (input blocking).
  Eigen::Vector3d Input(const Eigen::VectorXd& z, int i) const {
    const int blk = std::min(i, options.control_steps - 1);
    return z.segment<3>(3 * blk);
  }
  std::vector<Vector5d> Simulate(const Eigen::VectorXd& z) const {
    std::vector<Vector5d> x{x0};
    for (int i = 0; i < options.prediction_steps; ++i) {
      x.push_back(a[i] * x.back() + b[i] * Input(z, i) + d[i]);
    }
    return x;
  }
  double Cost(const Eigen::VectorXd& z) const {
    const auto x = Simulate(z);
    const int rows[3] = {tracked.e, tracked.psi, tracked.v};
    double j = 0;
    for (int i = 1; i <= options.prediction_steps; ++i) {
      for (int k = 0; k < 3; ++k) j += 0.5 * q(k) * x[i](rows[k]) * x[i](rows[k]);
    }
    const int weighted = options.input_cost == InputCostHorizon::kPrediction
                             ? options.prediction_steps
                             : options.control_steps;
    for (int i = 0; i < weighted; ++i) {
      const Eigen::Vector3d du = Input(z, i) - u_ref.col(i);
      j += 0.5 * du.dot(r.asDiagonal() * du);
    }
    const int nu = 3 * options.control_steps;
    return j + rho.dot(z.tail(z.size() - nu));
  }
};

void Build(const Problem& p, Horizon& h) {
  for (int i = 0; i < p.options.prediction_steps; ++i) h.SetStepModel(i, p.a[i], p.b[i], p.d[i]);
  h.Condense();
  h.BuildHessian(p.q, p.r);
  h.BuildGradient(p.x0, p.u_ref, p.q, p.r, p.rho);
}

class HorizonTest : public ::testing::TestWithParam<std::tuple<int, int, InputCostHorizon>> {};

TEST_P(HorizonTest, CondensedQpEqualsTheMpcProblem) {
  const auto [hp, hc, cost] = GetParam();
  std::srand(hp * 100 + hc);
  const Problem p(hp, hc, cost);
  Horizon h(p.options, p.tracked, 2);
  Build(p, h);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(h.num_variables());
  const double j0 = p.Cost(zero);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd z = Eigen::VectorXd::Random(h.num_variables());
    // Predictions.
    Eigen::Matrix<double, 5, Eigen::Dynamic> states(5, hp);
    h.Predict(z, states);
    const auto x = p.Simulate(z);
    for (int i = 1; i <= hp; ++i) {
      EXPECT_LT((states.col(i - 1) - x[i]).norm(), 1e-11 * (1 + x[i].norm())) << i;
    }
    // Cost: J(z) − J(0) = ½ zᵀHz + gᵀz.
    const double quad = 0.5 * z.dot(h.H() * z) + h.g().dot(z);
    EXPECT_NEAR(p.Cost(z) - j0, quad, 1e-9 * (1 + std::abs(quad)));
  }
  EXPECT_LT((h.H() - h.H().transpose()).norm(), 1e-12 * h.H().norm());
}

INSTANTIATE_TEST_SUITE_P(Sizes, HorizonTest,
                         ::testing::Values(std::make_tuple(1, 1, InputCostHorizon::kPrediction),
                                           std::make_tuple(10, 1, InputCostHorizon::kPrediction),
                                           std::make_tuple(10, 1, InputCostHorizon::kControl),
                                           std::make_tuple(10, 4, InputCostHorizon::kPrediction),
                                           std::make_tuple(10, 4, InputCostHorizon::kControl),
                                           std::make_tuple(12, 12, InputCostHorizon::kPrediction)));

TEST(Horizon, ConstraintRowsMatchTheirDefinition) {
  std::srand(7);
  const Problem p(8, 3);
  Horizon h(p.options, p.tracked, 2);
  Build(p, h);
  h.ClearConstraints();
  const RowVector5d a0 = RowVector5d::Random(), a1 = RowVector5d::Random();
  for (int i = 1; i <= 8; ++i) {
    h.SetConstraint(0, i, a0, 0.3, 1.5);
    if (i % 2 == 0) h.SetConstraint(1, i, a1, -0.2, 0.7);
  }
  const Eigen::VectorXd z = Eigen::VectorXd::Random(h.num_variables());
  const auto x = p.Simulate(z);
  const Eigen::VectorXd cz = h.C() * z;
  const int nu = 9;
  for (int i = 1; i <= 8; ++i) {
    // Row pair of family 0 at step i: a x_i + b − ξ ≤ lim and a x_i + b + ξ ≥ −lim.
    const int row = 2 * (i - 1);
    const double g = a0.dot(x[i]) + 0.3;
    EXPECT_NEAR(cz(row) - h.u()(row), g - z(nu) - 1.5, 1e-10);
    EXPECT_NEAR(cz(row + 1) - h.l()(row + 1), g + z(nu) + 1.5, 1e-10);
    const int row1 = 2 * (8 + i - 1);
    if (i % 2 == 1) {
      EXPECT_EQ(h.u()(row1), std::numeric_limits<double>::infinity());
      EXPECT_EQ(h.l()(row1 + 1), -std::numeric_limits<double>::infinity());
    }
  }
  EXPECT_EQ(h.l()(h.num_rows() - 1), 0.0);  // slack ≥ 0
  EXPECT_EQ(cz(h.num_rows() - 1), z(nu + 1));
}

TEST(Horizon, StepsUseNoHeap) {
  std::srand(9);
  const Problem p(10, 2);
  Horizon h(p.options, p.tracked, 2);
  Build(p, h);
  fmpc::testing::HeapCounter counter;
  Build(p, h);
  h.ClearConstraints();
  h.SetConstraint(1, 4, RowVector5d::Ones(), 0.0, 1.0);
  EXPECT_EQ(counter.count(), 0u);
}

TEST(Horizon, RejectsControlHorizonLongerThanPrediction) {
  HorizonOptions o;
  o.prediction_steps = 3;
  o.control_steps = 4;
  EXPECT_THROW(o.Validate(), InputError);
}

}  // namespace
}  // namespace fmpc::control
