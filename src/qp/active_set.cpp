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
using Wset = ActiveSetState;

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

bool IsEquality(const ProblemData& p, int i) { return p.l(i) == p.u(i); }
double BoundOf(const ProblemData& p, int i, int side) { return side > 0 ? p.u(i) : p.l(i); }

// GI slack nᵀx − b = side·(bound − aᵀx); negative when violated.
double Slack(double bound, double a_x, int side) { return side * (bound - a_x); }

double ViolationTol(const QpSettings& s, double a_x, double bound) {
  return kViolationFraction * (s.eps_abs + s.eps_rel * std::max(std::abs(a_x), std::abs(bound)));
}

// jt_normal = Jᵀn for n = −side·a_row.
void NormalProduct(const Eigen::MatrixXd& j, const ProblemData& p, int row, int side,
                   Eigen::VectorXd& jt_normal) {
  jt_normal.noalias() = j.transpose() * p.at.col(row);
  if (side > 0) jt_normal = -jt_normal;
}

// n (given by jt_normal = Jᵀn) is dependent on the q active normals.
bool Dependent(const Eigen::VectorXd& jt_normal, int q) {
  const int n = static_cast<int>(jt_normal.size());
  if (q >= n) return true;
  const double outside = jt_normal.tail(n - q).norm();
  return outside <= kDependenceTol * jt_normal.norm();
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

// Appends (row, side) with multiplier u_value; jt_normal must hold Jᵀn of
// the side (it is rotated to [R's new column; 0] on the way).
void Append(Wset& w, Eigen::VectorXd& jt_normal, int row, int side, double u_value) {
  const int q = w.q;
  Eigen::VectorXd& d = jt_normal;
  for (int k = static_cast<int>(d.size()) - 1; k > q; --k) {
    const double b = d(k);
    if (b == 0.0) continue;
    const double a = d(k - 1);
    const double rho = std::hypot(a, b);
    const double c = a / rho, s = b / rho;
    d(k - 1) = rho;
    d(k) = 0.0;
    RotateColumns(w.j, k - 1, k, c, s);
  }
  w.r.col(q).head(q + 1) = d.head(q + 1);
  w.w_row[q] = row;
  w.w_side[q] = static_cast<std::int8_t>(side);
  w.w_u(q) = u_value;
  w.slot_of_row[row] = q;
  w.q = q + 1;
  ++w.updates;
}

// Removes slot k, restoring R to triangular form by Givens rotations.
void Drop(Wset& w, int k) {
  const int q = w.q;
  w.slot_of_row[w.w_row[k]] = -1;
  for (int c = k; c < q - 1; ++c) w.r.col(c).head(c + 2) = w.r.col(c + 1).head(c + 2);
  for (int c = k; c < q - 1; ++c) {
    const double a = w.r(c, c), b = w.r(c + 1, c);
    if (b != 0.0) {
      const double rho = std::hypot(a, b);
      const double cs = a / rho, sn = b / rho;
      w.r(c, c) = rho;
      w.r(c + 1, c) = 0.0;
      for (int cc = c + 1; cc < q - 1; ++cc) {
        const double top = w.r(c, cc), bottom = w.r(c + 1, cc);
        w.r(c, cc) = cs * top + sn * bottom;
        w.r(c + 1, cc) = cs * bottom - sn * top;
      }
      RotateColumns(w.j, c, c + 1, cs, sn);
    }
    w.w_row[c] = w.w_row[c + 1];
    w.w_side[c] = w.w_side[c + 1];
    w.w_u(c) = w.w_u(c + 1);
    w.slot_of_row[w.w_row[c]] = c;
  }
  w.q = q - 1;
  ++w.updates;
}

// J = J0 and the active set re-added in order (dependent or unbounded sides
// skipped). jt_normal: scratch (n).
void RebuildFactor(Wset& w, const ProblemData& p, const Eigen::MatrixXd& j0,
                   Eigen::VectorXd& jt_normal) {
  const int old_q = w.q;
  for (int k = 0; k < old_q; ++k) w.slot_of_row[w.w_row[k]] = -1;
  w.j = j0;
  w.q = 0;
  for (int k = 0; k < old_q; ++k) {
    const int row = w.w_row[k];
    // NOLINTNEXTLINE(bugprone-signed-char-misuse): std::int8_t holds -1/0/+1, not a character
    const int side = w.w_side[k];
    if (!std::isfinite(BoundOf(p, row, side)) || w.q >= p.n()) continue;
    NormalProduct(w.j, p, row, side, jt_normal);
    if (Dependent(jt_normal, w.q)) continue;
    Append(w, jt_normal, row, side, 0.0);
  }
  w.jr_valid = true;
  w.updates = 0;
}

// Solution x (n) and multipliers w.w_u of min ½xᵀ(H+E)x + g_effᵀx s.t. the
// active sides hold with equality:
// x = J1 R⁻ᵀb − J2 J2ᵀg_eff, u = R⁻¹(R⁻ᵀb + J1ᵀg_eff). jt_g, rt_b: scratch (n).
void ComputePrimalDual(Wset& w, const ProblemData& p, const Eigen::VectorXd& g_eff,
                       Eigen::VectorXd& x, Eigen::VectorXd& jt_g, Eigen::VectorXd& rt_b) {
  const int q = w.q, n = p.n();
  jt_g.noalias() = w.j.transpose() * g_eff;
  for (int k = 0; k < q; ++k) rt_b(k) = -w.w_side[k] * BoundOf(p, w.w_row[k], w.w_side[k]);
  SolveUpperTransposed(w.r, q, rt_b);
  x.setZero();  // (a negated product would evaluate into a temporary)
  x.noalias() -= w.j.rightCols(n - q) * jt_g.tail(n - q);
  if (q > 0) x.noalias() += w.j.leftCols(q) * rt_b.head(q);
  w.w_u.head(q) = rt_b.head(q) + jt_g.head(q);
  SolveUpper(w.r, q, w.w_u);
}

// ComputePrimalDual into v.x from v.g_eff.
void ComputePrimalDual(Wset& w, const ProblemData& p, ActiveSetVectors& v) {
  ComputePrimalDual(w, p, v.g_eff, v.x, v.jt_g, v.rt_b);
}

// Picks the next row to add at the iterate x: an equality row not yet active,
// else the most violated inequality (violation / ‖a_i‖). Returns −1 when none
// is violated. ax: scratch (m).
int SelectRow(const Wset& w, const ProblemData& p, const QpSettings& settings,
              const Eigen::VectorXd& x, Eigen::VectorXd& ax, int& side) {
  ax.noalias() = p.at.transpose() * x;
  for (int i = 0; i < p.m(); ++i) {
    if (w.slot_of_row[i] < 0 && !w.redundant[i] && IsEquality(p, i)) {
      side = ax(i) >= p.u(i) ? 1 : -1;
      return i;
    }
  }
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < p.m(); ++i) {
    if (w.slot_of_row[i] >= 0 || w.redundant[i]) continue;
    const double a_x = ax(i);
    int s = 0;
    double violation = 0.0;
    if (p.l(i) - a_x > violation) {
      violation = p.l(i) - a_x;
      s = -1;
    }
    if (a_x - p.u(i) > violation) {
      violation = a_x - p.u(i);
      s = 1;
    }
    if (s == 0 || violation <= ViolationTol(settings, a_x, BoundOf(p, i, s))) continue;
    const double score = p.row_norm(i) > 0.0 ? violation / p.row_norm(i) : kInf;
    if (score > best_score) {
      best_score = score;
      best = i;
      side = s;
    }
  }
  return best;
}

