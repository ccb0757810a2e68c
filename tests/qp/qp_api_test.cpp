// The solver's contract: input validation with descriptive errors, the status
// strings, warm-start API, no heap use in Solve (constant H and new H
// per solve), bitwise-identical repeated runs, row updates without
// refactorisation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "qp_test_util.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::qp::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// Expects InputError whose message contains every fragment.
template <class F>
void ExpectInputError(F&& f, std::initializer_list<const char*> fragments) {
  try {
    f();
    ADD_FAILURE() << "no InputError thrown";
  } catch (const fmpc::InputError& e) {
    for (const char* fragment : fragments) EXPECT_THAT(e.what(), HasSubstr(fragment));
  }
}

TEST(QpStatusNames, AreTheDocumentedStrings) {
  EXPECT_STREQ(ToString(QpStatus::kSolved), "solved");
  EXPECT_STREQ(ToString(QpStatus::kMaxIterations), "max_iterations");
  EXPECT_STREQ(ToString(QpStatus::kPrimalInfeasible), "primal_infeasible");
  EXPECT_STREQ(ToString(QpStatus::kDualInfeasible), "dual_infeasible");
  EXPECT_STREQ(ToString(QpStatus::kNonConvex), "non_convex");
  EXPECT_STREQ(ToString(QpStatus::kNumericalFailure), "numerical_failure");
}

TEST(QpInput, BadSizesAndSettingsAreRejectedAtSetup) {
  ExpectInputError([] { QpSolver(0, 1); }, {"n", "got 0"});
  ExpectInputError([] { QpSolver(2, -1); }, {"m", "got -1"});
  QpSettings s;
  s.eps_abs = -1;
  ExpectInputError([&] { QpSolver(2, 1, s); }, {"eps_abs", "got -1"});
  s = {};
  s.max_iterations = 0;
  ExpectInputError([&] { QpSolver(2, 1, s); }, {"max_iterations"});
  s = {};
  s.max_ipm_iterations = 0;
  ExpectInputError([&] { QpSolver(2, 1, s); }, {"qp.max_ipm_iterations", "got 0"});
}

// The interior point stops after min(max_iterations, max_ipm_iterations)
// Newton steps; the active-set method ignores max_ipm_iterations.
TEST(QpSettings, IpmIterationCapIsHonoured) {
  const QpProblem p = LoadMarosMeszaros("HS118");
  QpSettings s;
  s.solver = QpSolverKind::kInteriorPoint;
  const QpProblemSolution free_run = SolveQpProblem(p, s);
  ASSERT_EQ(free_run.summary.status, QpStatus::kSolved);
  ASSERT_GT(free_run.summary.iterations, 3);
  s.max_ipm_iterations = 3;
  QpProblemSolution capped = SolveQpProblem(p, s);
  EXPECT_EQ(capped.summary.status, QpStatus::kMaxIterations);
  EXPECT_EQ(capped.summary.iterations, 3);
  s.max_ipm_iterations = free_run.summary.iterations;  // exactly enough
  EXPECT_EQ(SolveQpProblem(p, s).summary.status, QpStatus::kSolved);
  s.max_ipm_iterations = 100000;  // max_iterations is the smaller cap now
  s.max_iterations = 2;
  capped = SolveQpProblem(p, s);
  EXPECT_EQ(capped.summary.status, QpStatus::kMaxIterations);
  EXPECT_EQ(capped.summary.iterations, 2);

  QpSettings active;
  active.max_ipm_iterations = 1;
  EXPECT_EQ(SolveQpProblem(p, active).summary.status, QpStatus::kSolved);
}

