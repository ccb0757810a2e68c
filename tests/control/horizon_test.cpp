// The condensed QP must equal the MPC problem it condenses: predictions
// against direct simulation, the cost against its direct evaluation, the
// constraint rows against the constraint definitions.
#include "fmpc/control/horizon.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <utility>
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
  Horizon h(p.options, p.tracked, HorizonLayout{.families = 2});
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
  Horizon h(p.options, p.tracked, HorizonLayout{.families = 2});
  Build(p, h);
  h.ClearConstraints();
  const RowVector5d a0 = RowVector5d::Random(), a1 = RowVector5d::Random();
  for (int i = 1; i <= 8; ++i) {
    h.SetConstraint(0, i, a0, 0.3, -1.5, 1.5);
    if (i % 2 == 0) h.SetConstraint(1, i, a1, -0.2, -0.7, 0.7);
  }
  h.FinishConstraints();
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

TEST(Horizon, RateAndInputRowsMatchTheirDefinition) {
  // Layout: 1 family, 4 rate rows (one slack), 3 hard input rows; C z for a
  // random z against the rows' definitions, term by term.
  std::srand(11);
  const Problem p(6, 3);
  Horizon h(p.options, p.tracked, HorizonLayout{.families = 1, .rate_rows = 4, .input_rows = 3});
  Build(p, h);
  ASSERT_EQ(h.slacks(), 2);
  ASSERT_EQ(h.num_variables(), 9 + 2);
  ASSERT_EQ(h.num_rows(), 2 * 6 + 1 + 2 * 4 + 1 + 3);
  h.ClearConstraints();
  const Eigen::RowVector3d w0(0.5, -1.0, 2.0), w1(1.5, 0.25, -0.5), wp(-0.3, 0.7, 1.1);
  h.SetConstraint(0, 2, RowVector5d::Random(), 0.1, -0.4, 0.9);  // asymmetric
  h.SetRateRow(0, 0, w0, wp, -1.0, 2.0);                         // block 0: no previous block
  h.SetRateRow(3, 2, w1, wp, -0.5, 0.25);
  h.SetInputRow(1, 1, w1, -3.0, 4.0);
  h.FinishConstraints();
  const Eigen::VectorXd z = Eigen::VectorXd::Random(h.num_variables());
  const Eigen::VectorXd cz = h.C() * z;
  const double xi_rate = z(10);
  const int rate0 = 2 * 6 + 1;
  EXPECT_NEAR(cz(rate0), w0.dot(z.segment<3>(0)) - xi_rate, 1e-14);
  EXPECT_NEAR(cz(rate0 + 1), w0.dot(z.segment<3>(0)) + xi_rate, 1e-14);
  EXPECT_EQ(h.u()(rate0), 2.0);
  EXPECT_EQ(h.l()(rate0 + 1), -1.0);
  const double d3 = w1.dot(z.segment<3>(6)) - wp.dot(z.segment<3>(3));
  EXPECT_NEAR(cz(rate0 + 6), d3 - xi_rate, 1e-14);
  EXPECT_NEAR(cz(rate0 + 7), d3 + xi_rate, 1e-14);
  EXPECT_EQ(h.u()(rate0 + 6), 0.25);
  EXPECT_EQ(h.l()(rate0 + 7), -0.5);
  // Unset rate pairs are inactive; the rate slack has its ξ ≥ 0 row.
  EXPECT_EQ(h.u()(rate0 + 2), std::numeric_limits<double>::infinity());
  EXPECT_EQ(cz(rate0 + 8), xi_rate);
  EXPECT_EQ(h.l()(rate0 + 8), 0.0);
  const int input0 = rate0 + 9;
  EXPECT_NEAR(cz(input0 + 1), w1.dot(z.segment<3>(3)), 1e-14);
  EXPECT_EQ(h.l()(input0 + 1), -3.0);
  EXPECT_EQ(h.u()(input0 + 1), 4.0);
  EXPECT_EQ(h.l()(input0), -std::numeric_limits<double>::infinity());
  // Clearing makes every row inactive again.
  h.ClearConstraints();
  EXPECT_EQ(h.u()(rate0 + 6), std::numeric_limits<double>::infinity());
  EXPECT_EQ(h.u()(input0 + 1), std::numeric_limits<double>::infinity());
}