// Drops active inequalities with negative multipliers until (x, u) is dual
// feasible (needed after a warm start with new data). Writes v.x, w.w_u.
bool RestoreDualFeasibility(Wset& w, const ProblemData& p, int max_iterations, ActiveSetVectors& v,
                            int& iterations) {
  for (;;) {
    ComputePrimalDual(w, p, v);
    int worst = -1;
    double worst_u = 0.0;
    for (int k = 0; k < w.q; ++k) {
      if (!IsEquality(p, w.w_row[k]) && w.w_u(k) < worst_u) {
        worst_u = w.w_u(k);
        worst = k;
      }
    }
    if (worst < 0) return true;
    if (iterations >= max_iterations) return false;
    Drop(w, worst);
    ++iterations;
  }
}

// Farkas certificate of the GI breakdown n_row = N r (r = dual_dir, r_k ≤ 0 on
// inequalities) into dy (m): δy_row = side, δy_k = −side_k·r_k.
bool CertifyInfeasible(const Wset& w, const ProblemData& p, double tol, int row, int side,
                       const Eigen::VectorXd& dual_dir, Eigen::VectorXd& dy,
                       KktProducts& products) {
  dy.setZero();
  dy(row) = side;
  for (int k = 0; k < w.q; ++k) dy(w.w_row[k]) -= w.w_side[k] * dual_dir(k);
  return IsInfeasibilityCertificate(p, tol, dy, products);
}

