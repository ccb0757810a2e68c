// QP problems in the plain-text format of data/maros_meszaros/txt/ (also used
// by data/mpc_qpbenchmark/txt/): header comments (#), then
//   name NAME / n N / m M / bound_rows B / r R
//   P_nnz K + K lines "row col value" (0-based, both triangles)
//   q + n values / A_nnz K + K triplets / l + m values / u + m values / end
// for  minimise ½xᵀPx + qᵀx + r  subject to  l ≤ Ax ≤ u,  |bound| ≥ 1e20 = ±inf
// (kInfiniteBound: tolerant of the round-off 9.999999999999998e19).
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::qp {

/// One QP read from a file (dense storage).
struct QpProblem {
  std::string name;
  Eigen::MatrixXd H;   ///< n×n, symmetric (P of the file)
  Eigen::VectorXd g;   ///< n (q of the file)
  Eigen::MatrixXd A;   ///< m×n
  Eigen::VectorXd l;   ///< m, −inf where the file has ≤ −1e20
  Eigen::VectorXd u;   ///< m, +inf where the file has ≥ 1e20
  double r = 0.0;      ///< constant term of the objective
  int bound_rows = 0;  ///< trailing rows of A that are the identity
  [[nodiscard]] int n() const { return static_cast<int>(g.size()); }
  [[nodiscard]] int m() const { return static_cast<int>(l.size()); }
};

/// Largest n + m of a problem file: the solvers store it densely (the
/// interior point's KKT matrix holds (n + m)² doubles, 200 MB at the limit),
/// so a larger problem is refused before any of it is allocated.
inline constexpr long kMaxQpFileDimension = 5000;

/// Reads a problem file. Throws InputError "FILE:LINE: KEY: expected X, got Y"
/// for a missing file, one that is not a regular file or is larger than
/// kMaxInputFileBytes (64 MiB; fmpc/common/text.hpp), bad syntax, n + m > kMaxQpFileDimension,
/// indices out of range, duplicate or non-finite entries, an asymmetric P, l > u, or a missing
/// section.
[[nodiscard]] QpProblem ReadQpProblemFile(const std::string& path);

/// Parses the text of a problem file; `source` names it in messages.
[[nodiscard]] QpProblem ParseQpProblem(std::string_view text, const std::string& source);

/// Result of SolveQpProblem.
struct QpProblemSolution {
  QpSummary summary;
  double objective = 0.0;  ///< ½xᵀHx + gᵀx + r
  Eigen::VectorXd x;       ///< n
  Eigen::VectorXd y;       ///< m
};

/// Sets up a QpSolver for the problem, solves it cold and adds r to the
/// objective (what `fmpc qp FILE` runs). Throws InputError on bad settings.
[[nodiscard]] QpProblemSolution SolveQpProblem(const QpProblem& problem,
                                               const QpSettings& settings = {});

}  // namespace fmpc::qp
