// Goldfarb–Idnani dual active-set method on the cached factor L Lᵀ = H + E,
// with partial proximal outer iterations when E ≠ 0 (singular H). The maths,
// the notation and the references are in docs/qp.md.
//
// Constraint (row i, side s): s = −1 is a_iᵀx ≥ l_i, s = +1 is a_iᵀx ≤ u_i,
// written as nᵀx ≥ b with n = −s·a_i, b = −s·bound. The GI multiplier u ≥ 0
// of an active side maps to y_i = s·u in the convention Hx + g + Aᵀy = 0.
// Factors: J = L⁻ᵀQ, JᵀN = [R; 0] for the active normals N (n×q).
#include <algorithm>
#include <cmath>

#include "fmpc/common/demand.hpp"
#include "workspace.hpp"

namespace fmpc::qp::internal {
namespace {

using Ws = QpSolver::Workspace;

// A row enters the active set when violated by more than this fraction of its
// share of the primal tolerance (so the final point meets the tolerance).
constexpr double kViolationFraction = 0.1;
// n is treated as linearly dependent on the active normals when the part of
// Jᵀn outside the active range is this small relative to ‖Jᵀn‖.
constexpr double kDependenceTol = 1e-11;
// Entries of r = R⁻¹J1ᵀn up to this fraction of ‖r‖∞ do not block a step.
constexpr double kBlockingTol = 1e-13;
// J and R are rebuilt from J0 after this many Givens updates (warm starts
// carry them over solves; round-off in the rotations accumulates otherwise).
constexpr int kRefreshUpdates = 200;

enum class GiResult { kOptimal, kInfeasible, kMaxIterations, kNumerical };

bool IsEquality(const Ws& ws, int i) { return ws.l(i) == ws.u(i); }
double BoundOf(const Ws& ws, int i, int side) { return side > 0 ? ws.u(i) : ws.l(i); }

// GI slack nᵀx − b = side·(bound − aᵀx); negative when violated.
double Slack(double bound, double a_x, int side) { return side * (bound - a_x); }

double ViolationTol(const Ws& ws, double a_x, double bound) {
  return kViolationFraction *
         (ws.settings.eps_abs + ws.settings.eps_rel * std::max(std::abs(a_x), std::abs(bound)));
}

// d = Jᵀn for n = −side·a_row.
void NormalProduct(Ws& ws, int row, int side) {
  ws.d.noalias() = ws.j.transpose() * ws.at.col(row);
  if (side > 0) ws.d = -ws.d;
}

bool Dependent(const Ws& ws) {
  if (ws.q >= ws.n) return true;
  const double outside = ws.d.tail(ws.n - ws.q).norm();
  return outside <= kDependenceTol * ws.d.norm();
}

// Columns a, b of m ← (c·a + s·b, c·b − s·a).
void RotateColumns(Eigen::MatrixXd& mat, Eigen::Index a, Eigen::Index b, double c, double s) {
  double* x = mat.col(a).data();
  double* y = mat.col(b).data();
  for (Eigen::Index i = 0; i < mat.rows(); ++i) {
    const double xi = x[i], yi = y[i];
    x[i] = c * xi + s * yi;
    y[i] = c * yi - s * xi;
  }
}

// v ← R⁻¹v on the leading q entries (R upper triangular).
void SolveUpper(const Eigen::MatrixXd& r, int q, Eigen::VectorXd& v) {
  for (int k = q - 1; k >= 0; --k) {
    v(k) /= r(k, k);
    if (k > 0) v.head(k) -= v(k) * r.col(k).head(k);
  }
}

// v ← R⁻ᵀv on the leading q entries.
void SolveUpperTransposed(const Eigen::MatrixXd& r, int q, Eigen::VectorXd& v) {
  for (int k = 0; k < q; ++k) {
    if (k > 0) v(k) -= r.col(k).head(k).dot(v.head(k));
    v(k) /= r(k, k);
  }
}

// Appends (row, side) with multiplier u_value; ws.d must hold Jᵀn.
void Append(Ws& ws, int row, int side, double u_value) {
  const int q = ws.q;
  for (int k = ws.n - 1; k > q; --k) {
    const double b = ws.d(k);
    if (b == 0.0) continue;
    const double a = ws.d(k - 1);
    const double rho = std::hypot(a, b);
    const double c = a / rho, s = b / rho;
    ws.d(k - 1) = rho;
    ws.d(k) = 0.0;
    RotateColumns(ws.j, k - 1, k, c, s);
  }
  ws.r.col(q).head(q + 1) = ws.d.head(q + 1);
  ws.w_row[q] = row;
  ws.w_side[q] = static_cast<std::int8_t>(side);
  ws.w_u(q) = u_value;
  ws.slot_of_row[row] = q;
  ws.q = q + 1;
  ++ws.updates;
}

// Removes slot k, restoring R to triangular form by Givens rotations.
void Drop(Ws& ws, int k) {
  const int q = ws.q;
  ws.slot_of_row[ws.w_row[k]] = -1;
  for (int c = k; c < q - 1; ++c) ws.r.col(c).head(c + 2) = ws.r.col(c + 1).head(c + 2);
  for (int c = k; c < q - 1; ++c) {
    const double a = ws.r(c, c), b = ws.r(c + 1, c);
    if (b != 0.0) {
      const double rho = std::hypot(a, b);
      const double cs = a / rho, sn = b / rho;
      ws.r(c, c) = rho;
      ws.r(c + 1, c) = 0.0;
      for (int cc = c + 1; cc < q - 1; ++cc) {
        const double top = ws.r(c, cc), bottom = ws.r(c + 1, cc);
        ws.r(c, cc) = cs * top + sn * bottom;
        ws.r(c + 1, cc) = cs * bottom - sn * top;
      }
      RotateColumns(ws.j, c, c + 1, cs, sn);
    }
    ws.w_row[c] = ws.w_row[c + 1];
    ws.w_side[c] = ws.w_side[c + 1];
    ws.w_u(c) = ws.w_u(c + 1);
    ws.slot_of_row[ws.w_row[c]] = c;
  }
  ws.q = q - 1;
  ++ws.updates;
}

// J = J0 and the active set re-added in order (dependent or unbounded sides skipped).
void RebuildFactor(Ws& ws) {
  const int old_q = ws.q;
  for (int k = 0; k < old_q; ++k) ws.slot_of_row[ws.w_row[k]] = -1;
  ws.j = ws.factor.j0;
  ws.q = 0;
  for (int k = 0; k < old_q; ++k) {
    const int row = ws.w_row[k];
    // NOLINTNEXTLINE(bugprone-signed-char-misuse): std::int8_t holds -1/0/+1, not a character
    const int side = ws.w_side[k];
    if (!std::isfinite(BoundOf(ws, row, side)) || ws.q >= ws.n) continue;
    NormalProduct(ws, row, side);
    if (Dependent(ws)) continue;
    Append(ws, row, side, 0.0);
  }
  ws.jr_valid = true;
  ws.updates = 0;
}

// Solution of min ½xᵀ(H+E)x + geffᵀx s.t. the active sides hold with equality:
// x = J1 R⁻ᵀb − J2 J2ᵀgeff, u = R⁻¹(R⁻ᵀb + J1ᵀgeff).
void ComputePrimalDual(Ws& ws) {
  const int q = ws.q, n = ws.n;
  ws.c.noalias() = ws.j.transpose() * ws.geff;
  for (int k = 0; k < q; ++k) ws.v(k) = -ws.w_side[k] * BoundOf(ws, ws.w_row[k], ws.w_side[k]);
  SolveUpperTransposed(ws.r, q, ws.v);
  ws.gi_x.setZero();  // (a negated product would evaluate into a temporary)
  ws.gi_x.noalias() -= ws.j.rightCols(n - q) * ws.c.tail(n - q);
  if (q > 0) ws.gi_x.noalias() += ws.j.leftCols(q) * ws.v.head(q);
  ws.w_u.head(q) = ws.v.head(q) + ws.c.head(q);
  SolveUpper(ws.r, q, ws.w_u);
}

// Picks the next row to add: an equality row not yet active, else the most
// violated inequality (violation / ‖a_i‖). Returns −1 when none is violated.
int SelectRow(Ws& ws, int& side) {
  ws.ax.noalias() = ws.at.transpose() * ws.gi_x;
  for (int i = 0; i < ws.m; ++i) {
    if (ws.slot_of_row[i] < 0 && !ws.redundant[i] && IsEquality(ws, i)) {
      side = ws.ax(i) >= ws.u(i) ? 1 : -1;
      return i;
    }
  }
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < ws.m; ++i) {
    if (ws.slot_of_row[i] >= 0 || ws.redundant[i]) continue;
    const double a_x = ws.ax(i);
    int s = 0;
    double violation = 0.0;
    if (ws.l(i) - a_x > violation) {
      violation = ws.l(i) - a_x;
      s = -1;
    }
    if (a_x - ws.u(i) > violation) {
      violation = a_x - ws.u(i);
      s = 1;
    }
    if (s == 0 || violation <= ViolationTol(ws, a_x, BoundOf(ws, i, s))) continue;
    const double score = ws.row_norm(i) > 0.0 ? violation / ws.row_norm(i) : kInf;
    if (score > best_score) {
      best_score = score;
      best = i;
      side = s;
    }
  }
  return best;
}

// Drops active inequalities with negative multipliers until (x, u) is dual
// feasible (needed after a warm start with new data).
bool RestoreDualFeasibility(Ws& ws, int& iterations) {
  for (;;) {
    ComputePrimalDual(ws);
    int worst = -1;
    double worst_u = 0.0;
    for (int k = 0; k < ws.q; ++k) {
      if (!IsEquality(ws, ws.w_row[k]) && ws.w_u(k) < worst_u) {
        worst_u = ws.w_u(k);
        worst = k;
      }
    }
    if (worst < 0) return true;
    if (iterations >= ws.settings.max_iterations) return false;
    Drop(ws, worst);
    ++iterations;
  }
}

// Farkas certificate of the GI breakdown n_p = N r (r_k ≤ 0 on inequalities)
// into ws.y: δy_p = side_p, δy_k = −side_k·r_k.
bool CertifyInfeasible(Ws& ws, int p, int side) {
  ws.y.setZero();
  ws.y(p) = side;
  for (int k = 0; k < ws.q; ++k) ws.y(ws.w_row[k]) -= ws.w_side[k] * ws.rv(k);
  return IsInfeasibilityCertificate(ws, ws.y);
}

// Adds (p, side) by primal, partial and dual steps (GI 1983, steps 2a–2c).
GiResult AddRow(Ws& ws, int p, int side, int& iterations) {
  const int n = ws.n;
  const double bound = BoundOf(ws, p, side);
  const bool equality = IsEquality(ws, p);
  double u_p = 0.0;
  for (;;) {
    if (iterations >= ws.settings.max_iterations) return GiResult::kMaxIterations;
    const int q = ws.q;
    NormalProduct(ws, p, side);
    ws.rv.head(q) = ws.d.head(q);
    SolveUpper(ws.r, q, ws.rv);
    const bool dependent = Dependent(ws);
    const double slack = Slack(bound, ws.at.col(p).dot(ws.gi_x), side);

    // Blocking active inequality of the dual step: min u_k / r_k over r_k > 0.
    double t1 = kInf;
    int block = -1;
    const double r_max = q > 0 ? ws.rv.head(q).cwiseAbs().maxCoeff() : 0.0;
    for (int k = 0; k < q; ++k) {
      if (IsEquality(ws, ws.w_row[k]) || ws.rv(k) <= kBlockingTol * r_max) continue;
      const double ratio = ws.w_u(k) / ws.rv(k);
      if (ratio < t1) {
        t1 = ratio;
        block = k;
      }
    }
    if (dependent) {
      if (equality && std::abs(slack) <= ViolationTol(ws, bound - side * slack, bound)) {
        ws.redundant[p] = 1;  // consistent and dependent: skipped, multiplier 0
        return GiResult::kOptimal;
      }
      if (block >= 0) {  // dual step only: x stays, drop the blocking row
        ws.w_u.head(q) -= t1 * ws.rv.head(q);
        u_p += t1;
        ws.w_u(block) = 0.0;
        Drop(ws, block);
        ++iterations;
        continue;
      }
      if (CertifyInfeasible(ws, p, side)) return GiResult::kInfeasible;
      if (q >= n || ws.d.tail(n - q).squaredNorm() == 0.0) return GiResult::kNumerical;
      // Not certified: treat the (nearly dependent) row as independent.
    }
    // Primal step along z = J2 J2ᵀn.
    ws.z.noalias() = ws.j.rightCols(n - q) * ws.d.tail(n - q);
    const double curvature = ws.d.tail(n - q).squaredNorm();
    const double t2 = std::max(0.0, -slack / curvature);
    if (t2 <= t1) {
      ws.gi_x += t2 * ws.z;
      ws.w_u.head(q) -= t2 * ws.rv.head(q);
      Append(ws, p, side, u_p + t2);
      ++iterations;
      return GiResult::kOptimal;
    }
    ws.gi_x += t1 * ws.z;
    ws.w_u.head(q) -= t1 * ws.rv.head(q);
    u_p += t1;
    ws.w_u(block) = 0.0;
    Drop(ws, block);
    ++iterations;
  }
}

// One Goldfarb–Idnani solve of min ½xᵀ(H+E)x + geffᵀx s.t. l ≤ Ax ≤ u from
// the current active set.
GiResult RunGi(Ws& ws, int& iterations) {
  std::fill(ws.redundant.begin(), ws.redundant.end(), std::int8_t{0});
  if (!RestoreDualFeasibility(ws, iterations)) return GiResult::kMaxIterations;
  for (;;) {
    int side = 0;
    const int p = SelectRow(ws, side);
    if (p < 0) break;
    const GiResult res = AddRow(ws, p, side, iterations);
    if (res != GiResult::kOptimal) return res;
    if (!ws.gi_x.allFinite()) return GiResult::kNumerical;
  }
  ComputePrimalDual(ws);  // clean (x, u) of the final active set
  return ws.gi_x.allFinite() && ws.w_u.head(ws.q).allFinite() ? GiResult::kOptimal
                                                              : GiResult::kNumerical;
}

void ActiveSetToY(Ws& ws) {
  ws.y.setZero();
  for (int k = 0; k < ws.q; ++k) ws.y(ws.w_row[k]) = ws.w_side[k] * ws.w_u(k);
}

// Proximal outer iterations (one when E = 0) of GI solves from the current
// active set; returns the status, with ws.gi_x, ws.y the last iterate.
QpStatus RunOuter(Ws& ws, int& iterations, int& outer_iterations, KktCheck& kkt, bool& diverged) {
  const HessianFactor& f = ws.factor;
  QpStatus status = QpStatus::kNumericalFailure;
  for (int outer = 1;; ++outer) {
    outer_iterations = outer;
    ws.geff = ws.g;
    if (f.has_prox) ws.geff -= f.e.cwiseProduct(ws.xc);
    const GiResult res = RunGi(ws, iterations);
    if (res == GiResult::kInfeasible) {
      status = QpStatus::kPrimalInfeasible;  // ws.y holds the certificate
      break;
    }
    if (res == GiResult::kMaxIterations) {
      status = QpStatus::kMaxIterations;
      ActiveSetToY(ws);
      break;
    }
    if (res == GiResult::kNumerical) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    ActiveSetToY(ws);
    kkt = EvaluateKkt(ws, ws.gi_x, ws.y);
    if (kkt.Ok()) {
      status = QpStatus::kSolved;
      break;
    }
    if (!f.has_prox || !kkt.finite) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    ws.dx = ws.gi_x - ws.xc;
    if (outer >= 2 && IsUnboundedDirection(ws, ws.dx)) {
      status = QpStatus::kDualInfeasible;
      diverged = true;
      break;
    }
    if (outer >= ws.settings.max_outer_iterations) {
      status = QpStatus::kMaxIterations;
      break;
    }
    ws.xc = ws.gi_x;
  }

  return status;
}

// True when the active set carried over from the previous solve is mostly
// wrong for the new data: more than half of its inequalities have negative
// multipliers at the new gradient and bounds (e.g. a receding horizon moved
// the constraints). Dropping them one by one would cost more than starting
// from the empty set, which is free: any J = L⁻ᵀQ serves q = 0.
bool CarriedSetIsPoor(Ws& ws) {
  if (ws.q == 0) return false;
  ws.geff = ws.g;
  if (ws.factor.has_prox) ws.geff -= ws.factor.e.cwiseProduct(ws.xc);
  ComputePrimalDual(ws);
  int inequalities = 0, negative = 0;
  for (int k = 0; k < ws.q; ++k) {
    if (IsEquality(ws, ws.w_row[k])) continue;
    ++inequalities;
    negative += ws.w_u(k) < 0.0;
  }
  return 2 * negative > inequalities;
}

}  // namespace