// Adds (row, side) by primal, partial and dual steps (GI 1983, steps 2a–2c):
// moves the iterate x and w.w_u; on kInfeasible dy (m) holds the certificate.
// Scratch (n each): jt_normal, dual_dir, primal_dir.
struct AddRowScratch {
  Eigen::VectorXd& jt_normal;
  Eigen::VectorXd& dual_dir;
  Eigen::VectorXd& primal_dir;
};
GiResult AddRow(Wset& w, const ProblemData& p, const QpSettings& settings, int row, int side,
                Eigen::VectorXd& x, const AddRowScratch& scratch, Eigen::VectorXd& dy,
                KktProducts& products, int& iterations) {
  const int n = p.n();
  const double bound = BoundOf(p, row, side);
  const bool equality = IsEquality(p, row);
  Eigen::VectorXd& d = scratch.jt_normal;
  Eigen::VectorXd& r = scratch.dual_dir;
  Eigen::VectorXd& z = scratch.primal_dir;
  double u_p = 0.0;
  for (;;) {
    if (iterations >= settings.max_iterations) return GiResult::kMaxIterations;
    const int q = w.q;
    NormalProduct(w.j, p, row, side, d);
    r.head(q) = d.head(q);
    SolveUpper(w.r, q, r);
    const bool dependent = Dependent(d, q);
    const double slack = Slack(bound, p.at.col(row).dot(x), side);

    // Blocking active inequality of the dual step: min u_k / r_k over r_k > 0.
    double t1 = kInf;
    int block = -1;
    const double r_max = q > 0 ? r.head(q).cwiseAbs().maxCoeff() : 0.0;
    for (int k = 0; k < q; ++k) {
      if (IsEquality(p, w.w_row[k]) || r(k) <= kBlockingTol * r_max) continue;
      const double ratio = w.w_u(k) / r(k);
      if (ratio < t1) {
        t1 = ratio;
        block = k;
      }
    }
    if (dependent) {
      if (equality && std::abs(slack) <= ViolationTol(settings, bound - side * slack, bound)) {
        w.redundant[row] = 1;  // consistent and dependent: skipped, multiplier 0
        return GiResult::kOptimal;
      }
      if (block >= 0) {  // dual step only: x stays, drop the blocking row
        w.w_u.head(q) -= t1 * r.head(q);
        u_p += t1;
        w.w_u(block) = 0.0;
        Drop(w, block);
        ++iterations;
        continue;
      }
      if (CertifyInfeasible(w, p, settings.infeasibility_tol, row, side, r, dy, products)) {
        return GiResult::kInfeasible;
      }
      if (q >= n || d.tail(n - q).squaredNorm() == 0.0) return GiResult::kNumerical;
      // Not certified: treat the (nearly dependent) row as independent.
    }
    // Primal step along z = J2 J2ᵀn.
    z.noalias() = w.j.rightCols(n - q) * d.tail(n - q);
    const double curvature = d.tail(n - q).squaredNorm();
    const double t2 = std::max(0.0, -slack / curvature);
    if (t2 <= t1) {
      x += t2 * z;
      w.w_u.head(q) -= t2 * r.head(q);
      Append(w, d, row, side, u_p + t2);
      ++iterations;
      return GiResult::kOptimal;
    }
    x += t1 * z;
    w.w_u.head(q) -= t1 * r.head(q);
    u_p += t1;
    w.w_u(block) = 0.0;
    Drop(w, block);
    ++iterations;
  }
}

