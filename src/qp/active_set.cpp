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

// n is treated as linearly dependent on the active normals when the part of
// Jᵀn outside the active range is this small relative to ‖Jᵀn‖.
constexpr double kDependenceTol = 1e-11;
// Entries of r = R⁻¹J1ᵀn up to this fraction of ‖r‖∞ do not block a step.
constexpr double kBlockingTol = 1e-13;
// Additions in one GI run after which the final (x, u) is recomputed (RunGi).
constexpr int kCleanAfterChanges = 8;
// J and R are rebuilt from L⁻ᵀ after this many Givens updates (warm starts
// carry them over solves; round-off in the rotations accumulates otherwise).
constexpr int kRefreshUpdates = 200;
// Every this many proximal outer iterations without convergence the weights
// of the variables without curvature are lowered (LowerProxWeights). No QP of
// the shipped scenarios reaches it (docs/qp.md §3).
constexpr int kLowerProxEvery = 10;
// A solve from a non-empty working set (carried over or given) that needs more
// than this many changes per variable and row restarts from the empty set:
// the dual method cycled from sets carried over in the campaign, where the
// same QPs solved cold take 69–93 changes for n + m = 194 and 227
// (docs/reliability.md). It restarts too when its outer iterations reach a
// fixed point that misses the tolerances (RunOuter's `stalled`).
constexpr int kWarmChangesPerRow = 2;

using GiResult = InnerResult;

// jt_normal = Jᵀn for n = −side·a_row (a simple bound a_ij·x_j: a row of J, O(n)).
void NormalProduct(const Matrix& j, const ProblemData& p, int row, int side, Vector& jt_normal) {
  const int var = p.bound_var[row];
  if (var >= 0) {
    jt_normal = (-side * p.bound_coef(row)) * j.row(var).transpose();
    return;
  }
  jt_normal.noalias() = j.transpose() * p.at.col(row);
  if (side > 0) jt_normal = -jt_normal;
}

// n (given by jt_normal = Jᵀn) is dependent on the q active normals.
// The test is ‖tail‖ ≤ tol·‖all‖ on the square roots of norm(); the squares
// decide it without them unless they are within a relative 1e-6 of the
// threshold (far beyond the round-off of the square roots), where the exact
// test runs: the same decision, two square roots fewer per addition.
bool Dependent(const Vector& jt_normal, int q) {
  const int n = static_cast<int>(jt_normal.size());
  if (q >= n) return true;
  const double tail_sq = jt_normal.tail(n - q).squaredNorm();
  const double limit_sq = kDependenceTol * kDependenceTol * jt_normal.squaredNorm();
  constexpr double kMargin = 1e-6;
  constexpr double kTiny = 1e-250;  // below it the squares may have lost precision
  if (limit_sq > kTiny && std::isfinite(limit_sq) && std::isfinite(tail_sq)) {
    if (tail_sq > limit_sq * (1.0 + kMargin)) return false;
    if (tail_sq < limit_sq * (1.0 - kMargin)) return true;
  }
  return std::sqrt(tail_sq) <= kDependenceTol * std::sqrt(jt_normal.squaredNorm());
}

// A Givens rotation (c, s) with c·a + s·b = rho, c·b − s·a = 0: one division
// and one square root, scaled by the larger of |a|, |b| so that neither a², b²
// can overflow or underflow (no std::hypot; LAPACK's dlartg idea).
struct Givens {
  double c, s, rho;
};
Givens MakeGivens(double a, double b) {
  if (std::abs(b) > std::abs(a)) {
    const double t = a / b, root = std::sqrt(1.0 + t * t);
    const double s = std::copysign(1.0 / root, b);
    return {s * t, s, std::abs(b) * root};
  }
  const double t = b / a, root = std::sqrt(1.0 + t * t);
  const double c = std::copysign(1.0 / root, a);
  return {c, c * t, std::abs(a) * root};
}

// Columns a, b of m ← (c·a + s·b, c·b − s·a).
void RotateColumns(Matrix& mat, Eigen::Index a, Eigen::Index b, double c, double s) {
  double* x = mat.col(a).data();
  double* y = mat.col(b).data();
  for (Eigen::Index i = 0; i < mat.rows(); ++i) {
    const double xi = x[i], yi = y[i];
    x[i] = c * xi + s * yi;
    y[i] = c * yi - s * xi;
  }
}

