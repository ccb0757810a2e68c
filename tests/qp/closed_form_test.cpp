// Problems with closed-form or hand-derived solutions, infeasible and unbounded
// problems, degenerate constraint sets and the L1 soft constraint, run with
// both solvers (one contract suite over the implementations).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "qp_test_util.hpp"

namespace fmpc::qp::testing {
namespace {

class ClosedForm : public ::testing::TestWithParam<QpSolverKind> {
 protected:
  QpSettings settings() const { return SettingsFor(GetParam()); }
  // Accuracy of x on well-conditioned problems: the active-set solution is
  // exact up to round-off; the IPM stops at the KKT tolerances (1e-9).
  double XTol() const { return GetParam() != QpSolverKind::kInteriorPoint ? 1e-12 : 1e-8; }

  // Solves with the given data and checks KKT at the stated tolerances when solved.
  QpSummary Solve(QpSolver& qp, const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                  const Eigen::MatrixXd& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u) {
    qp.SetHessian(H);
    qp.SetConstraints(A);
    qp.SetGradient(g);
    qp.SetBounds(l, u);
    const QpSummary s = qp.Solve();
    if (s.status == QpStatus::kSolved) {
      const KktResult k = CheckKkt(H, g, A, l, u, qp.x(), qp.y(), settings());
      EXPECT_TRUE(k.Ok()) << "primal " << k.primal << " dual " << k.dual << " comp " << k.comp;
    }
    EXPECT_TRUE(qp.x().allFinite());
    EXPECT_TRUE(qp.y().allFinite());
    return s;
  }
};

Eigen::MatrixXd RandomSpd(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  Eigen::MatrixXd m(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) m(i, j) = d(rng);
  return m * m.transpose() + 0.5 * Eigen::MatrixXd::Identity(n, n);
}

Eigen::VectorXd RandomVector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = d(rng);
  return v;
}

Eigen::VectorXd Vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out(i++) = x;
  return out;
}

// Farkas certificate of l ≤ Ax ≤ u infeasible: Aᵀy ≈ 0, uᵀy⁺ − lᵀy⁻ < 0.
void ExpectFarkas(const Eigen::MatrixXd& A, const Eigen::VectorXd& l, const Eigen::VectorXd& u,
                  const Eigen::VectorXd& y) {
  ASSERT_GT(y.lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_LE((A.transpose() * y).lpNorm<Eigen::Infinity>(), 1e-6 * y.lpNorm<Eigen::Infinity>());
  double support = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    if (y(i) > 0) support += y(i) * u(i);
    if (y(i) < 0) support += y(i) * l(i);
  }
  EXPECT_LT(support, -1e-6 * y.lpNorm<Eigen::Infinity>());
}

TEST_P(ClosedForm, UnconstrainedOptimumIsMinusHInverseG) {
  const int n = 6;
  const Eigen::MatrixXd H = RandomSpd(n, 1);
  const Eigen::VectorXd g = RandomVector(n, 2);
  const Eigen::VectorXd expected = -H.llt().solve(g);
  // m = 0, and m = 2 rows without finite bounds.
  QpSolver none(n, 0, settings());
  const Eigen::MatrixXd A0(0, n);
  const Eigen::VectorXd e0(0);
  ASSERT_EQ(Solve(none, H, g, A0, e0, e0).status, QpStatus::kSolved);
  EXPECT_LE((none.x() - expected).lpNorm<Eigen::Infinity>(), 1e-10);
  QpSolver free_rows(n, 2, settings());
  const Eigen::MatrixXd A = Eigen::MatrixXd::Ones(2, n);
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(2, -kInf),
                        hi = Eigen::VectorXd::Constant(2, 1e20);
  ASSERT_EQ(Solve(free_rows, H, g, A, lo, hi).status, QpStatus::kSolved);
  EXPECT_LE((free_rows.x() - expected).lpNorm<Eigen::Infinity>(), 1e-10);
  EXPECT_EQ(free_rows.y().lpNorm<Eigen::Infinity>(), 0.0);
}