// One Goldfarb–Idnani solve of min ½xᵀ(H+E)x + g_effᵀx s.t. l ≤ Ax ≤ u from
// the current working set: reads v.g_eff, leaves the solution in v.x, w.w_u
// (dy: the certificate on kInfeasible).
GiResult RunGi(Wset& w, const ProblemData& p, const QpSettings& settings, ActiveSetVectors& v,
               Eigen::VectorXd& dy, KktProducts& products, int& iterations) {
  std::fill(w.redundant.begin(), w.redundant.end(), std::int8_t{0});
  if (!RestoreDualFeasibility(w, p, settings.max_iterations, v, iterations)) {
    return GiResult::kMaxIterations;
  }
  const AddRowScratch scratch{v.jt_normal, v.dual_dir, v.primal_dir};
  for (;;) {
    int side = 0;
    const int row = SelectRow(w, p, settings, v.x, v.ax, side);
    if (row < 0) break;
    const GiResult res = AddRow(w, p, settings, row, side, v.x, scratch, dy, products, iterations);
    if (res != GiResult::kOptimal) return res;
    if (!v.x.allFinite()) return GiResult::kNumerical;
  }
  ComputePrimalDual(w, p, v);  // clean (x, u) of the final active set
  return v.x.allFinite() && w.w_u.head(w.q).allFinite() ? GiResult::kOptimal : GiResult::kNumerical;
}

// y (m) of the working set's multipliers: y_i = side·u on active rows, else 0.
void ActiveSetToY(const Wset& w, Eigen::VectorXd& y) {
  y.setZero();
  for (int k = 0; k < w.q; ++k) y(w.w_row[k]) = w.w_side[k] * w.w_u(k);
}

// g_eff = g − e∘centre (g where the factor has no proximal diagonal).
void SetEffectiveGradient(const ProblemData& p, const HessianFactor& f, ActiveSetVectors& v) {
  v.g_eff = p.g;
  if (f.has_prox) v.g_eff -= f.e.cwiseProduct(v.centre);
}

// Proximal outer iterations (one when E = 0) of GI solves from the current
// working set, starting at the centre v.centre; returns the status, with v.x,
// y (m) the last iterate (y: the certificate on kPrimalInfeasible) and
// v.outer_step the recession direction when `diverged`.
QpStatus RunOuter(Ws& ws, Eigen::VectorXd& y, int& iterations, int& outer_iterations, KktCheck& kkt,
                  bool& diverged) {
  const ProblemData& p = ws.problem;
  const HessianFactor& f = ws.factor;
  const QpSettings& settings = ws.settings;
  Wset& w = ws.active_set;
  ActiveSetVectors& v = ws.gi;
  QpStatus status = QpStatus::kNumericalFailure;
  for (int outer = 1;; ++outer) {
    outer_iterations = outer;
    SetEffectiveGradient(p, f, v);
    const GiResult res = RunGi(w, p, settings, v, y, ws.products, iterations);
    if (res == GiResult::kInfeasible) {
      status = QpStatus::kPrimalInfeasible;  // y holds the certificate
      break;
    }
    if (res == GiResult::kMaxIterations) {
      status = QpStatus::kMaxIterations;
      ActiveSetToY(w, y);
      break;
    }
    if (res == GiResult::kNumerical) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    ActiveSetToY(w, y);
    kkt = EvaluateKkt(p, settings, v.x, y, ws.products);
    if (kkt.Ok()) {
      status = QpStatus::kSolved;
      break;
    }
    if (!f.has_prox || !kkt.finite) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    v.outer_step = v.x - v.centre;
    if (outer >= 2 &&
        IsUnboundedDirection(p, settings.infeasibility_tol, v.outer_step, ws.products)) {
      status = QpStatus::kDualInfeasible;
      diverged = true;
      break;
    }
    if (outer >= settings.max_outer_iterations) {
      status = QpStatus::kMaxIterations;
      break;
    }
    v.centre = v.x;
  }

  return status;
}