// Two adjacent rotations of a descending chain in one sweep over the rows:
// `first` of columns (p, p + 1), then `second` of columns (p − 1, p), each as
// RotateColumns would apply it (the same operations on every entry), with
// three column reads and writes instead of four.
void RotateColumnPair(Matrix& mat, Eigen::Index p, const Givens& first, const Givens& second) {
  double* x0 = mat.col(p - 1).data();
  double* x = mat.col(p).data();
  double* y = mat.col(p + 1).data();
  const double c1 = first.c, s1 = first.s, c0 = second.c, s0 = second.s;
  for (Eigen::Index i = 0; i < mat.rows(); ++i) {
    const double a = x[i], b = y[i], a0 = x0[i];
    y[i] = c1 * b - s1 * a;
    const double a1 = c1 * a + s1 * b;  // column p after `first`
    x0[i] = c0 * a0 + s0 * a1;
    x[i] = c0 * a1 - s0 * a0;
  }
}

// v ← R⁻¹v on the leading q entries (R upper triangular), column-oriented
// back substitution (plain loops: q is small and each step is short).
void SolveUpper(const Matrix& r, int q, Vector& v) {
  double* const x = v.data();
  for (int k = q - 1; k >= 0; --k) {
    const double* const col = r.col(k).data();
    const double xk = x[k] / col[k];
    x[k] = xk;
    for (int i = 0; i < k; ++i) x[i] -= xk * col[i];
  }
}

// v ← R⁻ᵀv on the leading q entries.
void SolveUpperTransposed(const Matrix& r, int q, Vector& v) {
  for (int k = 0; k < q; ++k) {
    if (k > 0) v(k) -= r.col(k).head(k).dot(v.head(k));
    v(k) /= r(k, k);
  }
}

// Appends (row, side) with multiplier u_value; jt_normal must hold Jᵀn of
// the side (it is rotated to [R's new column; 0] on the way).
void Append(Wset& w, Vector& jt_normal, int row, int side, double u_value) {
  const int q = w.q;
  Vector& d = jt_normal;
  // Rotation k (of columns k − 1, k) zeroes d(k). It depends on d only, so
  // it is held until the next one: two adjacent ones share a sweep of J.
  int held_at = -1;  // first column of the held rotation, or −1
  Givens held{};
  for (int k = static_cast<int>(d.size()) - 1; k > q; --k) {
    const double b = d(k);
    if (b == 0.0) continue;
    const Givens rot = MakeGivens(d(k - 1), b);
    d(k - 1) = rot.rho;
    d(k) = 0.0;
    if (held_at == k) {
      RotateColumnPair(w.j, k, held, rot);
      held_at = -1;
      continue;
    }
    if (held_at >= 0) RotateColumns(w.j, held_at, held_at + 1, held.c, held.s);
    held = rot;
    held_at = k - 1;
  }
  if (held_at >= 0) RotateColumns(w.j, held_at, held_at + 1, held.c, held.s);
  w.r.col(q).head(q + 1) = d.head(q + 1);
  w.PushSlot(row, side, u_value);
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
      const Givens rot = MakeGivens(a, b);
      const double cs = rot.c, sn = rot.s;
      w.r(c, c) = rot.rho;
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

// J = L⁻ᵀ (Q = I) when J is not current for the factor; only while q = 0
// (any J = L⁻ᵀQ serves the empty set). Formed when the first constraint
// enters: a solve with no active constraint never needs it.
void EnsureJ(Wset& w, const HessianFactor& f) {
  if (w.j_current) return;
  FMPC_DEMAND(w.q == 0);
  f.InverseTranspose(w.j);
  w.j_current = true;
  w.updates = 0;
}

// The active set re-added in order (dependent or unbounded sides skipped) from
// q = 0 on J (formed as L⁻ᵀ by EnsureJ unless still current; not at all when
// the set is empty). jt_normal: scratch (n).
void RebuildFactor(Wset& w, const ProblemData& p, const HessianFactor& f, Vector& jt_normal) {
  const int old_q = w.q;
  for (int k = 0; k < old_q; ++k) w.slot_of_row[w.w_row[k]] = -1;
  w.q = 0;
  if (old_q > 0) EnsureJ(w, f);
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
}

// Multipliers w.w_u (leading q > 0) of min ½xᵀ(H+E)x + g_effᵀx s.t. the
// active sides hold with equality: u = R⁻¹(R⁻ᵀb + J1ᵀg_eff), O(nq + q²);
// leaves rt_b = R⁻ᵀb and jt_g.head(q) = J1ᵀg_eff. jt_g, rt_b: scratch (n).
void ComputeMultipliers(Wset& w, const ProblemData& p, const Vector& g_eff, Vector& jt_g,
                        Vector& rt_b) {
  const int q = w.q;
  jt_g.head(q).noalias() = w.j.leftCols(q).transpose() * g_eff;
  for (int k = 0; k < q; ++k) rt_b(k) = -w.w_side[k] * BoundOf(p, w.w_row[k], w.w_side[k]);
  SolveUpperTransposed(w.r, q, rt_b);
  w.w_u.head(q) = rt_b.head(q) + jt_g.head(q);
  SolveUpper(w.r, q, w.w_u);
}

// The solution x (n) of that problem after ComputeMultipliers:
// x = J1 R⁻ᵀb − J2 J2ᵀg_eff, O(n²).
void ComputePrimal(Wset& w, const ProblemData& p, const Vector& g_eff, Vector& x, Vector& jt_g,
                   const Vector& rt_b) {
  const int q = w.q, n = p.n();
  jt_g.tail(n - q).noalias() = w.j.rightCols(n - q).transpose() * g_eff;
  x.noalias() = w.j.leftCols(q) * rt_b.head(q);
  x.noalias() -= w.j.rightCols(n - q) * jt_g.tail(n - q);
}

// x and w.w_u (ComputeMultipliers, ComputePrimal) into v.x from v.g_eff; with
// q = 0, x = −(L Lᵀ)⁻¹g_eff by two triangular solves (no J).
void ComputePrimalDual(Wset& w, const ProblemData& p, const HessianFactor& f, ActiveSetVectors& v) {
  if (w.q == 0) {
    v.x = -v.g_eff;
    f.Solve(v.x);
    return;
  }
  ComputeMultipliers(w, p, v.g_eff, v.jt_g, v.rt_b);
  ComputePrimal(w, p, v.g_eff, v.x, v.jt_g, v.rt_b);
}

}  // namespace