TEST_P(ClosedForm, EqualityConstrainedMatchesKktSolve) {
  const int n = 5, m = 2;
  const Eigen::MatrixXd H = RandomSpd(n, 3);
  const Eigen::VectorXd g = RandomVector(n, 4);
  Eigen::MatrixXd A(m, n);
  A << 1, 2, 0, -1, 0.5, 0, 1, 1, 1, -2;
  const Eigen::VectorXd b = Vec({1.0, -0.5});
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
  kkt.topLeftCorner(n, n) = H;
  kkt.topRightCorner(n, m) = A.transpose();
  kkt.bottomLeftCorner(m, n) = A;
  Eigen::VectorXd rhs(n + m);
  rhs << -g, b;
  const Eigen::VectorXd sol = kkt.fullPivLu().solve(rhs);
  QpSolver qp(n, m, settings());
  ASSERT_EQ(Solve(qp, H, g, A, b, b).status, QpStatus::kSolved);
  EXPECT_LE((qp.x() - sol.head(n)).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE((qp.y() - sol.tail(m)).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST_P(ClosedForm, BoxWithKnownActiveSet) {
  // Diagonal H: x_i = clamp(−g_i/h_i, lo_i, hi_i), y_i = −(h_i x_i + g_i).
  const Eigen::VectorXd h = Vec({1.0, 2.0, 4.0, 0.5});
  const Eigen::VectorXd g = Vec({-3.0, 1.0, -2.0, 0.1});
  const Eigen::VectorXd lo = Vec({-1.0, 0.0, -1.0, -5.0});
  const Eigen::VectorXd hi = Vec({2.0, 1.0, 1.0, 5.0});
  // Unconstrained minimiser (3, −0.5, 0.5, −0.2): x0 at upper, x1 at lower, x2, x3 free.
  const Eigen::VectorXd x_star = Vec({2.0, 0.0, 0.5, -0.2});
  const Eigen::VectorXd y_star = Vec({1.0, -1.0, 0.0, 0.0});
  QpSolver qp(4, 4, settings());
  ASSERT_EQ(Solve(qp, h.asDiagonal(), g, Eigen::MatrixXd::Identity(4, 4), lo, hi).status,
            QpStatus::kSolved);
  EXPECT_LE((qp.x() - x_star).lpNorm<Eigen::Infinity>(), 1e-8);
  EXPECT_LE((qp.y() - y_star).lpNorm<Eigen::Infinity>(), 1e-7);
  const std::vector<std::int8_t> active(qp.active_set().begin(), qp.active_set().end());
  EXPECT_EQ(active, (std::vector<std::int8_t>{1, -1, 0, 0}));
}

TEST_P(ClosedForm, LinearProgramVertex) {
  // min −x1 − x2  s.t. x1 + 2x2 ≤ 4, 3x1 + x2 ≤ 6, x ≥ 0: vertex (1.6, 1.2), f = −2.8.
  Eigen::MatrixXd A(4, 2);
  A << 1, 2, 3, 1, 1, 0, 0, 1;
  const Eigen::VectorXd lo = Vec({-kInf, -kInf, 0, 0}), hi = Vec({4, 6, kInf, kInf});
  QpSolver qp(2, 4, settings());
  const QpSummary s = Solve(qp, Eigen::MatrixXd::Zero(2, 2), Vec({-1, -1}), A, lo, hi);
  ASSERT_EQ(s.status, QpStatus::kSolved);
  EXPECT_NEAR(qp.x()(0), 1.6, 1e-8);
  EXPECT_NEAR(qp.x()(1), 1.2, 1e-8);
  EXPECT_NEAR(s.objective, -2.8, 1e-8);
  // Dual: y = (0.4, 0.2) on the two general rows (y1 + 3y2 = 1, 2y1 + y2 = 1).
  EXPECT_NEAR(qp.y()(0), 0.4, 1e-7);
  EXPECT_NEAR(qp.y()(1), 0.2, 1e-7);
}

TEST_P(ClosedForm, PrimalInfeasibleIsDetectedWithCertificate) {
  // x1 + x2 ≥ 3 with x1 ≤ 1, x2 ≤ 1.
  Eigen::MatrixXd A(3, 2);
  A << 1, 1, 1, 0, 0, 1;
  const Eigen::VectorXd lo = Vec({3, -kInf, -kInf}), hi = Vec({kInf, 1, 1});
  for (const Eigen::MatrixXd& H : {Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2)),
                                   Eigen::MatrixXd(Eigen::MatrixXd::Zero(2, 2))}) {
    QpSolver qp(2, 3, settings());
    ASSERT_EQ(Solve(qp, H, Vec({1, 0}), A, lo, hi).status, QpStatus::kPrimalInfeasible);
    ExpectFarkas(A, lo, hi, qp.y());
  }
}

TEST_P(ClosedForm, InconsistentDependentEqualitiesAreInfeasible) {
  // x1 + x2 = 1 and 2x1 + 2x2 = 3.
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, 2, 2;
  const Eigen::VectorXd b = Vec({1, 3});
  QpSolver qp(2, 2, settings());
  ASSERT_EQ(Solve(qp, Eigen::MatrixXd::Identity(2, 2), Vec({0, 0}), A, b, b).status,
            QpStatus::kPrimalInfeasible);
  ExpectFarkas(A, b, b, qp.y());
}

TEST_P(ClosedForm, UnboundedIsDualInfeasibleWithDirection) {
  // min −x1 + x2²  s.t. x1 ≥ 0: unbounded along d = (1, 0).
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2, 2);
  H(1, 1) = 2;
  const Eigen::VectorXd g = Vec({-1, 0});
  Eigen::MatrixXd A(1, 2);
  A << 1, 0;
  QpSolver qp(2, 1, settings());
  ASSERT_EQ(Solve(qp, H, g, A, Vec({0}), Vec({kInf})).status, QpStatus::kDualInfeasible);
  const Eigen::VectorXd d = qp.x();
  EXPECT_NEAR(d.lpNorm<Eigen::Infinity>(), 1.0, 1e-12);
  EXPECT_LE((H * d).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LT(g.dot(d), -0.5);
  EXPECT_GE((A * d)(0), -1e-9);
}

TEST_P(ClosedForm, DuplicateRowsGiveTheSameSolution) {
  // Box problem of BoxWithKnownActiveSet with the active rows duplicated.
  const Eigen::VectorXd h = Vec({1.0, 2.0}), g = Vec({-3.0, 1.0});
  Eigen::MatrixXd A(4, 2);
  A << 1, 0, 0, 1, 1, 0, 0, 1;
  const Eigen::VectorXd lo = Vec({-1, 0, -1, 0}), hi = Vec({2, 1, 2, 1});
  QpSolver qp(2, 4, settings());
  ASSERT_EQ(Solve(qp, h.asDiagonal(), g, A, lo, hi).status, QpStatus::kSolved);
  EXPECT_NEAR(qp.x()(0), 2.0, 1e-8);
  EXPECT_NEAR(qp.x()(1), 0.0, 1e-8);
  // The multipliers of a duplicated pair sum to the single-row multiplier.
  EXPECT_NEAR(qp.y()(0) + qp.y()(2), 1.0, 1e-7);
  EXPECT_NEAR(qp.y()(1) + qp.y()(3), -1.0, 1e-7);
}

TEST_P(ClosedForm, ParallelRowsUseTheTighterBound) {
  // x1 + x2 ≥ 1 and 2x1 + 2x2 ≥ 4 (i.e. x1 + x2 ≥ 2), min ½‖x‖²: x = (1, 1).
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, 2, 2;
  QpSolver qp(2, 2, settings());
  ASSERT_EQ(
      Solve(qp, Eigen::MatrixXd::Identity(2, 2), Vec({0, 0}), A, Vec({1, 4}), Vec({kInf, kInf}))
          .status,
      QpStatus::kSolved);
  EXPECT_NEAR(qp.x()(0), 1.0, 1e-8);
  EXPECT_NEAR(qp.x()(1), 1.0, 1e-8);
  EXPECT_NEAR(qp.y()(0) + 2 * qp.y()(1), -1.0, 1e-7);  // x1 + y1 + 2y2 = 0
}

TEST_P(ClosedForm, ZeroRows) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2, 2);
  A(1, 0) = 1;
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(2, 2);
  {  // 0 ∈ [−1, 1]: the zero row is always satisfied.
    QpSolver qp(2, 2, settings());
    ASSERT_EQ(Solve(qp, H, Vec({-1, -1}), A, Vec({-1, -kInf}), Vec({1, 0.5})).status,
              QpStatus::kSolved);
    EXPECT_NEAR(qp.x()(0), 0.5, 1e-8);
    EXPECT_NEAR(qp.x()(1), 1.0, 1e-8);
  }
  {  // 0 ∉ [1, 2]: infeasible whatever x is.
    QpSolver qp(2, 2, settings());
    EXPECT_EQ(Solve(qp, H, Vec({-1, -1}), A, Vec({1, -kInf}), Vec({2, 0.5})).status,
              QpStatus::kPrimalInfeasible);
  }
}

