// The dual active-set method keeps L⁻¹a_i per row and J = L⁻ᵀ per factor
// between solves (docs/qp.md §3.1). After a row, all of A, or H changes, a
// warm solve whose carried working set holds the changed rows must read none
// of the stale columns: it gives the solution of a fresh solver object on the
// changed data, and that solution meets the KKT conditions (checked
// independently). The GI method runs the same sequence.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "qp_test_util.hpp"

namespace fmpc::qp::testing {
namespace {

class CachedColumns : public ::testing::TestWithParam<QpSolverKind> {};

// qp's last solution equals a fresh solver object's on p (within 1e-9) and
// meets p's KKT conditions; fresh_x: the fresh solution.
void ExpectFreshSolverAgrees(const QpSolver& qp, const QpProblem& p, Eigen::VectorXd& fresh_x) {
  QpSolver fresh(p.n(), p.m(), qp.settings());
  fresh.SetHessian(p.H);
  fresh.SetConstraints(p.A);
  ASSERT_EQ(fresh.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  fresh_x = fresh.x();
  EXPECT_LE((qp.x() - fresh_x).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_TRUE(CheckKkt(p.H, p.g, p.A, p.l, p.u, qp.x(), qp.y(), qp.settings()).Ok());
}

// Warm solve of `qp` from `guess` on p, against a fresh solver on p.
void ExpectFreshSolution(QpSolver& qp, const QpProblem& p, const std::vector<std::int8_t>& guess,
                         const char* what) {
  SCOPED_TRACE(what);
  qp.WarmStart(guess);
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  Eigen::VectorXd fresh_x;
  ExpectFreshSolverAgrees(qp, p, fresh_x);
  // the cached columns and J of the changed data, reused by a second solve
  qp.WarmStart(guess);
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  EXPECT_LE((qp.x() - fresh_x).lpNorm<Eigen::Infinity>(), 1e-9);
}

// The active set of the last solve of qp, and its first active row.
std::vector<std::int8_t> ActiveSet(const QpSolver& qp, int& first_active) {
  const auto a = qp.active_set();
  first_active = -1;
  for (int i = 0; i < static_cast<int>(a.size()) && first_active < 0; ++i) {
    if (a[i] != 0) first_active = i;
  }
  return {a.begin(), a.end()};
}

TEST_P(CachedColumns, ChangedRowsAndHessianMatchAFreshSolver) {
  QpProblem p = LoadMpcBenchmark("LIPMWALK3");
  QpSolver qp(p.n(), p.m(), SettingsFor(GetParam()));
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  for (int k = 0; k < 3; ++k) ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  int row = -1;
  std::vector<std::int8_t> guess = ActiveSet(qp, row);
  ASSERT_GE(row, 0);
  const Eigen::VectorXd before = qp.x();

  p.A.row(row) *= 1.5;  // tilts the active row: its cached column is stale
  qp.SetConstraintRow(row, p.A.row(row));
  ExpectFreshSolution(qp, p, guess, "SetConstraintRow");
  EXPECT_GT((qp.x() - before).lpNorm<Eigen::Infinity>(), 1e-6);  // the change mattered

  guess = ActiveSet(qp, row);
  p.A.row(row) *= 0.8;
  ASSERT_TRUE(qp.UpdateConstraintRow(row, p.A.row(row).transpose()));
  ExpectFreshSolution(qp, p, guess, "UpdateConstraintRow");

  guess = ActiveSet(qp, row);
  p.A *= 0.5;  // every row changes
  ASSERT_TRUE(qp.UpdateConstraints(p.A));
  ExpectFreshSolution(qp, p, guess, "UpdateConstraints");

  guess = ActiveSet(qp, row);
  p.H *= 2.0;  // a new factor: every column and J are stale
  qp.SetHessian(p.H);
  ExpectFreshSolution(qp, p, guess, "SetHessian");

  // An upper factor F (F Fᵀ = H) given from outside: F = P L P for the
  // Cholesky factor L of P H P (P reverses the order), J = F⁻ᵀ.
  guess = ActiveSet(qp, row);
  p.H *= 1.5;
  const Eigen::Index n = p.n();
  const Eigen::MatrixXd rev = Eigen::MatrixXd::Identity(n, n).rowwise().reverse();
  const Eigen::MatrixXd l = (rev * p.H * rev).llt().matrixL();
  const Eigen::MatrixXd f = rev * l * rev;
  const Eigen::MatrixXd j =
      f.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(n, n)).transpose();
  ASSERT_LE((f * f.transpose() - p.H).norm(), 1e-12 * p.H.norm());
  ASSERT_TRUE(qp.UpdateHessianFactored(p.H, f, j));
  ExpectFreshSolution(qp, p, guess, "UpdateHessianFactored");
}

// Rows that change between a simple bound and a general row at the end of
// the general block: A·x computes the trailing bounds [general_end, m) by
// their one entry (ProblemData::Multiply), so general_end must follow every
// change (shrink when the last general row becomes a bound, over the bound
// rows before it; grow when a trailing bound becomes general). After each
// change the warm solve, from the previous active set, must equal a fresh
// solver's and pass the KKT check; a general_end short of the last general
// row reads x(−1) (ASan) or gives that row a wrong a_iᵀx.
TEST_P(CachedColumns, RowsChangingBetweenBoundAndGeneralMatchAFreshSolver) {
  const int n = 6, rows = 3, m = rows + n;
  QpProblem p;
  Eigen::MatrixXd b(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) b(i, j) = std::sin(1.3 * i + 0.7 * j + 0.2 * i * j);
  }
  p.H = b * b.transpose() + Eigen::MatrixXd::Identity(n, n);
  p.A = Eigen::MatrixXd::Zero(m, n);
  p.l.resize(m);
  p.u.resize(m);
  p.g.resize(n);
  for (int i = 0; i < rows; ++i) {  // general rows, x = 0 feasible
    for (int j = 0; j < n; ++j) p.A(i, j) = std::cos(0.9 * i - 1.2 * j);
    p.l(i) = -0.2;
    p.u(i) = 0.2;
  }
  for (int j = 0; j < n; ++j) {  // the box −0.5 ≤ x_j ≤ 0.4 as trailing bound rows
    p.A(rows + j, j) = 1.0;
    p.l(rows + j) = -0.5;
    p.u(rows + j) = 0.4;
    p.g(j) = 8.0 * std::sin(2.1 * j + 0.4);
  }
  const Eigen::MatrixXd original = p.A;
  QpSolver qp(n, m, SettingsFor(GetParam()));
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  Eigen::VectorXd fresh_x;
  ExpectFreshSolverAgrees(qp, p, fresh_x);
  int first = -1;
  const auto set_row = [&](int i, const Eigen::VectorXd& a, double lo, double hi,
                           const char* what) {
    const std::vector<std::int8_t> guess = ActiveSet(qp, first);
    p.A.row(i) = a.transpose();
    p.l(i) = lo;
    p.u(i) = hi;
    qp.SetConstraintRow(i, p.A.row(i));
    ExpectFreshSolution(qp, p, guess, what);
  };
  const Eigen::VectorXd e1 = 2.0 * Eigen::VectorXd::Unit(n, 1);
  set_row(rows - 1, e1, -0.2, 0.1, "the last general row becomes the bound 2 x_1 <= 0.1");
  Eigen::VectorXd general(n);
  for (int j = 0; j < n; ++j) general(j) = std::cos(0.4 + 0.5 * j);
  set_row(m - 1, general, -0.3, 0.3, "the last bound row becomes general");
  set_row(m - 1, -Eigen::VectorXd::Unit(n, n - 1), -0.4, 0.5,
          "and a bound again (-x_5): all rows from the old last general row on are bounds");
  set_row(0, Eigen::VectorXd::Unit(n, 4), -0.45, 0.35, "the first row a bound");
  p.A = original;  // all of A back to general rows then bounds
  const std::vector<std::int8_t> guess = ActiveSet(qp, first);
  qp.SetConstraints(p.A);
  ExpectFreshSolution(qp, p, guess, "SetConstraints");
}

// A row whose column was cached while it was active, changed while it is
// inactive, and then added again by the solve (not carried): the addition must
// read the changed row's column, not the cached one.
TEST_P(CachedColumns, ARowChangedWhileInactiveEntersWithItsNewColumn) {
  QpProblem p = LoadMpcBenchmark("LIPMWALK3");
  QpSolver qp(p.n(), p.m(), SettingsFor(GetParam()));
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);  // row's column cached
  int row = -1;
  ActiveSet(qp, row);
  ASSERT_GE(row, 0);
  const int side = qp.active_set()[static_cast<std::size_t>(row)];
  Eigen::VectorXd l = p.l, u = p.u;
  const double inf = std::numeric_limits<double>::infinity();
  (side > 0 ? u : l)(row) = side > 0 ? inf : -inf;  // the row leaves W
  ASSERT_EQ(qp.Solve(p.g, l, u).status, QpStatus::kSolved);
  ASSERT_EQ(qp.active_set()[static_cast<std::size_t>(row)], 0);