TEST(Horizon, InputOffsetShiftsEveryAppliedInput) {
  // x_{i+1} = A x_i + B (U_b(i) + d): the free response with offset d equals
  // the prediction of U + (1 ⊗ d) without it.
  std::srand(13);
  const Problem p(7, 3);
  Horizon h(p.options, p.tracked, HorizonLayout{.families = 2});
  Build(p, h);
  const Eigen::Vector3d d(0.3, -0.2, 0.5);
  const Eigen::VectorXd z = Eigen::VectorXd::Random(h.num_variables());
  Eigen::Matrix<double, 5, Eigen::Dynamic> with(5, 7), shifted(5, 7);
  h.BuildGradient(p.x0, Eigen::Matrix3Xd::Zero(3, 7), p.q, p.r, p.rho, d);
  h.Predict(z, with);
  Eigen::VectorXd zs = z;
  for (int j = 0; j < 3; ++j) zs.segment<3>(3 * j) += d;
  h.BuildGradient(p.x0, Eigen::Matrix3Xd::Zero(3, 7), p.q, p.r, p.rho);
  h.Predict(zs, shifted);
  EXPECT_LT((with - shifted).norm(), 1e-12 * (1.0 + shifted.norm()));
}

TEST(Horizon, LaggedPredictionEqualsTheAugmentedRecursion) {
  // x_{i+1} = A_i x_i + B_i U_b(i) + B1_i a_i + d_i + (B_i + B1_i) δ,
  // a_{i+1} = α a_i + (1 − α) U_b(i): the condensed prediction from x_0, a_0
  // and the offset δ against the recursion, step by step.
  std::srand(17);
  for (const int hc : {1, 3, 8}) {
    const Problem p(8, hc);
    Horizon h(p.options, p.tracked, HorizonLayout{.families = 2});
    const Eigen::Vector3d alpha(0.3, 0.7, 0.05);
    h.SetLag(alpha);
    std::vector<Matrix53d> b1;
    for (int i = 0; i < 8; ++i) {
      b1.push_back(Matrix53d::Random());
      h.SetStepModel(i, p.a[i], p.b[i], p.d[i], b1.back());
    }
    h.Condense();
    const Eigen::Vector3d a0(0.4, -1.2, 0.8), offset(0.1, 0.2, -0.3);
    h.BuildGradient(p.x0, p.u_ref, p.q, p.r, p.rho, offset, a0);
    const Eigen::VectorXd z = Eigen::VectorXd::Random(h.num_variables());
    Eigen::Matrix<double, 5, Eigen::Dynamic> states(5, 8);
    h.Predict(z, states);
    Vector5d x = p.x0;
    Eigen::Vector3d a = a0;
    for (int i = 0; i < 8; ++i) {
      const Eigen::Vector3d u = p.Input(z, i);
      x = p.a[i] * x + p.b[i] * u + b1[i] * a + p.d[i] + (p.b[i] + b1[i]) * offset;
      a = alpha.cwiseProduct(a) + (Eigen::Vector3d::Ones() - alpha).cwiseProduct(u);
      EXPECT_LT((states.col(i) - x).norm(), 1e-11 * (1.0 + x.norm())) << "hc " << hc << " i " << i;
    }
  }
}