// Picks the next row to add at the iterate x: an equality row not yet active,
// else the most violated inequality (violation / ‖a_i‖). Returns −1 when none
// is violated. ax: scratch (m).
int SelectRow(const Wset& w, const ProblemData& p, const QpSettings& settings, const Vector& x,
              Vector& ax, int& side) noexcept {
  p.Multiply(x, ax);
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < p.m(); ++i) {  // one pass: the first inactive equality wins outright
    if (w.slot_of_row[i] >= 0 || w.redundant[i]) continue;
    const double a_x = ax(i);
    if (IsEquality(p, i)) {
      side = a_x >= p.u(i) ? 1 : -1;
      return i;
    }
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

// True when the working set carried over from the previous solve is mostly
// wrong for the new data: more than half of its inequalities have negative
// multipliers (w.w_u, just computed) at the new gradient and bounds (e.g. a
// receding horizon moved the constraints). Dropping them one by one would cost
// more than starting from the empty set, which is free: any J = L⁻ᵀQ serves q = 0.
bool CarriedSetIsPoor(const Wset& w, const ProblemData& p, const Vector& lambda) noexcept {
  int inequalities = 0, negative = 0;
  for (int k = 0; k < w.q; ++k) {
    if (IsEquality(p, w.w_row[k])) continue;
    ++inequalities;
    negative += lambda(k) < 0.0;
  }
  return 2 * negative > inequalities;
}

namespace {

// Solution of the working set (ComputePrimalDual), then: when discard_if_poor
// and the set is poor (CarriedSetIsPoor), the empty set; else active
// inequalities with negative multipliers dropped until (x, u) is dual
// feasible (needed after a warm start with new data). Writes v.x, w.w_u.
bool RestoreDualFeasibility(Wset& w, const ProblemData& p, const HessianFactor& f,
                            int max_iterations, bool discard_if_poor, ActiveSetVectors& v,
                            int& iterations) {
  if (discard_if_poor && w.q > 0) {
    // The multipliers decide (O(nq)); x only for a set that is kept.
    ComputeMultipliers(w, p, v.g_eff, v.jt_g, v.rt_b);
    if (CarriedSetIsPoor(w, p, w.w_u)) {
      for (int k = 0; k < w.q; ++k) w.slot_of_row[w.w_row[k]] = -1;
      w.q = 0;
      ComputePrimalDual(w, p, f, v);
    } else {
      ComputePrimal(w, p, v.g_eff, v.x, v.jt_g, v.rt_b);
    }
  } else {
    ComputePrimalDual(w, p, f, v);
  }
  for (;;) {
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
    ComputePrimalDual(w, p, f, v);
  }
}

// Farkas certificate of the GI breakdown n_row = N r (r = dual_dir, r_k ≤ 0 on
// inequalities) into dy (m): δy_row = side, δy_k = −side_k·r_k.
bool CertifyInfeasible(const Wset& w, const ProblemData& p, double tol, int row, int side,
                       const Vector& dual_dir, Vector& dy, KktProducts& products) {
  dy.setZero();
  dy(row) = side;
  for (int k = 0; k < w.q; ++k) dy(w.w_row[k]) -= w.w_side[k] * dual_dir(k);
  return IsInfeasibilityCertificate(p, tol, dy, products);
}

// Slot of the blocking active inequality of a step along r (min u_k / r_k
// over r_k > threshold), −1 if none; t1 ← the ratio.
int BlockingSlot(const Wset& w, const ProblemData& p, const Vector& r, double threshold,
                 double& t1) {
  int block = -1;
  t1 = kInf;
  for (int k = 0; k < w.q; ++k) {
    if (IsEquality(p, w.w_row[k]) || r(k) <= threshold) continue;
    const double ratio = w.w_u(k) / r(k);
    if (ratio < t1) {
      t1 = ratio;
      block = k;
    }
  }
  return block;
}

// z (n) ← J2·d2 (J2 = the last n − q columns of J, d2 = d's last n − q
// entries). For n ≤ kSmallKernelN (fewer than the 128 columns Eigen's column-major
// kernel takes in one block) the kernel sums each entry from 0 over the
// columns in order and adds it to the zeroed z: the loop does the same
// operations (identical round-off) without the call.
void PrimalDirection(const Matrix& j, int q, const Vector& d, Vector& z) {
  const Eigen::Index n = j.rows();
  if (n > kSmallKernelN) {  // Eigen's kernel keeps blocks of z in registers
    z.noalias() = j.rightCols(n - q) * d.tail(n - q);
    return;
  }
  z.setZero();
  for (Eigen::Index c = q; c < n; ++c) {
    const double dc = d(c);
    const double* const col = j.col(c).data();
    for (Eigen::Index i = 0; i < n; ++i) z(i) += col[i] * dc;
  }
}

// Adds (row, side) by primal, partial and dual steps (GI 1983, steps 2a–2c):
// moves the iterate x and w.w_u; on kInfeasible dy (m) holds the certificate.
// Scratch (n each): jt_normal, dual_dir, primal_dir.
struct AddRowScratch {
  const Vector& ax;  // A·x at the start of the addition (SelectRow), read only
  Vector& jt_normal;
  Vector& dual_dir;
  Vector& primal_dir;
};
GiResult AddRow(Wset& w, const ProblemData& p, const HessianFactor& f, const QpSettings& settings,
                int row, int side, Vector& x, const AddRowScratch& scratch, Vector& dy,
                KktProducts& products, int cap, int& iterations) {
  const int n = p.n();
  const double bound = BoundOf(p, row, side);
  const bool equality = IsEquality(p, row);
  Vector& d = scratch.jt_normal;
  Vector& r = scratch.dual_dir;
  Vector& z = scratch.primal_dir;
  double u_p = 0.0;
  for (;;) {
    if (iterations >= cap) return GiResult::kMaxIterations;
    const int q = w.q;
    EnsureJ(w, f);
    NormalProduct(w.j, p, row, side, d);
    r.head(q) = d.head(q);
    SolveUpper(w.r, q, r);
    const bool dependent = Dependent(d, q);
    const double slack = Slack(bound, p.RowDot(row, x), side);

    // Blocking active inequality of the dual step: min u_k / r_k over r_k > 0.
    const double r_max = q > 0 ? r.head(q).cwiseAbs().maxCoeff() : 0.0;
    double t1 = kInf;
    int block = BlockingSlot(w, p, r, kBlockingTol * r_max, t1);
    if (dependent) {
      if (equality && std::abs(slack) <= ViolationTol(settings, bound - side * slack, bound)) {
        w.redundant[row] = 1;  // consistent and dependent: skipped, multiplier 0
        return GiResult::kOptimal;
      }
      const double primal_tol =
          settings.eps_abs + settings.eps_rel * scratch.ax.lpNorm<Eigen::Infinity>();
      if (std::abs(slack) <= kViolationFraction * primal_tol) {
        // Dependent and violated only within a tenth of the primal tolerance of
        // §2 (round-off at a degenerate vertex): skipped. Dropping active rows
        // for it, or a primal step along the tiny J2ᵀn, would chase round-off.
        // The final KKT test covers the row.
        w.redundant[row] = 1;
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
    PrimalDirection(w.j, q, d, z);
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
// On kOptimal v.ax = A·v.x (the last SelectRow). After kCleanAfterChanges or
// more additions the final (x, u) is recomputed from the factors once (no
// drift of the incremental steps; O(n² + nm), the order of one change) and
// checked again; after fewer, the incremental (x, u) is kept. cap: on the
// changes counted in iterations (kMaxIterations).
GiResult RunGi(Wset& w, const ProblemData& p, const HessianFactor& f, const QpSettings& settings,
               bool discard_if_poor, ActiveSetVectors& v, Vector& dy, KktProducts& products,
               int cap, int& iterations) {
  std::fill(w.redundant.begin(), w.redundant.end(), std::int8_t{0});
  if (!RestoreDualFeasibility(w, p, f, cap, discard_if_poor, v, iterations)) {
    return GiResult::kMaxIterations;
  }
  const AddRowScratch scratch{v.ax, v.jt_normal, v.dual_dir, v.primal_dir};
  bool clean = true;  // v.x, w.w_u are accurate enough for the current set
  int changes = 0;    // additions in this run
  for (;;) {
    int side = 0;
    const int row = SelectRow(w, p, settings, v.x, v.ax, side);
    if (row < 0) {
      if (clean) break;
      ComputePrimalDual(w, p, f, v);
      clean = true;
      continue;
    }
    const GiResult res =
        AddRow(w, p, f, settings, row, side, v.x, scratch, dy, products, cap, iterations);
    if (res != GiResult::kOptimal) return res;
    if (!Finite(v.x)) return GiResult::kNumerical;
    clean = ++changes < kCleanAfterChanges;
  }
  return Finite(v.x) && FiniteHead(w.w_u, w.q) ? GiResult::kOptimal : GiResult::kNumerical;
}

// y (m) of the working set's multipliers: y_i = side·u on active rows, else 0.
void ActiveSetToY(const Wset& w, Vector& y) {
  y.setZero();
  for (int k = 0; k < w.q; ++k) y(w.w_row[k]) = w.w_side[k] * w.w_u(k);
}

// g_eff = g − e∘centre (g where the factor has no proximal diagonal).
void SetEffectiveGradient(const ProblemData& p, const HessianFactor& f, ActiveSetVectors& v) {
  v.g_eff = p.g;
  if (f.has_prox) v.g_eff -= f.e.cwiseProduct(v.centre);
}

// The termination test of docs/qp.md §2 at the cost of the working set, at
// (v.x, y) of a GI solve that ended kOptimal (v.ax = A·v.x): the primal
// residual from v.ax (O(m)); complementarity and signs on the q active rows;
// stationarity by construction of the GI solution of the proximal subproblem,
// (H + E)x + g − E·centre + Aᵀy = 0, so Hx + g + Aᵀy = −E(x − centre) (O(n),
// zero when E = 0). ‖Aᵀy‖ is summed over the active rows only when E ≠ 0.
// xᵀHx = −gᵀx − Σ y_i a_iᵀx − xᵀE(x − centre) gives the objective.
KktCheck WorkingSetKkt(const Wset& w, const ProblemData& p, const HessianFactor& f,
                       const QpSettings& s, ActiveSetVectors& v, const Vector& y) {
  KktCheck k;
  k.finite = Finite(v.x) && FiniteHead(w.w_u, w.q);
  if (!k.finite) return k;
  double ax_norm = 0.0, proj_norm = 0.0;
  for (int i = 0; i < p.m(); ++i) {
    const double a = v.ax(i), proj = std::clamp(a, p.l(i), p.u(i));
    k.primal = std::max(k.primal, std::abs(a - proj));
    ax_norm = std::max(ax_norm, std::abs(a));
    proj_norm = std::max(proj_norm, std::abs(proj));
  }
  k.primal_tol = s.eps_abs + s.eps_rel * std::max(ax_norm, proj_norm);
  double y_ax = 0.0, y_dot_ax = 0.0;
  for (int slot = 0; slot < w.q; ++slot) {
    const int i = w.w_row[slot];
    const double a = v.ax(i), yi = y(i);
    y_ax += std::abs(yi * a);
    y_dot_ax += yi * a;
    double comp = 0.0;
    if (yi > 0.0) comp = p.u(i) == kInf ? kInf : yi * std::abs(p.u(i) - a);
    if (yi < 0.0) comp = p.l(i) == -kInf ? kInf : -yi * std::abs(a - p.l(i));
    k.complementarity = std::max(k.complementarity, comp);
  }
  double x_prox = 0.0;  // xᵀE(x − centre)
  const double g_norm = p.g.lpNorm<Eigen::Infinity>();
  double scale = g_norm;
  if (f.has_prox) {
    Vector& aty = v.primal_dir;  // scratch: Aᵀy over the active rows
    aty.setZero();
    for (int slot = 0; slot < w.q; ++slot) {
      const int i = w.w_row[slot], j = p.bound_var[i];
      if (j >= 0) {
        aty(j) += p.bound_coef(i) * y(i);
      } else {
        aty += y(i) * p.at.col(i);
      }
    }
    for (int j = 0; j < p.n(); ++j) {
      const double r = f.e(j) * (v.x(j) - v.centre(j));
      k.dual = std::max(k.dual, std::abs(r));
      x_prox += v.x(j) * r;
      const double hx = -p.g(j) - aty(j) - r;
      scale = std::max({scale, std::abs(aty(j)), std::abs(hx)});
    }
  }
  k.dual_tol = s.eps_abs + s.eps_rel * scale;
  const double gx = p.g.dot(v.x);
  const double xhx = -gx - y_dot_ax - x_prox;
  k.objective = 0.5 * xhx + gx;
  k.complementarity_tol = s.eps_abs + s.eps_rel * std::max({std::abs(xhx), std::abs(gx), y_ax});
  k.finite = std::isfinite(k.objective) && std::isfinite(k.primal);
  return k;
}

// The working set's factors on the factor of new proximal weights: J and R
// from L⁻ᵀ (GI), or the dual method's LDLᵀ and cached columns.
void RebuildOnNewWeights(Ws& ws) {
  Wset& w = ws.active_set;
  if (ws.settings.solver == QpSolverKind::kDualActiveSet) {
    ws.dual.ForgetFactor();
    w.jr_valid = false;
    PrepareDual(ws);
    return;
  }
  w.j_current = w.jr_valid = false;
  RebuildFactor(w, ws.problem, ws.factor, ws.gi.jt_normal);
}

// Before the next outer iteration of one that missed the tolerances: the
// weights lowered every kLowerProxEvery iterations, and at once when the
// outer step was exactly zero (a fixed point: the next inner solve has the
// same centre, set and data, so it would repeat this one). True when stalled:
// a zero step and no weight left to lower. Cold, so out of line: RunOuter,
// which the solve inlines with WorkingSetKkt, stays small (inlined, this cost
// the cold HS21 solve 55 more instructions, WorkingSetKkt no longer inlined).
[[gnu::cold]] bool LowerWeightsOrStall(Ws& ws, int outer) {
  const bool fixed_point = ws.gi.outer_step.cwiseAbs().maxCoeff() == 0.0;
  if (!fixed_point && outer % kLowerProxEvery != 0) return false;
  if (ws.factor.LowerProxWeights(ws.problem)) {
    RebuildOnNewWeights(ws);
    return false;
  }
  return fixed_point;
}

// Proximal outer iterations (one when E = 0) of GI solves from the current
// working set, starting at the centre v.centre; returns the status, with v.x,
// y (m) the last iterate (y: the certificate on kPrimalInfeasible) and
// v.outer_step the recession direction when `diverged`.
// discard_if_poor: the first GI solve may discard a poor carried-over set.
// A fixed point that misses the tolerances (LowerWeightsOrStall) ends it with
// kNumericalFailure and `stalled` (the dual method's multipliers of 1e6 on
// nearly dependent rows left a bound of W off by 6e-5 in the campaign,
// docs/reliability.md).
QpStatus RunOuter(Ws& ws, bool discard_if_poor, int& iterations, int& outer_iterations,
                  KktCheck& kkt, bool& diverged, bool& stalled) {
  Vector& y = ws.y;
  const ProblemData& p = ws.problem;
  const HessianFactor& f = ws.factor;
  const QpSettings& settings = ws.settings;
  Wset& w = ws.active_set;
  ActiveSetVectors& v = ws.gi;
  QpStatus status = QpStatus::kNumericalFailure;
  for (int outer = 1;; ++outer) {
    outer_iterations = outer;
    SetEffectiveGradient(p, f, v);
    const bool discard = discard_if_poor && outer == 1;
    const GiResult res =
        ws.settings.solver == QpSolverKind::kDualActiveSet
            ? RunDualInner(ws, discard, y, iterations)
            : RunGi(w, p, f, settings, discard, v, y, ws.products, ws.iteration_cap, iterations);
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
    kkt = settings.full_kkt_check ? EvaluateKkt(p, settings, v.x, y, ws.products)
                                  : WorkingSetKkt(w, p, f, settings, v, y);
    if (kkt.Ok()) {
      status = QpStatus::kSolved;
      break;
    }
    if (!f.has_prox || !kkt.finite) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    v.outer_step = v.x - v.centre;
    if (outer >= 2 && IsUnboundedDirection(p, settings.infeasibility_tol, v.outer_step,
                                           v.x.lpNorm<Eigen::Infinity>(), ws.products)) {
      status = QpStatus::kDualInfeasible;
      diverged = true;
      break;
    }
    if (outer >= settings.max_outer_iterations) {
      status = QpStatus::kMaxIterations;
      break;
    }
    if (LowerWeightsOrStall(ws, outer)) {
      status = QpStatus::kNumericalFailure;
      stalled = true;
      break;
    }
    v.centre = v.x;
  }

  return status;
}

}  // namespace

void ClearActiveSet(Wset& w) noexcept {
  for (int k = 0; k < w.q; ++k) w.slot_of_row[w.w_row[k]] = -1;
  w.q = 0;
  w.jr_valid = w.j_current;  // q = 0: R is empty, any current J serves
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
  const bool dual = ws.settings.solver == QpSolverKind::kDualActiveSet;
  if (!dual && w.updates > kRefreshUpdates) w.j_current = w.jr_valid = false;
  int iterations = 0;
  KktCheck kkt;
  QpStatus status = QpStatus::kNumericalFailure;
  bool diverged = false;
  // From a non-empty working set, a lower cap first (kWarmChangesPerRow);
  // reached, or the outer iterations stalled, the solve starts again from the
  // empty set with the rest of the cap. And a second attempt from freshly
  // rebuilt factors when one ends without meeting the tolerances on factors
  // carried over from earlier solves.
  const int cap = ws.settings.max_iterations;
  bool from_set = w.q > 0;
  ws.iteration_cap = from_set ? std::min(cap, kWarmChangesPerRow * (ws.n + ws.m)) : cap;
  bool retried = false;
  for (;;) {
    bool fresh = !w.j_current;  // J formed as L⁻ᵀ in this attempt
    if (dual) {
      fresh = PrepareDual(ws);
    } else if (!w.jr_valid) {
      RebuildFactor(w, p, f, v.jt_normal);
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
    bool stalled = false;
    status = RunOuter(ws, carried && !retried, iterations, summary.outer_iterations, kkt, diverged,
                      stalled);
    if (from_set && (stalled || (status == QpStatus::kMaxIterations &&
                                 iterations >= ws.iteration_cap && ws.iteration_cap < cap))) {
      ClearActiveSet(w);
      ws.iteration_cap = cap;
      from_set = false;
      continue;
    }
    if (status != QpStatus::kNumericalFailure || fresh || retried) break;
    retried = true;
    w.j_current = w.jr_valid = false;
  }

  summary.status = status;
  summary.iterations = iterations;
  if (status == QpStatus::kNumericalFailure) {
    ClearActiveSet(w);
    w.j_current = w.jr_valid = false;
  }
  if (diverged) {
    ws.x = v.outer_step / v.outer_step.lpNorm<Eigen::Infinity>();
  } else if (Finite(v.x)) {
    ws.x = v.x;
  } else {
    ws.x.setZero();
  }
  if (!Finite(ws.y)) ws.y.setZero();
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