  p.A.row(row) *= 1.25;  // changed while inactive
  qp.SetConstraintRow(row, p.A.row(row));
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);  // warm: the row is added
  ASSERT_NE(qp.active_set()[static_cast<std::size_t>(row)], 0);
  Eigen::VectorXd fresh_x;
  ExpectFreshSolverAgrees(qp, p, fresh_x);
}

// A gradient that raises the proximal weight of a variable without curvature
// (the dual method's RaiseProxWeights, docs/qp.md §3.1) changes that pivot of
// the factor under a working set whose columns and J were formed with the old
// one: they must all be formed again. min ½‖z − c‖² + ρs with
// z_i − s ≤ b_i, s ≥ 0 (H = diag(1, 1, 1, 1, 0)): rows 0 and 1 are active with
// multipliers c_i − b_i (0.5, 0.2), and s = 0 for every ρ ≥ 0.7, so
// z = (0.5, 1.8, 3, 4), s = 0 in closed form. ρ = 1 leaves s's weight at σ;
// ρ = 1e6 raises it (to 0.1), with the rows' columns cached and J formed by
// the solves before; back at ρ = 1 it stays raised (only upwards).
TEST_P(CachedColumns, AGradientThatRaisesAProximalWeightMatchesTheClosedForm) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(5, 5);
  H.diagonal() << 1, 1, 1, 1, 0;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(5, 5);
  for (int i = 0; i < 4; ++i) {
    A(i, i) = 1.0;
    A(i, 4) = -1.0;
  }
  A(4, 4) = 1.0;
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd l(5), u(5), g(5), z(5);
  l << -inf, -inf, -inf, -inf, 0.0;
  u << 0.5, 1.8, 5.0, 5.0, inf;
  z << 0.5, 1.8, 3.0, 4.0, 0.0;
  QpSolver qp(5, 5, SettingsFor(GetParam()));
  qp.SetHessian(H);
  qp.SetConstraints(A);
  for (const double rho : {1.0, 1.0, 1.0, 1e6, 1e6, 1.0}) {
    SCOPED_TRACE(rho);
    g << -1.0, -2.0, -3.0, -4.0, rho;
    ASSERT_EQ(qp.Solve(g, l, u).status, QpStatus::kSolved);
    EXPECT_LE((qp.x() - z).lpNorm<Eigen::Infinity>(), 1e-12);
    EXPECT_NEAR(qp.y()(0), 0.5, 1e-12);
    EXPECT_NEAR(qp.y()(1), 0.2, 1e-12);
    EXPECT_TRUE(CheckKkt(H, g, A, l, u, qp.x(), qp.y(), qp.settings()).Ok());
  }
}

