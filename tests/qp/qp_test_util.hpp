// Helpers of the qp tests: an independent KKT check (written out again here,
// not shared with the solver), reference tables, problem loading.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "fmpc/qp/problem_file.hpp"
#include "fmpc/qp/qp_solver.hpp"
#include "support/test_paths.hpp"

namespace fmpc::qp::testing {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// KKT residuals of  min ½xᵀHx + gᵀx  s.t. l ≤ Ax ≤ u  at (x, y), Hx + g + Aᵀy = 0,
/// and whether they meet the tolerances stated in QpSettings.
struct KktResult {
  double primal = 0, dual = 0, comp = 0;
  double primal_tol = 0, dual_tol = 0, comp_tol = 0;
  [[nodiscard]] bool Ok() const {
    return primal <= primal_tol && dual <= dual_tol && comp <= comp_tol;
  }
};

inline KktResult CheckKkt(const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                          const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
                          const Eigen::VectorXd& u, const Eigen::VectorXd& x,
                          const Eigen::VectorXd& y, const QpSettings& s) {
  KktResult k;
  const Eigen::VectorXd ax = A * x, hx = H * x, aty = A.transpose() * y;
  double ax_max = 0, proj_max = 0, y_ax = 0;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double lo = l(i) <= -kInfiniteBound ? -kInf : l(i);
    const double hi = u(i) >= kInfiniteBound ? kInf : u(i);
    const double p = std::min(std::max(ax(i), lo), hi);
    k.primal = std::max(k.primal, std::abs(ax(i) - p));
    ax_max = std::max(ax_max, std::abs(ax(i)));
    proj_max = std::max(proj_max, std::abs(p));
    y_ax += std::abs(y(i) * ax(i));
    double c = 0;
    if (y(i) > 0) c = std::isinf(hi) ? kInf : y(i) * std::abs(hi - ax(i));
    if (y(i) < 0) c = std::isinf(lo) ? kInf : -y(i) * std::abs(ax(i) - lo);
    k.comp = std::max(k.comp, c);
  }
  k.dual = (hx + g + aty).lpNorm<Eigen::Infinity>();
  k.primal_tol = s.eps_abs + s.eps_rel * std::max(ax_max, proj_max);
  const double aty_max = A.rows() > 0 ? aty.lpNorm<Eigen::Infinity>() : 0.0;
  k.dual_tol = s.eps_abs + s.eps_rel * std::max({hx.lpNorm<Eigen::Infinity>(),
                                                 g.lpNorm<Eigen::Infinity>(), aty_max});
  k.comp_tol = s.eps_abs + s.eps_rel * std::max({std::abs(x.dot(hx)), std::abs(g.dot(x)), y_ax});
  return k;
}

/// Splits a CSV line (no quoted commas in the tables used here).
inline std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) fields.push_back(f);
  return fields;
}

/// name → value of column `column` of a CSV file with a header row.
inline std::map<std::string, double> ReadColumn(const std::string& path,
                                                const std::string& column) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const auto header = SplitCsv(line);
  const auto it = std::find(header.begin(), header.end(), column);
  const auto col = static_cast<std::size_t>(it - header.begin());
  std::map<std::string, double> values;
  while (std::getline(in, line)) {
    const auto f = SplitCsv(line);
    if (f.size() > col) values[f[0]] = std::stod(f[col]);
  }
  return values;
}

inline QpProblem LoadMarosMeszaros(const std::string& name) {
  return ReadQpProblemFile(fmpc::testing::SharedData("maros_meszaros/txt/" + name + ".txt"));
}

inline QpProblem LoadMpcBenchmark(const std::string& name) {
  return ReadQpProblemFile(fmpc::testing::SharedData("mpc_qpbenchmark/txt/" + name + ".txt"));
}

/// The settings of the tests: the full KKT check on (QpSettings::full_kkt_check),
/// unless `full_check` is false (the production path of the active set).
inline QpSettings SettingsFor(QpSolverKind kind, bool full_check = true) {
  QpSettings s;
  s.solver = kind;
  s.full_kkt_check = full_check;
  return s;
}

inline const char* SolverName(QpSolverKind kind) {
  return kind == QpSolverKind::kActiveSet       ? "active_set"
         : kind == QpSolverKind::kDualActiveSet ? "dual_active_set"
                                                : "interior_point";
}

/// The gtest name of a test parameterised over the solver kind.
inline std::string SolverParamName(const ::testing::TestParamInfo<QpSolverKind>& p) {
  return SolverName(p.param);
}

}  // namespace fmpc::qp::testing
