// The MPC sequences of data/mpc_qpbenchmark (H and A constant, g and bounds
// change per step) solved warm-started from one problem to the next, the way
// the FMPC calls the solver; objectives against computed_objectives.csv.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <tuple>
#include <vector>

#include "qp_test_util.hpp"

namespace fmpc::qp::testing {
namespace {

using Param = std::tuple<std::string, QpSolverKind>;

class MpcSequence : public ::testing::TestWithParam<Param> {};

TEST_P(MpcSequence, WarmStartedSequenceMatchesReference) {
  const auto& [family, kind] = GetParam();
  const auto reference = ReadColumn(
      fmpc::testing::SharedData("mpc_qpbenchmark/computed_objectives.csv"), "obj_cvxopt");
  const QpProblem first = LoadMpcBenchmark(family + "0");
  const QpSettings settings = SettingsFor(kind);
  // The warm solver runs the production path (working-set termination test);
  // its KKT residuals are checked independently below.
  QpSolver warm(first.n(), first.m(), SettingsFor(kind, /*full_check=*/false));
  warm.SetHessian(first.H);
  warm.SetConstraints(first.A);
  QpSettings cold_settings = settings;
  cold_settings.warm_start = false;
  QpSolver cold(first.n(), first.m(), cold_settings);
  cold.SetHessian(first.H);
  cold.SetConstraints(first.A);

  // Explicit warm start from the previous active set shifted by one horizon
  // stage (LIPMWALK: 2 rows per stage), as an MPC with a receding horizon can
  // supply it through WarmStart(active_set).
  const int shift = family == "LIPMWALK" ? 2 : 0;
  QpSolver shifted(first.n(), first.m(), settings);
  shifted.SetHessian(first.H);
  shifted.SetConstraints(first.A);

  int warm_iterations = 0, cold_iterations = 0, shifted_iterations = 0;
  std::vector<std::int8_t> guess(first.m());
  for (int k = 0; k < 30; ++k) {
    const std::string name = family + std::to_string(k);
    const QpProblem p = LoadMpcBenchmark(name);
    ASSERT_TRUE(p.H == first.H && p.A == first.A) << "H and A are constant along " << family;
    ASSERT_EQ(reference.count(name), 1u) << name;
    const double f_ref = reference.at(name);

    const QpSummary s = warm.Solve(p.g, p.l, p.u);
    ASSERT_EQ(s.status, QpStatus::kSolved) << name;
    EXPECT_NEAR(s.objective, f_ref, 1e-6 * std::abs(f_ref)) << name;
    const KktResult kkt = CheckKkt(p.H, p.g, p.A, p.l, p.u, warm.x(), warm.y(), settings);
    EXPECT_TRUE(kkt.Ok()) << name << " primal " << kkt.primal << " dual " << kkt.dual << " comp "
                          << kkt.comp;

    const QpSummary c = cold.Solve(p.g, p.l, p.u);
    ASSERT_EQ(c.status, QpStatus::kSolved) << name;
    EXPECT_NEAR(c.objective, s.objective, 1e-8 * std::abs(f_ref)) << name;

    const auto previous = shifted.active_set();
    for (int i = 0; i < p.m(); ++i) guess[i] = i + shift < p.m() ? previous[i + shift] : 0;
    shifted.WarmStart(guess);
    const QpSummary h = shifted.Solve(p.g, p.l, p.u);
    ASSERT_EQ(h.status, QpStatus::kSolved) << name;
    EXPECT_NEAR(h.objective, s.objective, 1e-8 * std::abs(f_ref)) << name;

    warm_iterations += s.iterations;
    cold_iterations += c.iterations;
    shifted_iterations += h.iterations;
  }
  if (kind != QpSolverKind::kInteriorPoint) {
    // A good guess of the active set saves active-set changes. WHLIPBAL's
    // active set persists from step to step; LIPMWALK's moves by one stage:
    // there the carried-over set is discarded (never worse than cold) and the
    // shifted guess saves most changes (docs/qp.md §3, §6).
    EXPECT_LE(warm_iterations, cold_iterations) << family;
    if (shift > 0) {
      EXPECT_LT(3 * shifted_iterations, cold_iterations) << family;
    }
  }
}

std::string ParamName(const ::testing::TestParamInfo<Param>& p) {
  return std::get<0>(p.param) + "_" + SolverName(std::get<1>(p.param));
}

INSTANTIATE_TEST_SUITE_P(
    Qp, MpcSequence,
    ::testing::Combine(::testing::Values(std::string("LIPMWALK"), std::string("WHLIPBAL")),
                       ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kInteriorPoint,
                                         QpSolverKind::kDualActiveSet)),
    ParamName);

}  // namespace
}  // namespace fmpc::qp::testing

namespace fmpc::qp::testing {
namespace {

// A warm-started solver runs for a long time in a controller: the Givens
// updates of its factors must not accumulate into lost accuracy (this failed
// at the ~600th solve before the factors were refreshed from J0).
class MpcSequenceLongRun : public ::testing::TestWithParam<QpSolverKind> {};

TEST_P(MpcSequenceLongRun, ThousandsOfWarmSolvesStaySolved) {
  std::vector<QpProblem> steps;
  for (int k = 0; k < 30; ++k) steps.push_back(LoadMpcBenchmark("WHLIPBAL" + std::to_string(k)));
  QpSettings settings;  // the default (working-set) termination test
  settings.solver = GetParam();
  QpSolver qp(steps[0].n(), steps[0].m(), settings);
  qp.SetHessian(steps[0].H);
  qp.SetConstraints(steps[0].A);
  int solved = 0, total = 0, kkt_ok = 0;
  double worst_dual = 0;
  const QpSettings checked = SettingsFor(QpSolverKind::kActiveSet);
  for (int rep = 0; rep < 60; ++rep) {
    for (const QpProblem& p : steps) {
      const QpSummary s = qp.Solve(p.g, p.l, p.u);
      solved += s.status == QpStatus::kSolved;
      // Default settings (working-set termination test): the KKT residuals
      // are recomputed here, independently of the solver.
      const KktResult k = CheckKkt(p.H, p.g, p.A, p.l, p.u, qp.x(), qp.y(), checked);
      kkt_ok += k.Ok();
      worst_dual = std::max(worst_dual, k.dual);
      ++total;
    }
  }
  EXPECT_EQ(solved, total);
  EXPECT_EQ(kkt_ok, total);
  EXPECT_LT(worst_dual, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Qp, MpcSequenceLongRun,
                         ::testing::Values(QpSolverKind::kActiveSet, QpSolverKind::kDualActiveSet),
                         SolverParamName);

}  // namespace
}  // namespace fmpc::qp::testing