// Above 2^20 cached entries (n·m) the dual method keeps no column cache and
// forms each column when it is used: n = 20, m = 60000 (a warm and a shifted
// row set) must give GI's solution and meet the KKT conditions.
TEST(DualActiveSet, WithoutTheColumnCacheMatchesGi) {
  const int n = 20, m = 60000;
  Eigen::MatrixXd h = Eigen::MatrixXd::Identity(n, n);
  h.diagonal().setLinSpaced(n, 1.0, 4.0);
  Eigen::MatrixXd a(m, n);
  Eigen::VectorXd l(m), u(m);
  const double inf = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {  // deterministic rows; x = 0 is feasible
    for (int j = 0; j < n; ++j) a(i, j) = std::sin(0.37 * i + 1.3 * j + 0.1 * i * j);
    l(i) = i >= 40 && i < 80 ? 0.0 : -inf;         // rows 40..79 bind from below
    u(i) = i < 40 ? 0.0 : 10.0 * a.row(i).norm();  // rows 0..39 from above
  }
  Eigen::VectorXd g = Eigen::VectorXd::LinSpaced(n, -3.0, 1.0);
  QpSolver gi(n, m, SettingsFor(QpSolverKind::kActiveSet));
  QpSolver dual(n, m, SettingsFor(QpSolverKind::kDualActiveSet));
  for (QpSolver* qp : {&gi, &dual}) {
    qp->SetHessian(h);
    qp->SetConstraints(a);
  }
  for (int k = 0; k < 2; ++k) {  // cold, then warm after a change of g
    ASSERT_EQ(gi.Solve(g, l, u).status, QpStatus::kSolved);
    const QpSummary s = dual.Solve(g, l, u);
    ASSERT_EQ(s.status, QpStatus::kSolved);
    EXPECT_GT(s.iterations, 0);
    const auto active = dual.active_set();
    EXPECT_NE(std::count(active.begin(), active.end(), std::int8_t{-1}), 0);  // both sides
    EXPECT_NE(std::count(active.begin(), active.end(), std::int8_t{1}), 0);
    EXPECT_LE((dual.x() - gi.x()).lpNorm<Eigen::Infinity>(), 1e-8);
    EXPECT_TRUE(CheckKkt(h, g, a, l, u, dual.x(), dual.y(), dual.settings()).Ok());
    g = g.reverse().eval();
  }
}