TEST(QpInput, BadDataIsRejectedNamingArgumentAndIndex) {
  QpSolver qp(3, 2);
  ExpectInputError([&] { qp.SetHessian(Eigen::MatrixXd::Identity(2, 2)); }, {"H", "3x3", "2x2"});
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
  H(2, 1) = std::nan("");
  ExpectInputError([&] { qp.SetHessian(H); }, {"H(2,1)", "finite", "nan"});
  H = Eigen::MatrixXd::Identity(3, 3);
  H(2, 0) = 0.5;
  ExpectInputError([&] { qp.SetHessian(H); }, {"H(2,0)", "symmetric", "0.5 vs 0"});
  Eigen::MatrixXd A = Eigen::MatrixXd::Ones(2, 3);
  A(1, 2) = kInf;
  ExpectInputError([&] { qp.SetConstraints(A); }, {"A(1,2)", "finite", "inf"});
  ExpectInputError([&] { qp.SetConstraints(Eigen::MatrixXd::Ones(3, 3)); }, {"A", "2x3", "3x3"});
  ExpectInputError([&] { qp.SetConstraintRow(2, Eigen::VectorXd::Ones(3)); }, {"i", "got 2"});
  Eigen::VectorXd a = Eigen::VectorXd::Ones(3);
  a(1) = std::nan("");
  ExpectInputError([&] { qp.SetConstraintRow(0, a); }, {"a(1)", "nan"});
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3);
  g(0) = -kInf;
  ExpectInputError([&] { qp.SetGradient(g); }, {"g(0)", "finite", "-inf"});
  ExpectInputError([&] { qp.SetGradient(Eigen::VectorXd::Zero(4)); }, {"g", "3x1", "4x1"});
  ExpectInputError([&] { qp.SetBounds(Eigen::Vector2d(0, 2), Eigen::Vector2d(1, 1)); },
                   {"l(1)", "<= u(1) = 1", "got 2"});
  ExpectInputError([&] { qp.SetBounds(Eigen::Vector2d(0, std::nan("")), Eigen::Vector2d(1, 1)); },
                   {"l(1)", "nan"});
  ExpectInputError(
      [&] {
        qp.WarmStart(std::vector<std::int8_t>{0, 2});
      },
      {"active_set(1)", "got 2"});
  ExpectInputError([&] { qp.WarmStart(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3)); },
                   {"y", "2x1", "3x1"});
}

TEST(QpInput, InfiniteLowerOrMinusInfiniteUpperBoundAdmitsNoX) {
  QpSolver qp(1, 1);
  qp.SetHessian(Eigen::MatrixXd::Identity(1, 1));
  qp.SetConstraints(Eigen::MatrixXd::Identity(1, 1));
  const double inf = std::numeric_limits<double>::infinity();
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(1);
  EXPECT_THROW(qp.SetBounds(Eigen::VectorXd::Constant(1, inf), Eigen::VectorXd::Constant(1, inf)),
               InputError);
  EXPECT_THROW(
      qp.SetBounds(Eigen::VectorXd::Constant(1, -1e20), Eigen::VectorXd::Constant(1, -1e20)),
      InputError);
  EXPECT_EQ(
      qp.Solve(g, Eigen::VectorXd::Constant(1, inf), Eigen::VectorXd::Constant(1, inf)).status,
      QpStatus::kPrimalInfeasible);
}

TEST(QpInput, SolveWithBadVectorsReturnsAStatus) {
  QpSolver qp(2, 1);
  qp.SetHessian(Eigen::MatrixXd::Identity(2, 2));
  qp.SetConstraints(Eigen::MatrixXd::Ones(1, 2));
  const Eigen::Vector2d bad_g(std::nan(""), 0);
  EXPECT_EQ(qp.Solve(bad_g, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1)).status,
            QpStatus::kNumericalFailure);
  EXPECT_TRUE(qp.x().allFinite());
  EXPECT_EQ(
      qp.Solve(Eigen::Vector2d(1, 1), Eigen::VectorXd::Ones(1), Eigen::VectorXd::Zero(1)).status,
      QpStatus::kPrimalInfeasible);
  // Good data again: solved (x = (0.5, 0.5) on the row x1 + x2 ≥ 1).
  const QpSummary s =
      qp.Solve(Eigen::Vector2d(0, 0), Eigen::VectorXd::Ones(1), Eigen::VectorXd::Constant(1, 2));
  ASSERT_EQ(s.status, QpStatus::kSolved);
  EXPECT_NEAR(qp.x()(0), 0.5, 1e-12);
}

// LIPMWALK sequence data, loaded once.
struct Sequence {
  std::vector<QpProblem> steps;
  Sequence() {
    for (int k = 0; k < 30; ++k) steps.push_back(LoadMpcBenchmark("LIPMWALK" + std::to_string(k)));
  }
};
const Sequence& Lipmwalk() {
  static const Sequence seq;
  return seq;
}