// Incremental constraint rows: over passes that set different rows, C equals
// the C of a fresh horizon given only that pass's rows, and every row that
// differs from the previous pass's C is listed in ChangedRows.
TEST(Horizon, ChangedRowsCoverEveryChangeOfC) {
  std::srand(11);
  const Problem p(6, 3);
  const HorizonLayout layout{.families = 1, .rate_rows = 3, .input_rows = 2};  // 2 slacks
  Horizon h(p.options, p.tracked, layout);
  Build(p, h);
  const RowVector5d a0 = RowVector5d::Random(), a1 = RowVector5d::Random();
  const Eigen::RowVector3d w = Eigen::RowVector3d::Random(), wp = Eigen::RowVector3d::Random();
  auto set_pass = [&](Horizon& target, int pass) {
    target.ClearConstraints();
    for (int i = 1; i <= 6; ++i) {
      // Some steps unset, some with a new a, the rest with the same a as before.
      if ((i + pass) % 3 != 0)
        target.SetConstraint(0, i, i % 2 == 0 && pass % 2 == 0 ? a1 : a0, 0.1 * i, -1.0, 1.0);
    }
    target.SetRateRow(pass % 3, pass % 3, w, wp, -1.0, 1.0);
    target.SetInputRow(pass % 2, (pass + 1) % 3, w, -1.0, 1.0);
    target.FinishConstraints();
  };
  set_pass(h, 0);
  EXPECT_TRUE(h.AllRowsChanged());  // a new Γ: every row goes to the QP
  h.AcknowledgeRows(true);
  Eigen::MatrixXd previous = h.C();
  for (int pass = 1; pass < 6; ++pass) {
    set_pass(h, pass);
    Horizon fresh(p.options, p.tracked, layout);
    Build(p, fresh);
    set_pass(fresh, pass);
    EXPECT_EQ(h.C(), fresh.C()) << "pass " << pass;
    EXPECT_EQ(h.l(), fresh.l());
    EXPECT_EQ(h.u(), fresh.u());
    ASSERT_FALSE(h.AllRowsChanged());
    std::vector<bool> listed(static_cast<std::size_t>(h.num_rows()), false);
    for (int row : h.ChangedRows()) {
      EXPECT_FALSE(listed[static_cast<std::size_t>(row)]) << "row " << row << " listed twice";
      listed[static_cast<std::size_t>(row)] = true;
    }
    int changed = 0;
    for (int row = 0; row < h.num_rows(); ++row) {
      if (h.C().row(row) == previous.row(row)) continue;
      ++changed;
      EXPECT_TRUE(listed[static_cast<std::size_t>(row)]) << "pass " << pass << " row " << row;
    }
    // A consumer holding the previous rows needs only the RowHead of a
    // changed row, shorter than the 9 inputs for some (the steps 1, 2 of H_c = 3).
    bool short_head = false;
    for (int row : h.ChangedRows()) {
      Eigen::VectorXd sent = previous.row(row).transpose();
      const auto head = h.RowHead(row);
      sent.head(head.size()) = head;
      EXPECT_EQ(sent, h.C().row(row).transpose()) << "pass " << pass << " row " << row;
      short_head = short_head || head.size() < 9;
    }
    EXPECT_TRUE(short_head) << "pass " << pass;
    EXPECT_GT(changed, 0);
    EXPECT_LT(static_cast<int>(h.ChangedRows().size()), h.num_rows());  // not everything
    h.AcknowledgeRows(true);
    previous = h.C();
  }
  Build(p, h);  // a new model (Condense): every row again
  EXPECT_TRUE(h.AllRowsChanged());
}

// Predict runs over Γ's non-zero rows only (panel by panel once H_c >= 43):
// it must equal the dense product Γ U + free response bit for bit, and the
// condensed QP must still be the MPC problem, at sizes on both sides.
TEST(Horizon, CausalProductsEqualTheDenseOnes) {
  for (const auto& [hp, hc] : {std::pair{50, 50}, std::pair{60, 45}, std::pair{12, 5}}) {
    std::srand(hp + hc);
    const Problem p(hp, hc);
    Horizon h(p.options, p.tracked, HorizonLayout{.families = 2});
    Build(p, h);
    const Eigen::VectorXd z = Eigen::VectorXd::Random(h.num_variables());
    Eigen::Matrix<double, 5, Eigen::Dynamic> states(5, hp);
    fmpc::testing::HeapCounter counter;
    h.BuildGradient(p.x0, p.u_ref, p.q, p.r, p.rho);
    h.Predict(z, states);
    EXPECT_EQ(counter.count(), 0u);
    const Eigen::VectorXd dense = h.Gamma() * z.head(3 * hc) + h.FreeResponse();
    EXPECT_EQ(Eigen::Map<const Eigen::VectorXd>(states.data(), 5 * hp), dense) << hp << "/" << hc;
    // The gradient: J(z) − J(0) = ½ zᵀHz + gᵀz.
    const double quad = 0.5 * z.dot(h.H() * z) + h.g().dot(z);
    EXPECT_NEAR(p.Cost(z) - p.Cost(Eigen::VectorXd::Zero(h.num_variables())), quad,
                1e-9 * (1 + std::abs(quad)));
  }
}

// RowsFinite reports a non-finite C row, NaN or overflowing, until the next
// ClearConstraints.
TEST(Horizon, RowsFiniteReportsANonFiniteRow) {
  std::srand(5);
  const Problem p(6, 6);
  Horizon h(p.options, p.tracked, HorizonLayout{.families = 2, .input_rows = 1});
  Build(p, h);
  const double big = std::numeric_limits<double>::max();
  const RowVector5d ok = RowVector5d::Random();
  const std::vector<RowVector5d> bad = {RowVector5d::Constant(std::nan("")),
                                        RowVector5d::Constant(big)};  // a·Γ overflows
  for (const RowVector5d& a : bad) {
    h.ClearConstraints();
    h.SetConstraint(0, 3, ok, 0.0, -1.0, 1.0);
    EXPECT_TRUE(h.RowsFinite());
    h.SetConstraint(1, 4, a, 0.0, -1.0, 1.0);
    h.FinishConstraints();
    EXPECT_FALSE(h.RowsFinite());
    EXPECT_FALSE(h.C().allFinite());
    h.AcknowledgeRows(false);
  }
  h.ClearConstraints();
  h.SetConstraint(1, 4, RowVector5d::Constant(1e300), 0.0, -1.0, 1.0);  // large, finite
  h.FinishConstraints();
  EXPECT_EQ(h.RowsFinite(), h.C().allFinite());
  h.SetInputRow(0, 2, Eigen::RowVector3d::Constant(std::nan("")), -1.0, 1.0);
  EXPECT_FALSE(h.RowsFinite());
}