// The dual method's own triangular kernels (four columns / rows per pass,
// packets of two) and the column supports of simple bounds (zero above the
// variable for a lower L, below it for an upper factor F handed over by
// UpdateHessianFactored, all but it for a diagonal L): every size n = 1…13
// (each remainder of 4 and of 2), each factor kind, with box rows and general
// rows both active, against GI on the dense H (another algorithm) and the KKT
// check.
enum class Factor { kLower, kUpper, kDiagonal };
TEST(DualActiveSet, SmallBoxedQpsOfEachFactorKindMatchGi) {
  int with_rows = 0, with_bounds = 0;  // cases with a general row / a bound row in W
  for (int n = 1; n <= 13; ++n) {
    for (const Factor factor : {Factor::kLower, Factor::kUpper, Factor::kDiagonal}) {
      SCOPED_TRACE(::testing::Message() << "n = " << n << ", factor " << static_cast<int>(factor));
      const bool diagonal = factor == Factor::kDiagonal;
      const int rows = (n + 1) / 2, m = rows + n;
      Eigen::MatrixXd b(n, n), a = Eigen::MatrixXd::Zero(m, n);
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) b(i, j) = std::sin(1.7 * i + 0.9 * j + 0.3 * i * j);
      }
      Eigen::MatrixXd h = b * b.transpose() + Eigen::MatrixXd::Identity(n, n);
      if (diagonal) h = Eigen::MatrixXd(h.diagonal().asDiagonal());
      Eigen::VectorXd l(m), u(m), g(n);
      for (int i = 0; i < rows; ++i) {  // general rows, x = 0 feasible
        for (int j = 0; j < n; ++j) a(i, j) = std::cos(0.8 * i - 1.1 * j);
        l(i) = -0.1;
        u(i) = 0.1;
      }
      for (int j = 0; j < n; ++j) {  // the box −0.5 ≤ x_j ≤ 0.4 as bound rows
        a(rows + j, j) = 1.0;
        l(rows + j) = -0.5;
        u(rows + j) = 0.4;
        g(j) = 10.0 * n * std::sin(2.3 * j + 0.5);  // pushes x out of the box both ways
      }
      QpSolver gi(n, m, SettingsFor(QpSolverKind::kActiveSet));
      QpSolver dual(n, m, SettingsFor(QpSolverKind::kDualActiveSet));
      gi.SetHessian(h);
      if (factor == Factor::kUpper) {  // F Fᵀ = H: the reversed Cholesky factor, reversed
        const Eigen::MatrixXd f = Eigen::MatrixXd(h.reverse().llt().matrixL()).reverse();
        const Eigen::MatrixXd j =
            f.transpose().triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(n, n));
        ASSERT_TRUE(dual.UpdateHessianFactored(h, f, j));
      } else {
        dual.SetHessian(h);
      }
      for (QpSolver* qp : {&gi, &dual}) {
        qp->SetConstraints(a);
        ASSERT_EQ(qp->Solve(g, l, u).status, QpStatus::kSolved);
      }
      const auto active = dual.active_set();
      const auto is_active = [](std::int8_t side) { return side != 0; };
      with_rows += std::any_of(active.begin(), active.begin() + rows, is_active);
      with_bounds += std::any_of(active.begin() + rows, active.end(), is_active);
      EXPECT_LE((dual.x() - gi.x()).lpNorm<Eigen::Infinity>(), 1e-9);
      EXPECT_TRUE(CheckKkt(h, g, a, l, u, dual.x(), dual.y(), dual.settings()).Ok());
    }
  }
  EXPECT_GE(with_rows, 30);  // of the 39 cases
  EXPECT_GE(with_bounds, 30);
}

INSTANTIATE_TEST_SUITE_P(Qp, CachedColumns,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kDualActiveSet),
                         SolverParamName);

}  // namespace
}  // namespace fmpc::qp::testing