class QpContract : public ::testing::TestWithParam<QpSolverKind> {};

TEST_P(QpContract, SolveUsesNoHeapWithConstantHessian) {
  const auto& seq = Lipmwalk().steps;
  QpSolver qp(seq[0].n(), seq[0].m(), SettingsFor(GetParam(), /*full_check=*/false));
  qp.SetHessian(seq[0].H);
  qp.SetConstraints(seq[0].A);
  qp.Solve(seq[0].g, seq[0].l, seq[0].u);  // first solve outside the count
  fmpc::testing::HeapCounter counter;
  int solved = 0;
  for (const QpProblem& p : seq) {
    qp.SetConstraintRow(5, p.A.row(5));  // the FMPC updates a few rows (no copy)
    solved += qp.Solve(p.g, p.l, p.u).status == QpStatus::kSolved;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(solved, 30);
}

TEST_P(QpContract, SolveUsesNoHeapWithNewHessianEachSolve) {
  // LTV MPC: new H and A every step (scaled copies so the factor changes).
  const auto& seq = Lipmwalk().steps;
  QpSolver qp(seq[0].n(), seq[0].m(), SettingsFor(GetParam(), /*full_check=*/false));
  std::vector<Eigen::MatrixXd> hessians;
  for (int k = 0; k < 30; ++k) hessians.push_back((1.0 + 0.01 * k) * seq[k].H);
  qp.SetHessian(hessians[0]);
  qp.SetConstraints(seq[0].A);
  qp.Solve(seq[0].g, seq[0].l, seq[0].u);
  fmpc::testing::HeapCounter counter;
  int solved = 0;
  for (int k = 0; k < 30; ++k) {
    qp.SetHessian(hessians[k]);
    qp.SetConstraints(seq[k].A);
    solved += qp.Solve(seq[k].g, seq[k].l, seq[k].u).status == QpStatus::kSolved;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(solved, 30);
}

TEST_P(QpContract, SingularHessianSolveUsesNoHeap) {
  // Proximal outer iterations (QAFIRO: LP-like) reuse the same storage.
  const QpProblem p = LoadMarosMeszaros("QAFIRO");
  QpSolver qp(p.n(), p.m(), SettingsFor(GetParam(), /*full_check=*/false));
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  qp.Solve(p.g, p.l, p.u);
  qp.ResetWarmStart();
  fmpc::testing::HeapCounter counter;
  const QpSummary s = qp.Solve(p.g, p.l, p.u);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(s.status, QpStatus::kSolved);
}

TEST_P(QpContract, RepeatedRunsAreBitwiseIdentical) {
  const auto& seq = Lipmwalk().steps;
  auto run = [&](std::vector<double>& out) {
    QpSolver qp(seq[0].n(), seq[0].m(), SettingsFor(GetParam()));
    qp.SetHessian(seq[0].H);
    qp.SetConstraints(seq[0].A);
    for (const QpProblem& p : seq) {
      const QpSummary s = qp.Solve(p.g, p.l, p.u);
      out.push_back(s.objective);
      out.insert(out.end(), qp.x().data(), qp.x().data() + qp.x().size());
      out.insert(out.end(), qp.y().data(), qp.y().data() + qp.y().size());
    }
  };
  std::vector<double> first, second;
  run(first);
  run(second);
  ASSERT_EQ(first.size(), second.size());
  EXPECT_EQ(std::memcmp(first.data(), second.data(), first.size() * sizeof(double)), 0);
}

TEST_P(QpContract, RowUpdateOfAnActiveRowMatchesAColdSolve) {
  const QpProblem p = Lipmwalk().steps[3];
  QpSolver warm(p.n(), p.m(), SettingsFor(GetParam()));
  warm.SetHessian(p.H);
  warm.SetConstraints(p.A);
  ASSERT_EQ(warm.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  int row = -1;
  for (int i = 0; i < p.m() && row < 0; ++i) {
    if (warm.active_set()[i] != 0) row = i;
  }
  ASSERT_GE(row, 0);
  Eigen::MatrixXd A = p.A;
  A.row(row) *= 1.5;  // tilts an active constraint
  warm.SetConstraintRow(row, A.row(row));
  ASSERT_EQ(warm.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  QpProblem changed = p;
  changed.A = A;
  const QpProblemSolution cold = SolveQpProblem(changed, SettingsFor(GetParam()));
  ASSERT_EQ(cold.summary.status, QpStatus::kSolved);
  // Active set: exact; IPM: both stop at the 1e-9 KKT tolerances on a
  // degenerate problem (LIPMWALK has a duplicated row).
  const double tol = GetParam() != QpSolverKind::kInteriorPoint ? 1e-9 : 1e-6;
  EXPECT_LE((warm.x() - cold.x).lpNorm<Eigen::Infinity>(), tol);
}

// UpdateConstraintRow, the control-loop form: a non-finite row is refused and
// leaves the solver as it was (the next solve repeats the last solution); a
// finite one gives the cold solution of the changed problem, with no heap use.
TEST_P(QpContract, UpdateConstraintRowRefusesNonFiniteAndMatchesAColdSolve) {
  const QpProblem p = Lipmwalk().steps[3];
  QpSolver qp(p.n(), p.m(), SettingsFor(GetParam()));
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  const Eigen::VectorXd before = qp.x();
  int row = -1;
  for (int i = 0; i < p.m() && row < 0; ++i) {
    if (qp.active_set()[i] != 0) row = i;
  }
  ASSERT_GE(row, 0);
  Eigen::MatrixXd at = p.A.transpose();  // rows of A as contiguous columns
  at(0, row) = std::nan("");
  Eigen::VectorXd unchanged(p.n());
  std::size_t heap = 1;
  {
    fmpc::testing::HeapCounter counter;
    EXPECT_FALSE(qp.UpdateConstraintRow(row, at.col(row)));
    at.col(row) = 1.5 * p.A.row(row).transpose();  // tilts an active constraint
    ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
    unchanged = qp.x();
    EXPECT_TRUE(qp.UpdateConstraintRow(row, at.col(row)));
    ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
    heap = counter.count();
  }
  EXPECT_EQ(heap, 0u);
  // Active set: the same working set again, round-off only; IPM: a warm
  // restart that stops at the 1e-9 KKT tolerances again (x within ~1e-5).
  const bool as = GetParam() == QpSolverKind::kActiveSet;
  EXPECT_LE((unchanged - before).lpNorm<Eigen::Infinity>(), as ? 1e-12 : 1e-4);
  QpProblem changed = p;
  changed.A = at.transpose();
  const QpProblemSolution cold = SolveQpProblem(changed, SettingsFor(GetParam()));
  ASSERT_EQ(cold.summary.status, QpStatus::kSolved);
  const double tol = as ? 1e-9 : 1e-6;  // as in RowUpdateOfAnActiveRowMatchesAColdSolve
  EXPECT_LE((qp.x() - cold.x).lpNorm<Eigen::Infinity>(), tol);
  EXPECT_GT((qp.x() - before).lpNorm<Eigen::Infinity>(), 1e3 * tol);  // the row did change x
}

// UpdateConstraintRowHead: leading segments of rows (an active row, a row
// whose tail a full update changed in between, a segment of length 0 and of
// n, a row whose segment length changes) give the solver that a full
// SetConstraints of the resulting matrix gives (the independent truth): the
// same solution, warm and cold, and from cold the same active-set changes
// (they depend on the stored rows and their norms). A non-finite head is
// refused and leaves the solver as it was, as UpdateConstraintRow does. No heap use.
TEST_P(QpContract, UpdateConstraintRowHeadMatchesAFullSetConstraints) {
  const QpProblem p = Lipmwalk().steps[3];
  const int n = p.n();
  QpSolver qp(n, p.m(), SettingsFor(GetParam()));
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
  const Eigen::VectorXd before = qp.x();
  int active = -1;
  for (int i = 0; i < p.m() && active < 0; ++i) {
    if (qp.active_set()[i] != 0) active = i;
  }
  ASSERT_GE(active, 0);
  const int other = (active + 1) % p.m(), third = (active + 2) % p.m();
  Eigen::MatrixXd at = p.A.transpose();  // the expected A, rows as contiguous columns
  Eigen::VectorXd nan_head = at.col(active).head(n / 2);
  nan_head(0) = std::nan("");
  Eigen::VectorXd unchanged(n);
  std::size_t heap = 1;
  {
    fmpc::testing::HeapCounter counter;
    EXPECT_FALSE(qp.UpdateConstraintRowHead(active, nan_head));
    ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
    unchanged = qp.x();
    at.col(active).head(n / 2) *= 1.5;  // tilts the active constraint, keeps its tail
    EXPECT_TRUE(qp.UpdateConstraintRowHead(active, at.col(active).head(n / 2)));
    at.col(other).head(n / 2) *= -0.5;  // row `other`: head (length n/2), full, head again
    EXPECT_TRUE(qp.UpdateConstraintRowHead(other, at.col(other).head(n / 2)));
    at.col(other).tail(n - n / 2) *= 3.0;
    EXPECT_TRUE(qp.UpdateConstraintRow(other, at.col(other)));
    at.col(other).head(n / 2) *= 2.0;
    EXPECT_TRUE(qp.UpdateConstraintRowHead(other, at.col(other).head(n / 2)));
    EXPECT_TRUE(qp.UpdateConstraintRowHead(third, at.col(third).head(0)));  // no change
    at.col(third) *= 0.75;
    EXPECT_TRUE(qp.UpdateConstraintRowHead(third, at.col(third)));  // the whole row
    at.col(third).head(1) *= 2.0;
    EXPECT_TRUE(qp.UpdateConstraintRowHead(third, at.col(third).head(1)));
    ASSERT_EQ(qp.Solve(p.g, p.l, p.u).status, QpStatus::kSolved);
    heap = counter.count();
  }
  EXPECT_EQ(heap, 0u);
  const bool as = GetParam() != QpSolverKind::kInteriorPoint;
  EXPECT_LE((unchanged - before).lpNorm<Eigen::Infinity>(), as ? 1e-12 : 1e-4);
  QpSolver full(n, p.m(), SettingsFor(GetParam()));
  full.SetHessian(p.H);
  full.SetConstraints(at.transpose());
  const QpSummary truth = full.Solve(p.g, p.l, p.u);
  ASSERT_EQ(truth.status, QpStatus::kSolved);
  // Warm: active set, round-off; IPM, a warm restart that stops at the 1e-9
  // KKT tolerances (x within ~1e-5 on the degenerate LIPMWALK). Cold: the same data.
  const double tol = as ? 1e-9 : 1e-6;  // as in RowUpdateOfAnActiveRowMatchesAColdSolve
  EXPECT_LE((qp.x() - full.x()).lpNorm<Eigen::Infinity>(), as ? tol : 1e-4);
  EXPECT_GT((qp.x() - before).lpNorm<Eigen::Infinity>(), 1e-2);  // the rows did change x
  qp.ResetWarmStart();
  const QpSummary cold = qp.Solve(p.g, p.l, p.u);
  ASSERT_EQ(cold.status, QpStatus::kSolved);
  EXPECT_EQ(cold.iterations, truth.iterations);
  EXPECT_LE((qp.x() - full.x()).lpNorm<Eigen::Infinity>(), tol);
}

// The norm of a head-updated row includes the stored tail, also after a full
// update replaced the tail between two head updates of the same length: the
// row (0, 0, 1) made so, with 1 ≤ x_3, gives x = (0, 0, 1) (min ½‖x‖²). The
// interior point reads the norm (a zero-norm row is dropped or, 0 ∉ [l, u],
// infeasible), so a norm of the head alone or of a stale tail fails there.
TEST_P(QpContract, UpdateConstraintRowHeadKeepsTheNormOfTheStoredTail) {
  QpSolver qp(3, 1, SettingsFor(GetParam()));
  qp.SetHessian(Eigen::Matrix3d::Identity());
  qp.SetConstraints(Eigen::RowVector3d::Zero());
  ASSERT_TRUE(qp.UpdateConstraintRowHead(0, Eigen::Vector2d(0.5, 0.0)));  // (0.5, 0, 0)
  ASSERT_TRUE(qp.UpdateConstraintRow(0, Eigen::Vector3d(0.0, 0.0, 1.0)));
  ASSERT_TRUE(qp.UpdateConstraintRowHead(0, Eigen::Vector2d::Zero()));  // (0, 0, 1)
  const QpSummary s = qp.Solve(Eigen::Vector3d::Zero(), Eigen::VectorXd::Ones(1),
                               Eigen::VectorXd::Constant(1, kInf));
  ASSERT_EQ(s.status, QpStatus::kSolved);
  EXPECT_LE((qp.x() - Eigen::Vector3d(0.0, 0.0, 1.0)).lpNorm<Eigen::Infinity>(), 1e-8);
}

// ShiftWarmStart(rows) is the receding-horizon guess an MPC would build by
// hand: the previous active set moved up by one stage (LIPMWALK: 2 rows), so
// it gives the same solves as WarmStart(shifted active set), and without a
// previous solution it is a cold start; out-of-range stages are rejected.
// Both active-set methods.
void ShiftWarmStartEqualsHandShift(QpSolverKind kind);
TEST(QpShiftWarmStart, EqualsTheHandShiftedActiveSet) {
  for (const QpSolverKind kind : {QpSolverKind::kActiveSet, QpSolverKind::kDualActiveSet}) {
    SCOPED_TRACE(SolverName(kind));
    ShiftWarmStartEqualsHandShift(kind);
  }
}

void ShiftWarmStartEqualsHandShift(QpSolverKind kind) {
  const auto& seq = Lipmwalk().steps;
  const QpSettings settings = SettingsFor(kind);
  QpSolver by_api(seq[0].n(), seq[0].m(), settings), by_hand(seq[0].n(), seq[0].m(), settings);
  for (QpSolver* qp : {&by_api, &by_hand}) {
    qp->SetHessian(seq[0].H);
    qp->SetConstraints(seq[0].A);
  }
  std::vector<std::int8_t> guess(static_cast<std::size_t>(seq[0].m()), 0);
  int api_changes = 0, hand_changes = 0;
  for (int rep = 0; rep < 2; ++rep) {
    for (const QpProblem& p : seq) {
      by_api.ShiftWarmStart(2);  // before the first solve: no solution yet, cold
      const auto previous = by_hand.active_set();
      for (int i = 0; i < p.m(); ++i) guess[i] = i + 2 < p.m() ? previous[i + 2] : 0;
      by_hand.WarmStart(guess);
      const QpSummary a = by_api.Solve(p.g, p.l, p.u), h = by_hand.Solve(p.g, p.l, p.u);
      ASSERT_EQ(a.status, QpStatus::kSolved);
      ASSERT_EQ(h.status, QpStatus::kSolved);
      EXPECT_EQ(a.iterations, h.iterations);
      EXPECT_LE((by_api.x() - by_hand.x()).lpNorm<Eigen::Infinity>(), 1e-12);
      api_changes += a.iterations;
      hand_changes += h.iterations;
    }
  }
  EXPECT_EQ(api_changes, hand_changes);
  EXPECT_THROW(by_api.ShiftWarmStart(-1), InputError);
  EXPECT_THROW(by_api.ShiftWarmStart(seq[0].m() + 1), InputError);
  EXPECT_THROW(by_api.ShiftWarmStart(2, seq[0].n() + 1), InputError);
}

// The interior point stores a dense (n+m)² Newton matrix: a size beyond the
// stated bound is refused before anything is allocated, naming the dimension.
TEST(QpLimits, InteriorPointRefusesAHugeDenseKkt) {
  QpSettings s;
  s.solver = QpSolverKind::kInteriorPoint;
  try {
    QpSolver qp(10, 100000, s);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("n + m <= 10000"), std::string::npos) << what;
    EXPECT_NE(what.find("n + m = 10 + 100000"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(QpSolver(10, 100000));  // the active set stores n² + nm
}

// Setup takes one heap block (all storage, sized at construction), or none in
// the caller's memory; a solver in the caller's memory, at any alignment of
// that memory, gives the same bits as one on the heap over the LIPMWALK
// sequence, and its storage lies inside that memory.
TEST_P(QpContract, SetupTakesOneHeapBlockOrNoneInTheCallersMemory) {
  const auto& seq = Lipmwalk().steps;
  const int n = seq[0].n(), m = seq[0].m();
  const QpSettings settings = SettingsFor(GetParam());
  const std::size_t bytes = QpSolver::MemoryBytes(n, m, settings);
  std::vector<std::byte> memory(bytes + 8);
  auto run = [&](QpSolver& qp, std::vector<double>& out) {
    qp.SetHessian(seq[0].H);
    qp.SetConstraints(seq[0].A);
    for (const QpProblem& p : seq) {
      out.push_back(qp.Solve(p.g, p.l, p.u).objective);
      out.insert(out.end(), qp.x().data(), qp.x().data() + qp.x().size());
      out.insert(out.end(), qp.y().data(), qp.y().data() + qp.y().size());
    }
  };
  std::vector<double> on_heap;
  {
    fmpc::testing::HeapCounter counter;
    QpSolver qp(n, m, settings);
    EXPECT_EQ(counter.count(), 1u);
    run(qp, on_heap);
  }
  for (const std::size_t offset : {0, 1, 8}) {  // any alignment of the caller's memory
    const std::span<std::byte> given(memory.data() + offset, bytes);
    std::vector<double> in_memory;
    {
      fmpc::testing::HeapCounter counter;
      QpSolver qp(n, m, settings, given);
      EXPECT_EQ(counter.count(), 0u) << offset;
      const auto* x = reinterpret_cast<const std::byte*>(qp.x().data());
      EXPECT_TRUE(x >= given.data() && x + n * sizeof(double) <= given.data() + given.size());
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(x) % EIGEN_MAX_ALIGN_BYTES, 0u);
      QpSolver moved = std::move(qp);  // the view moves with the solver, the memory stays
      run(moved, in_memory);
    }
    ASSERT_EQ(in_memory.size(), on_heap.size());
    EXPECT_EQ(std::memcmp(in_memory.data(), on_heap.data(), on_heap.size() * sizeof(double)), 0)
        << offset;
  }
}

// Memory short of MemoryBytes by one byte is refused before anything is
// written to it, naming the argument and the size needed; MemoryBytes checks
// the sizes and settings as the constructor does.
TEST(QpInput, CallersMemoryTooSmallIsRefusedUntouched) {
  const QpSettings settings;
  const std::size_t bytes = QpSolver::MemoryBytes(4, 3, settings);
  EXPECT_GT(bytes, (4 * 4 + 4 * 3) * sizeof(double));  // at least H and Aᵀ
  std::vector<std::byte> memory(bytes, std::byte{0x5a});
  ExpectInputError([&] { QpSolver qp(4, 3, settings, std::span(memory).first(bytes - 1)); },
                   {"memory", std::to_string(bytes).c_str()});
  EXPECT_TRUE(
      std::all_of(memory.begin(), memory.end(), [](std::byte b) { return b == std::byte{0x5a}; }));
  ExpectInputError([] { (void)QpSolver::MemoryBytes(0, 3); }, {"n"});
  ExpectInputError([] { (void)QpSolver::MemoryBytes(4, -1); }, {"m"});
}

// One solver object over a sequence whose rows change kind from solve to solve
// (finite bound, no bound, equality, infeasible in between) gives the same
// answers as a fresh solver for each problem: no state of one solve leaks
// into the next.
TEST_P(QpContract, RowsChangingKindBetweenSolvesMatchFreshSolvers) {
  const double inf = std::numeric_limits<double>::infinity();
  QpSettings settings;
  settings.solver = GetParam();
  Eigen::MatrixXd h(3, 3);
  h << 4, 1, 0, 1, 3, 0.5, 0, 0.5, 2;
  Eigen::MatrixXd a(4, 3);
  a << 1, 0, 0, 1, 0, 0, 0, 1, 1, 1, -1, 0;
  const Eigen::Vector3d g(-2, -3, 1);
  struct Bounds {
    Eigen::Vector4d l, u;
  };
  const std::vector<Bounds> sequence = {
      {{3, -inf, -1, -inf}, {inf, 1, 1, inf}},       // infeasible: x1 >= 3 and x1 <= 1
      {{-inf, -inf, -1, -inf}, {5, 1, 0.5, inf}},    // row 0 loses its lower bound
      {{0.2, -inf, 0.3, -0.5}, {0.2, 1, 0.3, 0.5}},  // rows 0 and 2 become equalities
      {{-inf, -inf, -inf, 0.1}, {inf, inf, inf, 0.1}}, {{-1, -2, -inf, -inf}, {1, 2, inf, inf}},
  };
  QpSolver reused(3, 4, settings);
  reused.SetHessian(h);
  reused.SetConstraints(a);
  for (std::size_t k = 0; k < sequence.size(); ++k) {
    const QpSummary s = reused.Solve(g, sequence[k].l, sequence[k].u);
    QpSolver fresh(3, 4, settings);
    fresh.SetHessian(h);
    fresh.SetConstraints(a);
    const QpSummary f = fresh.Solve(g, sequence[k].l, sequence[k].u);
    EXPECT_EQ(s.status, f.status) << "problem " << k;
    if (f.status == QpStatus::kSolved) {
      EXPECT_LT((reused.x() - fresh.x()).cwiseAbs().maxCoeff(), 1e-7) << "problem " << k;
      EXPECT_NEAR(s.objective, f.objective, 1e-8 * (1 + std::abs(f.objective)));
    }
  }
  EXPECT_EQ(reused.Solve(g, sequence[0].l, sequence[0].u).status, QpStatus::kPrimalInfeasible);
}

INSTANTIATE_TEST_SUITE_P(Qp, QpContract,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kInteriorPoint,
                                           QpSolverKind::kDualActiveSet),
                         SolverParamName);

// Both active-set methods (the parameter).
class QpWarmStart : public ::testing::TestWithParam<QpSolverKind> {};

TEST_P(QpWarmStart, FromTheOptimalActiveSetNeedsNoIteration) {
  const QpProblem p = LoadMarosMeszaros("HS118");
  QpSettings settings = SettingsFor(GetParam());
  const QpProblemSolution cold = SolveQpProblem(p, settings);
  ASSERT_EQ(cold.summary.status, QpStatus::kSolved);
  ASSERT_GT(cold.summary.iterations, 10);

  settings.full_kkt_check = false;
  QpSolver qp(p.n(), p.m(), settings);
  qp.SetHessian(p.H);
  qp.SetConstraints(p.A);
  qp.SetGradient(p.g);
  qp.SetBounds(p.l, p.u);
  qp.WarmStart(cold.x, cold.y);  // primal-dual guess
  QpSummary s = qp.Solve();
  ASSERT_EQ(s.status, QpStatus::kSolved);
  EXPECT_EQ(s.iterations, 0);
  EXPECT_NEAR(s.objective + p.r, cold.objective, 1e-9 * std::abs(cold.objective));

  const std::vector<std::int8_t> active(qp.active_set().begin(), qp.active_set().end());
  qp.ResetWarmStart();
  s = qp.Solve();  // cold again
  EXPECT_EQ(s.iterations, cold.summary.iterations);
  qp.WarmStart(active);  // active-set guess
  s = qp.Solve();
  EXPECT_EQ(s.status, QpStatus::kSolved);
  EXPECT_EQ(s.iterations, 0);
  // Consecutive solves warm-start by default: the same problem again is free.
  s = qp.Solve();
  EXPECT_EQ(s.iterations, 0);
}

TEST_P(QpWarmStart, ConsecutiveLtvSolvesMatchColdSolves) {
  // New H every step with the warm start on: same optimum as a fresh solver.
  const auto& seq = Lipmwalk().steps;
  QpSettings settings;
  settings.solver = GetParam();
  QpSolver qp(seq[0].n(), seq[0].m(), settings);
  for (int k = 0; k < 30; ++k) {
    const Eigen::MatrixXd H = (1.0 + 0.05 * (k % 7)) * seq[k].H;
    qp.SetHessian(H);
    qp.SetConstraints(seq[k].A);
    ASSERT_EQ(qp.Solve(seq[k].g, seq[k].l, seq[k].u).status, QpStatus::kSolved);
    QpProblem fresh = seq[k];
    fresh.H = H;
    const QpProblemSolution cold = SolveQpProblem(fresh);
    EXPECT_LE((qp.x() - cold.x).lpNorm<Eigen::Infinity>(), 1e-9) << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Qp, QpWarmStart,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kDualActiveSet),
                         SolverParamName);

}  // namespace
}  // namespace fmpc::qp::testing