// The stage-wise (Riccati) factor against the dense condensing (itself
// checked against the direct cost above): BuildHessianFactored's H equals
// BuildHessian's, F Fᵀ = H, F upper and J lower triangular, Jᵀ H J = I.
TEST(Horizon, StageWiseFactorReproducesTheCondensedHessian) {
  for (const int n : {1, 2, 7, 30}) {
    std::srand(7 * n);
    const Problem p(n, n);
    Horizon dense(p.options, p.tracked, HorizonLayout{.families = 2});
    Horizon staged(p.options, p.tracked, HorizonLayout{.families = 2});
    Build(p, dense);
    for (int i = 0; i < n; ++i) staged.SetStepModel(i, p.a[i], p.b[i], p.d[i]);
    staged.Condense();
    ASSERT_TRUE(staged.StageWise());
    staged.BuildHessianFactored(p.q, p.r);
    const int nu = 3 * n;
    const Eigen::MatrixXd h = dense.H().topLeftCorner(nu, nu);
    const double scale = h.norm();
    EXPECT_LT((staged.H() - dense.H()).norm(), 1e-12 * scale) << n;
    EXPECT_EQ(staged.H(), staged.H().transpose());
    const Eigen::MatrixXd& f = staged.Factor();
    const Eigen::MatrixXd& j = staged.InverseFactor();
    EXPECT_LT((f * f.transpose() - h).norm(), 1e-12 * scale) << n;
    EXPECT_EQ(Eigen::MatrixXd(f.triangularView<Eigen::StrictlyLower>()).norm(), 0.0);
    EXPECT_EQ(Eigen::MatrixXd(j.triangularView<Eigen::StrictlyUpper>()).norm(), 0.0);
    const Eigen::MatrixXd jhj = j.transpose() * h * j;
    EXPECT_LT((jhj - Eigen::MatrixXd::Identity(nu, nu)).cwiseAbs().maxCoeff(), 1e-10) << n;
    // F is the reversed-order Cholesky factor: unique, so equal to the dense
    // one of the reversed matrix (E H E = L Lᵀ gives F = E L E).
    const Eigen::MatrixXd reversed = h.reverse();
    const Eigen::MatrixXd l = reversed.llt().matrixL();
    EXPECT_LT((Eigen::MatrixXd(l.reverse()) - f).norm(), 1e-10 * f.norm()) << n;
    fmpc::testing::HeapCounter counter;
    staged.Condense();
    staged.BuildHessianFactored(p.q, p.r);
    EXPECT_EQ(counter.count(), 0u);
  }
}

TEST(Horizon, StageWiseAppliesOnlyWithoutBlockingAndLag) {
  const Problem p(6, 3);
  Horizon blocked(p.options, p.tracked, HorizonLayout{});
  EXPECT_FALSE(blocked.StageWise());
  const Problem q(6, 6);
  Horizon lagged(q.options, q.tracked, HorizonLayout{});
  EXPECT_TRUE(lagged.StageWise());
  lagged.SetLag(Eigen::Vector3d::Constant(0.5));
  EXPECT_FALSE(lagged.StageWise());
}

TEST(Horizon, StepsUseNoHeap) {
  std::srand(9);
  const Problem p(10, 2);
  Horizon h(p.options, p.tracked, HorizonLayout{.families = 2});
  Build(p, h);
  fmpc::testing::HeapCounter counter;
  Build(p, h);
  h.ClearConstraints();
  h.SetConstraint(1, 4, RowVector5d::Ones(), 0.0, -1.0, 1.0);
  h.FinishConstraints();
  h.AcknowledgeRows(true);
  for (int pass = 0; pass < 2; ++pass) {  // incremental passes: the changed-row list
    h.ClearConstraints();
    h.SetConstraint(0, 3, RowVector5d::Ones(), 0.0, -1.0, 1.0);
    h.SetConstraint(1, 4, RowVector5d::Constant(pass), 0.0, -1.0, 1.0);
    h.FinishConstraints();
    h.AcknowledgeRows(true);
  }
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