TEST_P(ClosedForm, ConsistentDependentEqualitiesAreSkipped) {
  // Rows r1, r2 and r1 + r2 with consistent right-hand sides (like QRECIPE).
  const int n = 4;
  const Eigen::MatrixXd H = RandomSpd(n, 5);
  const Eigen::VectorXd g = RandomVector(n, 6);
  Eigen::MatrixXd A2(2, n), A3(3, n);
  A2 << 1, 0, 1, 0, 0, 1, 1, 1;
  A3 << A2, A2.row(0) + A2.row(1);
  const Eigen::VectorXd b2 = Vec({1, 2}), b3 = Vec({1, 2, 3});
  QpSolver two(n, 2, settings()), three(n, 3, settings());
  ASSERT_EQ(Solve(two, H, g, A2, b2, b2).status, QpStatus::kSolved);
  ASSERT_EQ(Solve(three, H, g, A3, b3, b3).status, QpStatus::kSolved);
  EXPECT_LE((two.x() - three.x()).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST_P(ClosedForm, DegenerateVertex) {
  // min ½‖x‖² + x1 + x2 s.t. x1 ≥ 0, x2 ≥ 0, x1 + x2 ≥ 0: three rows active at 0.
  Eigen::MatrixXd A(3, 2);
  A << 1, 0, 0, 1, 1, 1;
  QpSolver qp(2, 3, settings());
  ASSERT_EQ(Solve(qp, Eigen::MatrixXd::Identity(2, 2), Vec({1, 1}), A, Vec({0, 0, 0}),
                  Vec({kInf, kInf, kInf}))
                .status,
            QpStatus::kSolved);
  EXPECT_LE(qp.x().lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST_P(ClosedForm, L1SoftConstraintWithZeroHessianBlock) {
  // min ½(x − 2)² + ρ s  s.t. x − s ≤ 1, s ≥ 0  (H = diag(1, 0)).
  // ρ < 1: the slack pays, x = 2 − ρ, s = 1 − ρ.  ρ ≥ 1: exact penalty, x = 1, s = 0.
  const Eigen::MatrixXd H = Vec({1.0, 0.0}).asDiagonal();
  Eigen::MatrixXd A(2, 2);
  A << 1, -1, 0, 1;
  const Eigen::VectorXd lo = Vec({-kInf, 0}), hi = Vec({1, kInf});
  for (const double rho : {0.5, 3.0}) {
    QpSolver qp(2, 2, settings());
    ASSERT_EQ(Solve(qp, H, Vec({-2, rho}), A, lo, hi).status, QpStatus::kSolved) << rho;
    const double x = rho < 1 ? 2 - rho : 1, s = rho < 1 ? 1 - rho : 0;
    EXPECT_NEAR(qp.x()(0), x, XTol()) << rho;
    EXPECT_NEAR(qp.x()(1), s, XTol()) << rho;
    EXPECT_NEAR(qp.y()(0), 2 - x, 1e3 * XTol()) << rho;  // multiplier of x − s ≤ 1
  }
  // One slack shared by a family of two rows: min ½(x1−2)² + ½(x2−3)² + 1.5 s,
  // x1 − s ≤ 1, x2 − s ≤ 1, s ≥ 0. Both rows active: y1 + y2 = 1.5 with
  // y1 = 1 − s, y2 = 2 − s, so s = 0.75 and x1 = x2 = 1.75.
  const Eigen::MatrixXd H3 = Vec({1.0, 1.0, 0.0}).asDiagonal();
  Eigen::MatrixXd A3(3, 3);
  A3 << 1, 0, -1, 0, 1, -1, 0, 0, 1;
  QpSolver qp(3, 3, settings());
  ASSERT_EQ(Solve(qp, H3, Vec({-2, -3, 1.5}), A3, Vec({-kInf, -kInf, 0}), Vec({1, 1, kInf})).status,
            QpStatus::kSolved);
  EXPECT_NEAR(qp.x()(0), 1.75, XTol());
  EXPECT_NEAR(qp.x()(1), 1.75, XTol());
  EXPECT_NEAR(qp.x()(2), 0.75, XTol());
  EXPECT_NEAR(qp.y()(0), 0.25, 1e3 * XTol());
  EXPECT_NEAR(qp.y()(1), 1.25, 1e3 * XTol());
}

TEST_P(ClosedForm, ASmallCurvatureBesideALargeOneIsCurvature) {
  // min ½(4e-4·x1² + 2e7·x2²) − x1 − 4e7·x2, no constraints: x = (2500, 2).
  // A pivot threshold relative to max H_ii alone (1e-10·2e7 = 2e-3) took
  // 4e-4 for zero: proximal iterations at the rate 1/(1 + 4e-4/σ), σ = 20,
  // that ran out of outer iterations.
  const Eigen::MatrixXd H = Vec({4e-4, 2e7}).asDiagonal();
  for (const bool coupled : {false, true}) {
    Eigen::MatrixXd h = H;
    if (coupled) h(0, 1) = h(1, 0) = 1e-3;  // not diagonal: the column Cholesky
    const Eigen::VectorXd g = Vec({-1.0, -4e7});
    const Eigen::VectorXd x = h.ldlt().solve(-g);
    QpSolver qp(2, 1, settings());
    Eigen::MatrixXd A(1, 2);
    A << 1, 0;
    const QpSummary s = Solve(qp, h, g, A, Vec({-kInf}), Vec({kInf}));
    ASSERT_EQ(s.status, QpStatus::kSolved) << coupled;
    EXPECT_EQ(s.outer_iterations, 1) << coupled;
    EXPECT_NEAR(qp.x()(1), x(1), XTol()) << coupled;
    // The interior point stops at the tolerances of §2, relative to the
    // largest term (‖g‖∞ = 4e7), which allow 4e-4·|δx1| ≈ 0.04 (measured 98
    // in x1); the active-set solutions are exact.
    if (GetParam() != QpSolverKind::kInteriorPoint) {
      EXPECT_NEAR(qp.x()(0), x(0), 1e-9 * x(0)) << coupled;
    }
  }
}

TEST_P(ClosedForm, SoftConstraintBesideAStiffVariable) {
  // min ½(4e-4·x1² + 2e7·x2²) − x1 + 0.5·s  s.t. x1 − s ≤ 0, s ≥ 0.
  // The slack pays: y = ρ = 0.5 on the first row, 4e-4·x1 = 1 − 0.5, so
  // x1 = s = 1250, x2 = 0. The proximal weight σ = 1e-6·2e7 of s against the
  // curvature 4e-4 its moves cost x1 made the loop contract by 1/(1 + 2e-5)
  // per outer iteration (kMaxIterations), until the weight is lowered after
  // 10 of them; and ‖Hd‖ ≤ ε‖d‖·max H_ii took the outer step d = (1, 0, 1)
  // for a direction of unboundedness (kDualInfeasible), until the minimum
  // along d, at t* = 1250, is tested too. (A campaign QP of the real-time
  // iteration had both scales: docs/reliability.md.)
  if (GetParam() == QpSolverKind::kInteriorPoint) {
    // Its regularisation δ = 1e-9·max H_ii = 0.02 against the curvature 4e-4:
    // the refinement stalls (kNumericalFailure at x1 = 1249.88; docs/qp.md §9).
    GTEST_SKIP() << "the interior point's uniform regularisation (docs/qp.md §9)";
  }
  const Eigen::MatrixXd H = Vec({4e-4, 2e7, 0.0}).asDiagonal();
  Eigen::MatrixXd A(2, 3);
  A << 1, 0, -1, 0, 0, 1;
  QpSolver qp(3, 2, settings());
  const QpSummary s = Solve(qp, H, Vec({-1.0, 0.0, 0.5}), A, Vec({-kInf, 0}), Vec({0, kInf}));
  ASSERT_EQ(s.status, QpStatus::kSolved);
  EXPECT_LE(s.outer_iterations, 200);
  // The dual tolerance, 1e-9 of ‖g‖∞ = 1, allows 4e-4·|δx1| ≈ 2e-9.
  EXPECT_NEAR(qp.x()(0), 1250.0, 2e-5);
  EXPECT_NEAR(qp.x()(1), 0.0, 1e-12);
  EXPECT_NEAR(qp.x()(2), 1250.0, 2e-5);
  EXPECT_NEAR(qp.y()(0), 0.5, 1e-8);
}

// One slack s shared by many rows, as the MPCs' soft-constraint families, with
// a large penalty ρ against a small curvature h of the other variables (the
// LTV MPC: h ≈ 0.03, ρ = 1e6 by default, up to 1e12). The multipliers of the
// family then sum to ρ, and the dual method, which recovers s from them,
// failed here before the proximal weight of s was tied to |ρ| (at ρ = 1e10
// the first random family and the second pinned one ended in
// kMaxIterations; docs/qp.md §3.1, "Variables without curvature").
TEST_P(ClosedForm, SharedSlackWithLargePenalty) {
  const double h = 0.03;
  for (const double rho : {1e6, 1e10}) {
    for (unsigned seed = 0; seed < 5; ++seed) {
      std::mt19937 rng(seed);
      std::normal_distribution<double> normal(0.0, 1.0);
      // (a) Pinned: x_i − s ≤ b_i and x_i + s ≥ b_i + 2w force s ≥ w, reached
      // at x_i = b_i + w whatever the coupled H: the solution in closed form.
      const int k = 10, w_rows = 2 * k + 1;
      const double w = 0.25;
      Eigen::MatrixXd H = Eigen::MatrixXd::Zero(k + 1, k + 1);
      H.topLeftCorner(k, k) = h * RandomSpd(k, seed) / k;
      Eigen::VectorXd g(k + 1), b(k);
      for (int i = 0; i < k; ++i) g(i) = 10 * h * normal(rng);
      g(k) = rho;
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(w_rows, k + 1);
      Eigen::VectorXd lo(w_rows), hi(w_rows);
      for (int i = 0; i < k; ++i) {
        b(i) = normal(rng);
        A(2 * i, i) = A(2 * i + 1, i) = 1.0;
        A(2 * i, k) = -1.0;
        A(2 * i + 1, k) = 1.0;
        lo(2 * i) = -kInf;
        hi(2 * i) = b(i);
        lo(2 * i + 1) = b(i) + 2 * w;
        hi(2 * i + 1) = kInf;
      }
      A(w_rows - 1, k) = 1.0;
      lo(w_rows - 1) = 0.0;
      hi(w_rows - 1) = kInf;
      QpSolver pinned(k + 1, w_rows, settings());
      ASSERT_EQ(Solve(pinned, H, g, A, lo, hi).status, QpStatus::kSolved) << rho << " " << seed;
      EXPECT_NEAR(pinned.x()(k), w, 1e3 * XTol()) << rho << " " << seed;
      for (int i = 0; i < k; ++i) EXPECT_NEAR(pinned.x()(i), b(i) + w, 1e3 * XTol()) << i;

      // (b) A random family: 30 inputs, 60 two-sided soft rows of random
      // normals a_i with a_iᵀx − s ≤ c_i + ½ and a_iᵀx + s ≥ c_i − ½; no
      // closed form, so KKT at the stated tolerances (Solve) is the check.
      const int n = 31, rows = 60, m = 2 * rows + 1;
      Eigen::MatrixXd Hr = Eigen::MatrixXd::Zero(n, n);
      Hr.topLeftCorner(n - 1, n - 1) = h * RandomSpd(n - 1, 100 + seed) / (n - 1);
      Eigen::VectorXd gr(n);
      for (int i = 0; i < n - 1; ++i) gr(i) = 10 * h * normal(rng);
      gr(n - 1) = rho;
      Eigen::MatrixXd Ar = Eigen::MatrixXd::Zero(m, n);
      Eigen::VectorXd lr(m), ur(m);
      for (int r = 0; r < rows; ++r) {
        for (int j = 0; j < n - 1; ++j) Ar(2 * r, j) = Ar(2 * r + 1, j) = normal(rng);
        Ar(2 * r, n - 1) = -1.0;
        Ar(2 * r + 1, n - 1) = 1.0;
        const double c = normal(rng);
        lr(2 * r) = -kInf;
        ur(2 * r) = c + 0.5;
        lr(2 * r + 1) = c - 0.5;
        ur(2 * r + 1) = kInf;
      }
      Ar(m - 1, n - 1) = 1.0;
      lr(m - 1) = 0.0;
      ur(m - 1) = kInf;
      QpSolver random(n, m, settings());
      const QpSummary s = Solve(random, Hr, gr, Ar, lr, ur);
      ASSERT_EQ(s.status, QpStatus::kSolved) << rho << " " << seed;
      EXPECT_GT(random.x()(n - 1), 0.0) << "the family is violated: the slack is active";
    }
  }
}

TEST_P(ClosedForm, IndefiniteHessianIsNonConvex) {
  const Eigen::MatrixXd H = Vec({1.0, -1.0}).asDiagonal();
  Eigen::MatrixXd A(2, 2);
  A.setIdentity();
  QpSolver qp(2, 2, settings());
  EXPECT_EQ(Solve(qp, H, Vec({0.5, 0.5}), A, Vec({-1, -1}), Vec({1, 1})).status,
            QpStatus::kNonConvex);
  EXPECT_EQ(qp.x().lpNorm<Eigen::Infinity>(), 0.0);
  // A negative eigenvalue within nonconvex_tol (round-off of a PSD matrix) is repaired.
  const Eigen::MatrixXd nearly_psd = Vec({1.0, -1e-9}).asDiagonal();
  EXPECT_EQ(Solve(qp, nearly_psd, Vec({0.5, 0.5}), A, Vec({-1, -1}), Vec({1, 1})).status,
            QpStatus::kSolved);
  EXPECT_NEAR(qp.x()(0), -0.5, 1e-8);
  EXPECT_NEAR(qp.x()(1), -1.0, 1e-8);
}

TEST_P(ClosedForm, IterationCapIsNeverReportedAsSolved) {
  const QpProblem p = LoadMarosMeszaros("HS118");
  QpSettings s = settings();
  s.max_iterations = 2;
  const QpProblemSolution sol = SolveQpProblem(p, s);
  EXPECT_EQ(sol.summary.status, QpStatus::kMaxIterations);
  EXPECT_TRUE(sol.x.allFinite());
}

INSTANTIATE_TEST_SUITE_P(Qp, ClosedForm,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kInteriorPoint,
                                           QpSolverKind::kDualActiveSet),
                         SolverParamName);

}  // namespace
}  // namespace fmpc::qp::testing
