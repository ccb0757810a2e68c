// All 38 small Maros–Mészáros problems (data/maros_meszaros/txt), both
// solvers (the active set with and without its full KKT check), cold: status solved, objective
// (with the constant r) against the BPMPD reference of 00readme.qp, KKT residuals below the stated
// tolerances.
//
// FMPC_QP_TEST_MAX_N=<n> (environment) restricts the set to problems with at
// most n variables, for slow instrumented builds; unset runs all 38.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <tuple>

#include "qp_test_util.hpp"

namespace fmpc::qp::testing {
namespace {

// The 38 problems of the data folder (n ≤ 203).
const std::string kProblems[] = {
    "CVXQP1_S", "CVXQP2_S", "CVXQP3_S", "DPKLO1",   "DUAL1",    "DUAL2",   "DUAL3",   "DUAL4",
    "DUALC1",   "DUALC2",   "DUALC5",   "DUALC8",   "GENHS28",  "HS118",   "HS21",    "HS268",
    "HS35",     "HS35MOD",  "HS51",     "HS52",     "HS53",     "HS76",    "KSIP",    "LOTSCHD",
    "QADLITTL", "QAFIRO",   "QISRAEL",  "QPCBLEND", "QPCBOEI2", "QPTEST",  "QRECIPE", "QSC205",
    "QSCAGR7",  "QSHARE2B", "S268",     "TAME",     "VALUES",   "ZECEVIC2"};

// Reference optima that are 0 up to round-off: compared absolutely (README).
bool AbsoluteReference(const std::string& name) {
  return name == "HS268" || name == "S268" || name == "HS51" || name == "TAME";
}

// Solver variants: the active set with the full KKT check (as `fmpc qp`), the
// active set with the working-set termination test (the default), the IPM,
// and the dual active-set method (DAQP's) both ways.
enum class Variant { kActiveSet, kActiveSetFast, kInteriorPoint, kDual, kDualFast };

bool Fast(Variant v) { return v == Variant::kActiveSetFast || v == Variant::kDualFast; }
using Param = std::tuple<std::string, Variant>;

QpSettings SettingsOf(Variant v) {
  if (v == Variant::kInteriorPoint) return SettingsFor(QpSolverKind::kInteriorPoint);
  if (v == Variant::kDual || v == Variant::kDualFast) {
    return SettingsFor(QpSolverKind::kDualActiveSet, v == Variant::kDual);
  }
  return SettingsFor(QpSolverKind::kActiveSet, v == Variant::kActiveSet);
}

const char* VariantName(Variant v) {
  switch (v) {
    case Variant::kActiveSet:
      return "active_set";
    case Variant::kActiveSetFast:
      return "active_set_fast";
    case Variant::kInteriorPoint:
      return "interior_point";
    case Variant::kDual:
      return "dual_active_set";
    case Variant::kDualFast:
      return "dual_active_set_fast";
  }
  return "?";
}

// Solves cold with exactly these settings (SolveQpProblem forces the full check).
QpProblemSolution SolveCold(const QpProblem& p, const QpSettings& settings) {
  QpSolver solver(p.n(), p.m(), settings);
  solver.SetHessian(p.H);
  solver.SetConstraints(p.A);
  solver.SetGradient(p.g);
  solver.SetBounds(p.l, p.u);
  QpProblemSolution out;
  out.summary = solver.Solve();
  out.objective = out.summary.objective + p.r;
  out.x = solver.x();
  out.y = solver.y();
  return out;
}

class MarosMeszaros : public ::testing::TestWithParam<Param> {};

TEST_P(MarosMeszaros, SolvesToReferenceObjective) {
  const auto& [name, variant] = GetParam();
  const QpProblem p = LoadMarosMeszaros(name);
  if (const char* max_n = std::getenv("FMPC_QP_TEST_MAX_N"); max_n && p.n() > std::atoi(max_n)) {
    GTEST_SKIP() << name << " has n = " << p.n() << " > FMPC_QP_TEST_MAX_N";
  }
  static const auto reference =
      ReadColumn(fmpc::testing::SharedData("maros_meszaros/reference_objectives.csv"),
                 "opt_obj_BPMPD_00readme");
  ASSERT_EQ(reference.count(name), 1u);
  const double f_ref = reference.at(name);

  const QpSettings settings = SettingsOf(variant);
  const QpProblemSolution sol =
      Fast(variant) ? SolveCold(p, settings) : SolveQpProblem(p, settings);
  ASSERT_EQ(sol.summary.status, QpStatus::kSolved) << name << " " << VariantName(variant);

  const double tol = AbsoluteReference(name) ? 1e-5 : 1e-5 * std::abs(f_ref);
  EXPECT_NEAR(sol.objective, f_ref, tol) << name;

  const KktResult k = CheckKkt(p.H, p.g, p.A, p.l, p.u, sol.x, sol.y, settings);
  EXPECT_LE(k.primal, k.primal_tol) << name;
  EXPECT_LE(k.dual, k.dual_tol) << name;
  EXPECT_LE(k.comp, k.comp_tol) << name;
  // The summary reports the same residuals and objective as the check, round-off
  // apart: both form Ax, in different orders, so they differ by the round-off of
  // Ax (a few 1e-16·‖Ax‖: 3.6e-12 on QISRAEL, ‖Ax‖∞ ~ 1e5).
  const double ax_norm = (p.A * sol.x).lpNorm<Eigen::Infinity>();
  EXPECT_NEAR(sol.summary.primal_residual, k.primal, 1e-12 + 1e-15 * ax_norm);
  if (!Fast(variant)) {
    EXPECT_NEAR(sol.summary.dual_residual, k.dual, 0.01 * k.dual_tol);  // round-off apart
  }
  EXPECT_NEAR(sol.summary.objective + p.r, 0.5 * sol.x.dot(p.H * sol.x) + p.g.dot(sol.x) + p.r,
              1e-9 * (1 + std::abs(f_ref)));
}

TEST(MarosMeszarosData, ListMatchesReferenceTable) {
  const auto reference =
      ReadColumn(fmpc::testing::SharedData("maros_meszaros/reference_objectives.csv"),
                 "opt_obj_BPMPD_00readme");
  EXPECT_EQ(reference.size(), std::size(kProblems));
  for (const std::string& name : kProblems) EXPECT_EQ(reference.count(name), 1u) << name;
}

std::string ParamName(const ::testing::TestParamInfo<Param>& p) {
  return std::get<0>(p.param) + "_" + VariantName(std::get<1>(p.param));
}

INSTANTIATE_TEST_SUITE_P(Qp, MarosMeszaros,
                         ::testing::Combine(::testing::ValuesIn(kProblems),
                                            ::testing::Values(Variant::kActiveSet,
                                                              Variant::kActiveSetFast,
                                                              Variant::kInteriorPoint,
                                                              Variant::kDual, Variant::kDualFast)),
                         ParamName);

}  // namespace
}  // namespace fmpc::qp::testing