// True when the working set carried over from the previous solve is mostly
// wrong for the new data: more than half of its inequalities have negative
// multipliers at the new gradient and bounds (e.g. a receding horizon moved
// the constraints). Dropping them one by one would cost more than starting
// from the empty set, which is free: any J = L⁻ᵀQ serves q = 0.
bool CarriedSetIsPoor(Wset& w, const ProblemData& p, const HessianFactor& f, ActiveSetVectors& v) {
  if (w.q == 0) return false;
  SetEffectiveGradient(p, f, v);
  ComputePrimalDual(w, p, v);
  int inequalities = 0, negative = 0;
  for (int k = 0; k < w.q; ++k) {
    if (IsEquality(p, w.w_row[k])) continue;
    ++inequalities;
    negative += w.w_u(k) < 0.0;
  }
  return 2 * negative > inequalities;
}

}  // namespace

void ClearActiveSet(Wset& w) noexcept {
  for (int k = 0; k < w.q; ++k) w.slot_of_row[w.w_row[k]] = -1;
  w.q = 0;
  w.jr_valid = false;
}

QpSummary SolveActiveSet(Ws& ws) noexcept {
  QpSummary summary;
  const ProblemData& p = ws.problem;
  const HessianFactor& f = ws.factor;
  Wset& w = ws.active_set;
  ActiveSetVectors& v = ws.gi;
  FMPC_DEMAND(f.valid && !f.nonconvex);
  if (!ws.settings.warm_start && !ws.warm_pending) ClearActiveSet(w);
  const bool warm_x = ws.have_solution && (ws.settings.warm_start || ws.warm_pending);
  const bool carried = !ws.warm_pending;  // the working set of the previous solve
  ws.warm_pending = false;
  if (w.updates > kRefreshUpdates) w.jr_valid = false;
  int iterations = 0;
  KktCheck kkt;
  QpStatus status = QpStatus::kNumericalFailure;
  bool diverged = false;
  // A second attempt from freshly rebuilt factors when the first ends without
  // meeting the tolerances on factors carried over from earlier solves.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const bool fresh = !w.jr_valid;
    if (fresh) {
      RebuildFactor(w, p, f.j0, v.jt_normal);
    } else {
      for (int k = w.q - 1; k >= 0; --k) {  // sides whose bound was removed
        if (!std::isfinite(BoundOf(p, w.w_row[k], w.w_side[k]))) Drop(w, k);
      }
    }
    if (warm_x) {
      v.centre = ws.x;
    } else {
      v.centre.setZero();
    }
    if (attempt == 0 && carried && CarriedSetIsPoor(w, p, f, v)) {
      for (int k = 0; k < w.q; ++k) w.slot_of_row[w.w_row[k]] = -1;
      w.q = 0;
    }
    status = RunOuter(ws, ws.y, iterations, summary.outer_iterations, kkt, diverged);
    if (status != QpStatus::kNumericalFailure || fresh) break;
    w.jr_valid = false;
  }

  summary.status = status;
  summary.iterations = iterations;
  if (status == QpStatus::kNumericalFailure) ClearActiveSet(w);
  if (diverged) {
    ws.x = v.outer_step / v.outer_step.lpNorm<Eigen::Infinity>();
  } else if (v.x.allFinite()) {
    ws.x = v.x;
  } else {
    ws.x.setZero();
  }
  if (!ws.y.allFinite()) ws.y.setZero();
  if (status != QpStatus::kSolved) kkt = EvaluateKkt(p, ws.settings, ws.x, ws.y, ws.products);
  std::fill(ws.active.begin(), ws.active.end(), std::int8_t{0});
  for (int k = 0; k < w.q; ++k) ws.active[w.w_row[k]] = w.w_side[k];
  summary.active_constraints = w.q;
  summary.objective = kkt.finite ? kkt.objective : 0.0;
  summary.primal_residual = kkt.primal;
  summary.dual_residual = kkt.dual;
  summary.complementarity = kkt.complementarity;
  ws.have_solution = status != QpStatus::kNumericalFailure;
  return summary;
}

}  // namespace fmpc::qp::internal
