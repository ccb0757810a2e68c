// UpdateHessianFactored: a Hessian handed over with an upper triangular
// factor F (F Fᵀ = H on the leading block, zero slack block) and J = F⁻ᵀ
// must give the optimum the dense factorisation gives (checked by the full
// KKT test of §2 and against the dense path), use no heap, and fall back to
// the dense factorisation when F has a numerically zero pivot.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <string>

#include "fmpc/qp/qp_solver.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// min ½xᵀHx + gᵀx over k free variables and s L1 slacks (zero Hessian, cost
// ρ) with soft rows |a_iᵀx_u| ≤ 1 + ξ and ξ ≥ 0: the MPC's structure.
struct SoftQp {
  int k, s, m;
  Eigen::MatrixXd h, a, f, j;
  Eigen::VectorXd g, l, u;

  SoftQp(int k_in, int s_in, int rows) : k(k_in), s(s_in), m(2 * rows + s_in) {
    const int n = k + s;
    const Eigen::MatrixXd r = Eigen::MatrixXd::Random(k, k);
    h.setZero(n, n);
    h.topLeftCorner(k, k) = r * r.transpose() + 0.1 * Eigen::MatrixXd::Identity(k, k);
    // F: the Cholesky factor of the reversed matrix, reversed (upper).
    const Eigen::MatrixXd reversed = h.topLeftCorner(k, k).reverse();
    const Eigen::MatrixXd lower = reversed.llt().matrixL();
    f = lower.reverse();
    j = f.transpose().triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(k, k));
    g.setZero(n);
    g.head(k) = 10.0 * Eigen::VectorXd::Random(k);  // far outside the soft box
    g.tail(s).setConstant(1e3);
    a.setZero(m, n);
    l.setConstant(m, -kInf);
    u.setConstant(m, kInf);
    for (int i = 0; i < rows; ++i) {
      const Eigen::RowVectorXd row = Eigen::RowVectorXd::Random(k);
      a.block(2 * i, 0, 1, k) = row;
      a.block(2 * i + 1, 0, 1, k) = row;
      a(2 * i, k + i % s) = -1.0;     // a x − ξ ≤ 1
      a(2 * i + 1, k + i % s) = 1.0;  // a x + ξ ≥ −1
      u(2 * i) = 1.0;
      l(2 * i + 1) = -1.0;
    }
    for (int i = 0; i < s; ++i) {
      a(2 * rows + i, k + i) = 1.0;  // ξ ≥ 0
      l(2 * rows + i) = 0.0;
    }
  }
};

QpSettings Checked(QpSolverKind kind = QpSolverKind::kActiveSet) {
  QpSettings settings;
  settings.solver = kind;
  settings.full_kkt_check = true;
  return settings;
}

// Both active-set methods work on the factor (GI on J, the dual method on
// M = A F⁻ᵀ by triangular solves with the upper F).
class FactoredHessianSolver : public ::testing::TestWithParam<QpSolverKind> {};

TEST_P(FactoredHessianSolver, GivesTheDenseOptimum) {
  std::srand(3);
  const SoftQp p(24, 2, 30);
  QpSolver dense(p.k + p.s, p.m, Checked(GetParam()));
  QpSolver factored(p.k + p.s, p.m, Checked(GetParam()));
  dense.SetHessian(p.h);
  ASSERT_TRUE(factored.UpdateHessianFactored(p.h, p.f, p.j));
  dense.SetConstraints(p.a);
  factored.SetConstraints(p.a);
  for (int pass = 0; pass < 3; ++pass) {  // cold, then warm from the same active set
    const QpSummary sd = dense.Solve(p.g, p.l, p.u);
    const QpSummary sf = factored.Solve(p.g, p.l, p.u);
    ASSERT_EQ(sd.status, QpStatus::kSolved);
    ASSERT_EQ(sf.status, QpStatus::kSolved);
    EXPECT_GT(sf.active_constraints, 0);
    EXPECT_LT((factored.x() - dense.x()).cwiseAbs().maxCoeff(),
              1e-9 * (1.0 + dense.x().cwiseAbs().maxCoeff()));
    EXPECT_NEAR(sf.objective, sd.objective, 1e-9 * std::abs(sd.objective));
    // A new factored H each solve (the LTV MPC): no heap, same optimum.
    fmpc::testing::HeapCounter counter;
    ASSERT_TRUE(factored.UpdateHessianFactored(p.h, p.f, p.j));
    EXPECT_EQ(counter.count(), 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Qp, FactoredHessianSolver,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kDualActiveSet),
                         [](const ::testing::TestParamInfo<QpSolverKind>& param) {
                           return std::string(param.param == QpSolverKind::kActiveSet
                                                  ? "active_set"
                                                  : "dual_active_set");
                         });

TEST(FactoredHessian, ZeroPivotFallsBackToTheDenseFactor) {
  std::srand(5);
  SoftQp p(6, 1, 4);
  // Rank-deficient leading block: F with a zero pivot (H = F Fᵀ still).
  p.f.row(5).setZero();
  p.f.col(5).setZero();
  p.h.topLeftCorner(6, 6) = p.f * p.f.transpose();
  p.j.setZero();  // not usable: must not be taken
  QpSolver dense(7, p.m, Checked());
  QpSolver factored(7, p.m, Checked());
  dense.SetHessian(p.h);
  ASSERT_TRUE(factored.UpdateHessianFactored(p.h, p.f, p.j));
  dense.SetConstraints(p.a);
  factored.SetConstraints(p.a);
  const QpSummary sd = dense.Solve(p.g, p.l, p.u);
  const QpSummary sf = factored.Solve(p.g, p.l, p.u);
  EXPECT_EQ(sf.status, sd.status);
  EXPECT_EQ(factored.x(), dense.x());  // the same dense factorisation: bit for bit
}

TEST(FactoredHessian, NonFiniteDataLeavesTheSolverUnchanged) {
  std::srand(7);
  SoftQp p(4, 1, 2);
  QpSolver qp(5, p.m, Checked());
  ASSERT_TRUE(qp.UpdateHessianFactored(p.h, p.f, p.j));
  qp.SetConstraints(p.a);
  const QpSummary before = qp.Solve(p.g, p.l, p.u);
  const Eigen::VectorXd x = qp.x();
  p.f(0, 1) = std::nan("");
  EXPECT_FALSE(qp.UpdateHessianFactored(p.h, p.f, p.j));
  const QpSummary after = qp.Solve(p.g, p.l, p.u);
  EXPECT_EQ(after.status, before.status);
  EXPECT_LT((qp.x() - x).norm(), 1e-12 * (1.0 + x.norm()));
}

}  // namespace
}  // namespace fmpc::qp