void ClearActiveSet(Ws& ws) noexcept {
  for (int k = 0; k < ws.q; ++k) ws.slot_of_row[ws.w_row[k]] = -1;
  ws.q = 0;
  ws.jr_valid = false;
}

QpSummary SolveActiveSet(Ws& ws) noexcept {
  QpSummary summary;
  const HessianFactor& f = ws.factor;
  FMPC_DEMAND(f.valid && !f.nonconvex);
  if (!ws.settings.warm_start && !ws.warm_pending) ClearActiveSet(ws);
  const bool warm_x = ws.have_solution && (ws.settings.warm_start || ws.warm_pending);
  const bool carried = !ws.warm_pending;  // the active set of the previous solve
  ws.warm_pending = false;
  if (ws.updates > kRefreshUpdates) ws.jr_valid = false;
  int iterations = 0;
  KktCheck kkt;
  QpStatus status = QpStatus::kNumericalFailure;
  bool diverged = false;
  // A second attempt from freshly rebuilt factors when the first ends without
  // meeting the tolerances on factors carried over from earlier solves.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool fresh = !ws.jr_valid;
    if (fresh) {
      RebuildFactor(ws);
    } else {
      for (int k = ws.q - 1; k >= 0; --k) {  // sides whose bound was removed
        if (!std::isfinite(BoundOf(ws, ws.w_row[k], ws.w_side[k]))) Drop(ws, k);
      }
    }
    if (warm_x) {
      ws.xc = ws.x;
    } else {
      ws.xc.setZero();
    }
    if (attempt == 0 && carried && CarriedSetIsPoor(ws)) {
      for (int k = 0; k < ws.q; ++k) ws.slot_of_row[ws.w_row[k]] = -1;
      ws.q = 0;
    }
    status = RunOuter(ws, iterations, summary.outer_iterations, kkt, diverged);
    if (status != QpStatus::kNumericalFailure || fresh) break;
    ws.jr_valid = false;
  }

  summary.status = status;
  summary.iterations = iterations;
  if (status == QpStatus::kNumericalFailure) ClearActiveSet(ws);
  if (diverged) {
    ws.x = ws.dx / ws.dx.lpNorm<Eigen::Infinity>();
  } else if (ws.gi_x.allFinite()) {
    ws.x = ws.gi_x;
  } else {
    ws.x.setZero();
  }
  if (!ws.y.allFinite()) ws.y.setZero();
  if (status != QpStatus::kSolved) kkt = EvaluateKkt(ws, ws.x, ws.y);
  std::fill(ws.active.begin(), ws.active.end(), std::int8_t{0});
  for (int k = 0; k < ws.q; ++k) ws.active[ws.w_row[k]] = ws.w_side[k];
  summary.active_constraints = ws.q;
  summary.objective = kkt.finite ? kkt.objective : 0.0;
  summary.primal_residual = kkt.primal;
  summary.dual_residual = kkt.dual;
  summary.complementarity = kkt.complementarity;
  ws.have_solution = status != QpStatus::kNumericalFailure;
  return summary;
}

}  // namespace fmpc::qp::internal
