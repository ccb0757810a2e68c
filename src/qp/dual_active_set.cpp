// Dual active-set method with recursive LDLᵀ updates (Arnström, Bemporad,
// Axehill, IEEE TAC 2022: DAQP) on the cached factor L Lᵀ = H + E of
// hessian_factor.cpp; the proximal outer iterations, the warm start and the
// termination test are those of active_set.cpp (RunOuter), which calls
// RunDualInner for each proximal subproblem. docs/qp.md §3.1.
//
// Row i, side s (s = +1: a_iᵀx ≤ u_i, s = −1: a_iᵀx ≥ l_i) is the one-sided
// row nᵀx ≤ b with n = s·a_i, b = s·bound, multiplier λ ≥ 0 (y_i = s·λ, as
// the GI multiplier u of active_set.cpp). With m_k = L⁻¹n_k (columns of
// M_W), v = L⁻¹g_eff and x = −L⁻ᵀ(v + M_W λ), the dual on the working set W
// is  min ½λᵀ(M_WᵀM_W)λ + (b + M_Wᵀv)ᵀλ,  λ ≥ 0 on inequalities; its
// gradient in λ_j is the slack b_j − n_jᵀx.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "workspace.hpp"

namespace fmpc::qp::internal {
namespace {

using Ws = QpSolver::Workspace;
using Wset = ActiveSetState;

// A row is linearly dependent on W when the part of m outside range(M_W) is
// at most this fraction of ‖m‖ (GI's kDependenceTol): new pivot ≤ tol²‖m‖².
constexpr double kDependenceTol = 1e-11;
constexpr double kSingularTol = kDependenceTol * kDependenceTol;
// The new pivot of M_WᵀM_W is the Cholesky (Schur) value ‖m‖² − Σ z_k²/D_k,
// except below this fraction of ‖m‖², where that difference has lost most
// digits to cancellation: there the directly computed ‖r‖² (NewPivot).
constexpr double kCancellation = 1e-8;
// Entries of a direction up to this fraction of its ∞-norm do not block.
constexpr double kBlockingTol = 1e-13;
// The LDLᵀ is rebuilt from scratch after this many updates (round-off of
// the recursive updates accumulates over warm-started solves).
constexpr int kRefreshUpdates = 200;
// Refinement steps on W at the end of an inner solve (RefinementStep), taken
// while a slack of W exceeds this fraction of its primal tolerance (or
// λ_k|s_k| of the complementarity tolerance).
constexpr double kRefineFraction = 1e-3;
constexpr int kMaxRefinements = 3;
// LambdaStar's correction step is skipped when the determinant of the
// column-normalised Gram matrix Ĝ = D_n M_WᵀM_W D_n (D_n = diag(1/‖m_k‖)),
// Π_k D_k/‖m_k‖², is at least this. As trace Ĝ = q, its smallest eigenvalue
// is then ≥ det/e and κ(Ĝ) ≤ e·q/det (≤ 1.7e6 at q = 64): the semi-normal
// equations lose at most ~1e-10 relative, and RefinementStep corrects what
// remains of the slacks. A bound on each ratio D_k/‖m_k‖² alone would not
// bound κ (a chain of columns each at the same angle to the span of the ones
// before grows κ exponentially in q).
constexpr double kSkipCorrection = 1e-4;
// The column cache (DualState::columns) holds n·m doubles; above this many
// (8 MB) it is not kept and every column is formed when it is used.
constexpr std::int64_t kColumnCacheMaxEntries = std::int64_t{1} << 20;

// Up to this n the solves with a lower L are LowerSolve and
// LowerTransposedSolve (measured faster than Eigen's for n = 15–150); above
// it Eigen's blocked solves, except a forward solve from an entry first > 0
// (a bound's column), which is LowerSolve at any n.
constexpr int kBlockedSolveMaxN = 128;
// u = v + M_W λ* is formed afresh after this many incremental updates
// (DualState::u_carried), so that its round-off cannot build up over a long
// run of additions.
constexpr int kMaxCarriedU = 16;
// Up to this n the solves with an upper factor F are plain loops over its
// contiguous columns (Eigen's triangular solve costs its dispatch there);
// above it Eigen's.
constexpr int kLoopSolveMaxN = 32;

// v (n entries at x) ← L⁻¹v for a lower L (column-major), from entry `first`
// (v zero above it), four columns per pass: the 4×4 triangle, then one sweep
// of the entries below subtracting all four columns (one read and write of v
// instead of four; no reduction, so it vectorises). 1.3–1.5× faster than a
// column at a time and than Eigen's solve for n = 15–85 on this machine type.
void LowerSolve(const Matrix& l, double* const x, int n, int first) {
  int k = first;
  for (; k + 3 < n; k += 4) {
    const double* const c0 = l.col(k).data();
    const double* const c1 = l.col(k + 1).data();
    const double* const c2 = l.col(k + 2).data();
    const double* const c3 = l.col(k + 3).data();
    const double x0 = x[k] / c0[k];
    const double x1 = (x[k + 1] - c0[k + 1] * x0) / c1[k + 1];
    const double x2 = (x[k + 2] - c0[k + 2] * x0 - c1[k + 2] * x1) / c2[k + 2];
    const double x3 = (x[k + 3] - c0[k + 3] * x0 - c1[k + 3] * x1 - c2[k + 3] * x2) / c3[k + 3];
    x[k] = x0;
    x[k + 1] = x1;
    x[k + 2] = x2;
    x[k + 3] = x3;
    for (int i = k + 4; i < n; ++i) x[i] -= c0[i] * x0 + c1[i] * x1 + c2[i] * x2 + c3[i] * x3;
  }
  for (; k < n; ++k) {
    const double* const c = l.col(k).data();
    const double xk = x[k] /= c[k];
    for (int i = k + 1; i < n; ++i) x[i] -= xk * c[i];
  }
}

// v ← L⁻¹v (F⁻¹v for an upper factor H = F Fᵀ, HessianFactor::upper: column
// by column up to kLoopSolveMaxN). A lower solve starts at entry `first` when
// v is zero above it (L⁻¹e_j of a simple bound: O((n − j)²/2)).
template <typename Vector>
void ForwardSolve(const HessianFactor& f, Vector&& v, int first = 0) {
  const Matrix& l = f.lower;
  const int n = static_cast<int>(v.size());
  if (f.diagonal) {
    v.array() /= l.diagonal().array();
  } else if (!f.upper && (n <= kBlockedSolveMaxN || first > 0)) {
    LowerSolve(l, v.data(), n, first);
  } else if (n > kLoopSolveMaxN && first == 0) {
    if (f.upper) {
      l.triangularView<Eigen::Upper>().solveInPlace(v);
    } else {
      l.triangularView<Eigen::Lower>().solveInPlace(v);
    }
  } else {  // upper: n ≤ kLoopSolveMaxN, or a bound's column (zero below `first`: skipped)
    for (int k = n - 1; k >= 0; --k) {
      const double vk = v(k) /= l(k, k);
      if (vk != 0.0 && k > 0) v.head(k) -= vk * l.col(k).head(k);
    }
  }
}

// v ← L⁻ᵀv for a lower L (column-major), four entries per pass from the
// bottom: their four dot products with the solved tail share one read of it
// (Lᵀ's rows are L's contiguous columns), then the 4×4 triangle. 1.6–2.0×
// faster than Eigen's triangular solve and than one dot product per entry
// for n = 15–85 on this machine type (1.4× at n = 150).
void LowerTransposedSolve(const Matrix& l, Vector& v) {
  const int n = static_cast<int>(v.size());
  double* const x = v.data();
  int i = n - 1;
  for (; i >= 3; i -= 4) {
    const double* const c0 = l.col(i - 3).data();
    const double* const c1 = l.col(i - 2).data();
    const double* const c2 = l.col(i - 1).data();
    const double* const c3 = l.col(i).data();
    // Pairs of entries as Eigen packets (SSE2, NEON): two partial sums per row.
    using Pair = Eigen::Array2d;
    using PairMap = Eigen::Map<const Pair>;
    Pair p0 = Pair::Zero(), p1 = Pair::Zero(), p2 = Pair::Zero(), p3 = Pair::Zero();
    int j = i + 1;
    for (; j + 1 < n; j += 2) {
      const Pair xj = PairMap(x + j);
      p0 += PairMap(c0 + j) * xj;
      p1 += PairMap(c1 + j) * xj;
      p2 += PairMap(c2 + j) * xj;
      p3 += PairMap(c3 + j) * xj;
    }
    double s0 = p0(0) + p0(1), s1 = p1(0) + p1(1), s2 = p2(0) + p2(1), s3 = p3(0) + p3(1);
    if (j < n) {
      const double xj = x[j];
      s0 += c0[j] * xj;
      s1 += c1[j] * xj;
      s2 += c2[j] * xj;
      s3 += c3[j] * xj;
    }
    const double x3 = (x[i] - s3) / c3[i];
    const double x2 = (x[i - 1] - s2 - c2[i] * x3) / c2[i - 1];
    const double x1 = (x[i - 2] - s1 - c1[i] * x3 - c1[i - 1] * x2) / c1[i - 2];
    x[i - 3] = (x[i - 3] - s0 - c0[i] * x3 - c0[i - 1] * x2 - c0[i - 2] * x1) / c0[i - 3];
    x[i - 2] = x1;
    x[i - 1] = x2;
    x[i] = x3;
  }
  for (; i >= 0; --i) {
    const double* const c = l.col(i).data();
    double s = 0.0;
    for (int j = i + 1; j < n; ++j) s += c[j] * x[j];
    x[i] = (x[i] - s) / c[i];
  }
}

// v ← L⁻ᵀv (F⁻ᵀv for an upper factor: up to kLoopSolveMaxN one dot product
// with a contiguous column of F per entry, the last branch).
void BackSolveTransposed(const HessianFactor& f, Vector& v) {
  const Matrix& l = f.lower;
  const int n = static_cast<int>(v.size());
  if (f.diagonal) {
    v.array() /= l.diagonal().array();
  } else if (!f.upper && n <= kBlockedSolveMaxN) {
    LowerTransposedSolve(l, v);
  } else if (n > kLoopSolveMaxN) {
    if (f.upper) {
      l.triangularView<Eigen::Upper>().transpose().solveInPlace(v);
    } else {
      l.triangularView<Eigen::Lower>().transpose().solveInPlace(v);
    }
  } else {
    for (int i = 0; i < n; ++i) v(i) = (v(i) - l.col(i).head(i).dot(v.head(i))) / l(i, i);
  }
}

// v ← L⁻¹g (Jᵀg when J = L⁻ᵀ is formed).
void SolveForGradient(const HessianFactor& f, const DualState& d, const Vector& g, Vector& v) {
  if (d.j_formed) {
    v.noalias() = d.j.transpose() * g;
  } else {
    v = g;
    ForwardSolve(f, v);
  }
}

// x ← −L⁻ᵀu (−J·u when J is formed).
void NegativeBackSolve(const HessianFactor& f, const DualState& d, const Vector& u, Vector& x) {
  if (d.j_formed) {
    x.setZero();
    x.noalias() -= d.j * u;  // (−(J·u) would take a temporary)
  } else {
    x = -u;
    BackSolveTransposed(f, x);
  }
}

// m ← L⁻¹a_row. A simple bound c·x_j (bounds as bounds): m = c·L⁻¹e_j,
// zero above entry j (below it for an upper factor F), by forward
// substitution from entry j, O((n − j)²/2) instead of O(n²) (O(1) for a
// diagonal L).
template <typename Column>
void FormColumn(const HessianFactor& f, const ProblemData& p, int row, Column&& m) {
  const int var = p.bound_var[static_cast<std::size_t>(row)];
  if (var < 0) {
    m = p.at.col(row);
    ForwardSolve(f, m);
    return;
  }
  m.setZero();
  const double c = p.bound_coef(row);
  if (f.diagonal) {
    m(var) = c / f.lower(var, var);
    return;
  }
  m(var) = c;
  ForwardSolve(f, m, var);
}

// m ← L⁻¹n for n = side·a_row, from DualState::columns (formed there first
// when stale: the factor or the row changed since, or never used), O(n).
template <typename Column>
void ColumnOf(const HessianFactor& f, const ProblemData& p, DualState& d, int row, int side,
              Column&& m) {
  if (d.column_stamp.empty()) {  // no cache (kColumnCacheMaxEntries)
    FormColumn(f, p, row, m);
    if (side < 0) m = -m;
    return;
  }
  auto cached = d.columns.col(row);
  if (d.column_stamp[static_cast<std::size_t>(row)] != d.stamp) {
    FormColumn(f, p, row, cached);
    d.column_stamp[static_cast<std::size_t>(row)] = d.stamp;
  }
  if (side > 0) {
    m = cached;
  } else {
    m = -cached;
  }
}

// The entries [begin, end) outside which the column L⁻¹a_row is zero: all
// of them for a general row; for a simple bound on x_j, from j down for a
// lower L (FormColumn), up to j for an upper factor F, j alone for a diagonal.
struct Support {
  int begin, end;
};
Support SupportOf(const HessianFactor& f, const ProblemData& p, int row) {
  const int n = p.n(), var = p.bound_var[static_cast<std::size_t>(row)];
  if (var < 0) return {0, n};
  if (f.diagonal) return {var, var + 1};
  return f.upper ? Support{0, var + 1} : Support{var, n};
}

// aᵀb for a zero outside sa and b zero outside sb: over their intersection.
template <typename A, typename B>
double SupportDot(const A& a, Support sa, const B& b, Support sb) {
  const int begin = std::max(sa.begin, sb.begin), end = std::min(sa.end, sb.end);
  return end > begin ? a.segment(begin, end - begin).dot(b.segment(begin, end - begin)) : 0.0;
}

// r (leading q) ← (L_G D L_Gᵀ)⁻¹r.
void LdlSolve(const Matrix& ut, int q, Vector& r) {
  for (int i = 1; i < q; ++i) r(i) -= ut.col(i).head(i).dot(r.head(i));
  for (int i = 0; i < q; ++i) r(i) /= ut(i, i);
  for (int k = q - 1; k > 0; --k) r.head(k) -= r(k) * ut.col(k).head(k);
}

// The new row of L_G for m_new appended at slot q: d.z (leading q) ← D·l
// (l: the row of L_G), and d.dir (leading q) ← −(M_WᵀM_W)⁻¹M_Wᵀm, O(nq + q²).
// Returns the new pivot as ‖r‖² for the part r = m + M_W·dir of m outside
// range(M_W), computed as a vector (d.r, O(nq)): ‖m‖² − Σ z_k²/D_k would
// cancel to round-off of ‖m‖², too coarse to tell a dependent row (as GI's
// test). d.norm2(q) ← ‖m‖². The products with M_W run over each column's
// support (SupportOf; s_new: m_new's): a simple bound's column is zero
// above its variable, which halves them on average for a bound-heavy W.
double NewPivot(const Wset& w, const HessianFactor& f, const ProblemData& p, DualState& d, int q,
                Support s_new, double& outside) {
  Vector& z = d.z;
  Vector& dir = d.dir;
  for (int k = 0; k < q; ++k) {
    z(k) = SupportDot(d.m.col(k), SupportOf(f, p, w.w_row[k]), d.m_new, s_new);
  }
  for (int i = 1; i < q; ++i) z(i) -= d.ut.col(i).head(i).dot(z.head(i));
  dir.head(q) = -z.head(q).cwiseQuotient(d.ut.diagonal().head(q));
  for (int k = q - 1; k > 0; --k) dir.head(k) -= dir(k) * d.ut.col(k).head(k);
  d.r = d.m_new;
  for (int k = 0; k < q; ++k) {
    const Support s = SupportOf(f, p, w.w_row[k]);
    d.r.segment(s.begin, s.end - s.begin) += dir(k) * d.m.col(k).segment(s.begin, s.end - s.begin);
  }
  outside = d.r.squaredNorm();
  const double norm2 = d.m_new.squaredNorm();
  if (q < d.norm2.size()) d.norm2(q) = norm2;  // slot q's, should m_new be appended (q < n)
  double pivot = norm2;
  for (int k = 0; k < q; ++k) pivot -= z(k) * z(k) / d.ut(k, k);
  return outside < kCancellation * norm2 ? outside : pivot;
}

// Appends (row, side) with multiplier lambda after NewPivot(…, w.q, …) = pivot.
void Append(Wset& w, DualState& d, int row, int side, double lambda, double pivot) {
  const int q = w.q;
  d.ut.col(q).head(q) = d.z.head(q).cwiseQuotient(d.ut.diagonal().head(q));
  d.ut(q, q) = pivot;
  d.m.col(q) = d.m_new;  // d.norm2(q): set by NewPivot
  w.PushSlot(row, side, lambda);
  ++d.updates;
}

// Removes slot k: row and column k leave L_G, and the trailing block takes
// the rank-one update D_k·l lᵀ (l: column k of L_G below k), O(q²)
// (Gill, Golub, Murray, Saunders 1974, method C1). M_W's columns shift.
void Remove(Wset& w, DualState& d, int k) {
  const int q = w.q;
  Vector& l = d.r;  // scratch
  d.u_is_star = false;
  for (int c = k + 1; c < q; ++c) l(c - k - 1) = d.ut(k, c);
  double alpha = d.ut(k, k);
  w.slot_of_row[w.w_row[k]] = -1;
  for (int c = k + 1; c < q; ++c) {
    d.ut.col(c - 1).head(k) = d.ut.col(c).head(k);
    for (int i = k; i < c; ++i) d.ut(i, c - 1) = d.ut(i + 1, c);
    d.m.col(c - 1) = d.m.col(c);
    d.norm2(c - 1) = d.norm2(c);
    w.w_row[c - 1] = w.w_row[c];
    w.w_side[c - 1] = w.w_side[c];
    w.w_u(c - 1) = w.w_u(c);
    w.slot_of_row[w.w_row[c - 1]] = c - 1;
  }
  const int nq = q - 1;
  for (int j = k; j < nq; ++j) {
    const double pj = l(j - k), dj = d.ut(j, j);
    const double dn = dj + alpha * pj * pj;
    const double beta = pj * alpha / dn;
    alpha = dj * alpha / dn;
    d.ut(j, j) = dn;
    for (int i = j + 1; i < nq; ++i) {
      l(i - k) -= pj * d.ut(j, i);
      d.ut(j, i) += beta * l(i - k);
    }
  }
  w.q = nq;
  ++d.updates;
}

// M_W is well conditioned: det Ĝ = Π_k D_k/‖m_k‖² ≥ kSkipCorrection
// (each factor ≤ 1, so the product only falls: it stops at the first k
// below), O(q).
bool WellConditioned(const DualState& d, int q) {
  double det = 1.0;
  for (int k = 0; k < q; ++k) {
    det *= d.ut(k, k) / d.norm2(k);
    if (!(det >= kSkipCorrection)) return false;
  }
  return true;
}

// λ* (leading q) of the dual on W: (M_WᵀM_W)λ* = −(b_W + M_Wᵀv), O(nq + q²),
// then, unless M_W is well conditioned, one correction from the residual
// b_W + M_Wᵀ(v + M_W λ*) (Björck's corrected semi-normal equations: the
// accuracy of a QR of M_W rather than that of the squared condition of
// M_WᵀM_W), another O(nq + q²). d.r: scratch; d.u no longer that of λ*.
void LambdaStar(const Wset& w, const ProblemData& p, DualState& d) {
  const int q = w.q;
  Vector& r = d.dir;  // scratch: the residual, then the correction
  d.u_is_star = false;
  d.lam_star.head(q).noalias() = d.m.leftCols(q).transpose() * d.v;
  for (int k = 0; k < q; ++k) {
    d.lam_star(k) = -d.lam_star(k) - w.w_side[k] * BoundOf(p, w.w_row[k], w.w_side[k]);
  }
  LdlSolve(d.ut, q, d.lam_star);
  if (q == 0 || WellConditioned(d, q)) return;
  d.r = d.v;
  d.r.noalias() += d.m.leftCols(q) * d.lam_star.head(q);
  r.head(q).noalias() = d.m.leftCols(q).transpose() * d.r;
  for (int k = 0; k < q; ++k) r(k) = -r(k) - w.w_side[k] * BoundOf(p, w.w_row[k], w.w_side[k]);
  LdlSolve(d.ut, q, r);
  d.lam_star.head(q) += r.head(q);
}

// x = −L⁻ᵀ(v + M_W λ) at λ = w.w_u = λ*, O(n²/2), plus O(nq) for u = v + M_W λ
// unless d.u is already that of λ* (d.u_is_star: after an addition), and
// not carried more than kMaxCarriedU times.
void Primal(const Wset& w, const HessianFactor& f, DualState& d, Vector& x) {
  if (!d.u_is_star || d.u_carried >= kMaxCarriedU) {
    d.u = d.v;
    d.u.noalias() += d.m.leftCols(w.q) * w.w_u.head(w.q);
    d.u_is_star = true;
    d.u_carried = 0;
  }
  NegativeBackSolve(f, d, d.u, x);
}

// The blocking inequality of λ + t·dir, t ∈ [0, t_max): min λ_k / (−dir_k)
// over dir_k < −threshold; −1 if none. t ← the ratio (t_max if none).
int Blocking(const Wset& w, const ProblemData& p, const Vector& dir, double threshold, double t_max,
             double& t) {
  int block = -1;
  t = t_max;
  for (int k = 0; k < w.q; ++k) {
    if (IsEquality(p, w.w_row[k]) || dir(k) >= -threshold) continue;
    const double ratio = w.w_u(k) / -dir(k);
    if (ratio < t || (block < 0 && ratio <= t)) {
      t = ratio;
      block = k;
    }
  }
  return block;
}

// Append after NewPivot, and λ* of the enlarged W from the quantities of the
// addition rather than a new solve: the dual gradient is 0 on the old rows of
// W (λ = λ* there, or moved along a null direction since) and the slack s < 0
// on the new one, so δλ_new = −s/pivot > 0 and δλ_W = δλ_new·dir (dir of
// NewPivot), O(q). A fresh solve would lose the sign of δλ_new to round-off
// when the pivot is small (a nearly dependent row: seen as add/drop cycling).
// u = v + M_W λ* follows as u + δλ_new·r (r = m + M_W·dir of NewPivot, O(n))
// when d.u was that of λ = λ* of the old W (no removal since: lambda = 0).
void AppendWithStar(Wset& w, DualState& d, int row, int side, double lambda, double pivot,
                    double slack) {
  const int q = w.q;
  const double step = -slack / pivot;
  d.lam_star.head(q) = w.w_u.head(q) + step * d.dir.head(q);
  d.lam_star(q) = lambda + step;
  if (d.u_is_star) {
    d.u += step * d.r;
    ++d.u_carried;
  }
  Append(w, d, row, side, lambda, pivot);
}

// Adds (row, side), violated at x = ws.gi.x. When m is dependent on M_W the
// pivot is zero: λ moves along dir = (−(M_WᵀM_W)⁻¹M_Wᵀm, 1), which leaves x
// unchanged (M_W dir_W + m = 0) and lowers the dual by −slack per unit, until
// an inequality of W blocks and leaves; with no blocking row the dual is
// unbounded and (side, s_k·dir_k) is a Farkas certificate (checked). Rows
// dependent and within round-off of their bound are skipped (marked
// redundant), as in the GI method. dy (m): the certificate. appended: the row
// entered W (then d.lam_star holds λ* of the new W, AppendWithStar).
InnerResult AddRow(Ws& ws, int row, int side, Vector& dy, int& iterations, bool& appended) {
  appended = false;
  const ProblemData& p = ws.problem;
  const QpSettings& s = ws.settings;
  Wset& w = ws.active_set;
  DualState& d = ws.dual;
  ColumnOf(ws.factor, p, d, row, side, d.m_new);
  const double norm2 = d.m_new.squaredNorm();
  double lambda = 0.0;
  for (;;) {
    const int q = w.q;
    double outside = 0.0;
    const double pivot = NewPivot(w, ws.factor, p, d, q, SupportOf(ws.factor, p, row), outside);
    const double bound = BoundOf(p, row, side);
    const double a_x = ws.gi.ax(row), slack = Slack(bound, a_x, side);
    if (q < p.n() && outside > kSingularTol * norm2 && pivot > 0.0) {
      AppendWithStar(w, d, row, side, lambda, pivot, slack);
      appended = true;
      return InnerResult::kOptimal;
    }
    const double primal_tol = s.eps_abs + s.eps_rel * ws.gi.ax.lpNorm<Eigen::Infinity>();
    if ((IsEquality(p, row) && std::abs(slack) <= ViolationTol(s, a_x, bound)) ||
        std::abs(slack) <= kViolationFraction * primal_tol) {
      w.redundant[row] = 1;
      return InnerResult::kOptimal;
    }
    const Vector& dir = d.dir;  // NewPivot's −(M_WᵀM_W)⁻¹M_Wᵀm
    const double dir_max = q > 0 ? dir.head(q).cwiseAbs().maxCoeff() : 0.0;
    double t = kInf;
    const int block = Blocking(w, p, dir, kBlockingTol * dir_max, kInf, t);
    if (block < 0) {
      dy.setZero();
      dy(row) = side;
      for (int k = 0; k < q; ++k) dy(w.w_row[k]) += w.w_side[k] * dir(k);
      if (IsInfeasibilityCertificate(p, s.infeasibility_tol, dy, ws.products)) {
        return InnerResult::kInfeasible;
      }
      if (q >= p.n() || !(pivot > 0.0)) return InnerResult::kNumerical;
      AppendWithStar(w, d, row, side, lambda, pivot, slack);  // not certified: nearly dependent
      appended = true;
      return InnerResult::kOptimal;
    }
    if (iterations >= ws.iteration_cap) return InnerResult::kMaxIterations;
    w.w_u.head(q) += t * dir.head(q);
    lambda += t;
    w.w_u(block) = 0.0;
    Remove(w, d, block);
    ++iterations;
  }
}

// Iterative refinement on W at the end of an inner solve: with the slacks
// s_k = side·(bound − a_kᵀx) of the rows of W at x (ax = A·x), the dual
// gradient on W computed from A (not from M_WᵀM_W, whose condition is the
// square of M_W's), d.dir ← δλ = −(M_WᵀM_W)⁻¹s, O(q²). The caller moves
// λ += δλ and x −= L⁻ᵀM_W δλ incrementally: recomputing x = −L⁻ᵀ(v + M_W λ)
// from large multipliers would cancel to the same round-off again. False
// (nothing done) when every |s_k| is within kRefineFraction of its row's primal
// tolerance and every λ_k|s_k| within kRefineFraction of the complementarity
// tolerance of §2 (its scale estimated as max(|gᵀx|, Σ_k |λ_k a_kᵀx|)).
bool RefinementStep(const Wset& w, const ProblemData& p, const QpSettings& s, DualState& d,
                    const Vector& x, const Vector& ax) {
  double scale = std::abs(p.g.dot(x));
  for (int k = 0; k < w.q; ++k) scale += std::abs(w.w_u(k) * ax(w.w_row[k]));
  const double comp_tol = kRefineFraction * (s.eps_abs + s.eps_rel * scale);
  bool needed = false;
  for (int k = 0; k < w.q; ++k) {
    const int row = w.w_row[k];
    // NOLINTNEXTLINE(bugprone-signed-char-misuse): std::int8_t holds -1/0/+1, not a character
    const int side = w.w_side[k];
    const double bound = BoundOf(p, row, side);
    const double slack = Slack(bound, ax(row), side);
    d.dir(k) = -slack;
    needed = needed || std::abs(slack) > kRefineFraction * RowTol(s, ax(row), bound) ||
             std::abs(w.w_u(k) * slack) > comp_tol;
  }
  if (needed) LdlSolve(d.ut, w.q, d.dir);
  return needed;
}

// λ + dir keeps λ_k ≥ 0 on the inequalities of W.
bool StaysDualFeasible(const Wset& w, const ProblemData& p, const Vector& dir) {
  for (int k = 0; k < w.q; ++k) {
    if (!IsEquality(p, w.w_row[k]) && w.w_u(k) + dir(k) < 0.0) return false;
  }
  return true;
}

// The slots from `first` on (columns already in d.m) re-added one by one by
// NewPivot, dependent ones skipped: the carried rows after a batch pivot
// that NewPivot must judge (LdlOfGram).
void AppendEach(Ws& ws, int first, int count) {
  Wset& w = ws.active_set;
  DualState& d = ws.dual;
  for (int k = first; k < count; ++k) w.slot_of_row[w.w_row[k]] = -1;
  w.q = first;
  for (int k = first; k < count; ++k) {  // slot w.q ≤ k: read before it is overwritten
    const int row = w.w_row[k];
    // NOLINTNEXTLINE(bugprone-signed-char-misuse): std::int8_t holds -1/0/+1, not a character
    const int side = w.w_side[k];
    d.m_new = d.m.col(k);
    double outside = 0.0;
    const double pivot =
        NewPivot(w, ws.factor, ws.problem, d, w.q, SupportOf(ws.factor, ws.problem, row), outside);
    if (outside > kSingularTol * d.m_new.squaredNorm() && pivot > 0.0) {
      Append(w, d, row, side, 0.0, pivot);
    }
  }
}

// LDLᵀ of G = M_WᵀM_W (leading q) in d.ut from the Gram matrix (O(nq²/2),
// instead of q NewPivot appends of O(nq) each and their vector r), column
// by column: l = L_G⁻¹G(0:k, k), D_k = G_kk − Σ l_j²/D_j. Returns the first
// slot whose pivot is below kCancellation·‖m_k‖² (q if none): there the Schur
// value has lost its digits and NewPivot's direct ‖r‖² must decide
// dependence, so the factor is valid for the slots before it only.
int LdlOfGram(Ws& ws, int q) {
  DualState& d = ws.dual;
  const Wset& w = ws.active_set;
  for (int k = 0; k < q; ++k) {
    auto l = d.ut.col(k);
    // G(0:k, k) by dot products on the columns' supports: q is small where a
    // rebuild is frequent (a shifted warm start each solve), and Eigen's GEMM
    // packs its operands
    const Support sk = SupportOf(ws.factor, ws.problem, w.w_row[k]);
    for (int i = 0; i <= k; ++i) {
      l(i) = SupportDot(d.m.col(i), SupportOf(ws.factor, ws.problem, w.w_row[i]), d.m.col(k), sk);
    }
    for (int i = 1; i < k; ++i) l(i) -= d.ut.col(i).head(i).dot(l.head(i));
    double pivot = l(k);
    for (int j = 0; j < k; ++j) {
      const double lj = l(j);
      l(j) = lj / d.ut(j, j);
      pivot -= lj * l(j);
    }
    if (!(pivot > 0.0 && pivot >= kCancellation * d.ut(k, k))) return k;
    d.norm2(k) = l(k);
    l(k) = pivot;
  }
  return q;
}

// The LDLᵀ of the carried working set built from scratch: the sides with a
// finite bound and a nonzero row (at most n) keep their order, their columns gathered into d.m
// (from the cache), then LdlOfGram, then AppendEach from its first doubtful
// pivot (a nearly dependent row is skipped as by the incremental appends).
void RebuildDual(Ws& ws) {
  const ProblemData& p = ws.problem;
  Wset& w = ws.active_set;
  DualState& d = ws.dual;
  const int old_q = w.q;
  for (int k = 0; k < old_q; ++k) w.slot_of_row[w.w_row[k]] = -1;
  w.q = 0;
  for (int k = 0; k < old_q; ++k) {  // slot w.q ≤ k: w_row[k] is read before it is overwritten
    const int row = w.w_row[k];
    // NOLINTNEXTLINE(bugprone-signed-char-misuse): std::int8_t holds -1/0/+1, not a character
    const int side = w.w_side[k];
    // a zero row: m = 0 is dependent on any W (NewPivot would skip it)
    if (!std::isfinite(BoundOf(p, row, side)) || w.q >= p.n() || p.row_norm(row) == 0.0) continue;
    ColumnOf(ws.factor, p, d, row, side, d.m.col(w.q));
    w.PushSlot(row, side, 0.0);
  }
  const int count = w.q;
  const int good = LdlOfGram(ws, count);
  if (good < count) AppendEach(ws, good, count);
  w.jr_valid = true;
  d.updates = 0;
}

}  // namespace

void PlaceDualState(Arena& arena, DualState& d, int n, int m) noexcept {
  arena.Fill(d.m, n, n, 0.0);
  if (std::int64_t{n} * m <= kColumnCacheMaxEntries) {
    arena.Place(d.columns, n, m);  // a column is written before it is read (column_stamp)
    arena.Fill(d.column_stamp, m, 0U);
  }
  d.stamp = 1;
  if (n <= kExplicitInverseMaxN) arena.Place(d.j, n, n);  // written whole by InverseTranspose
  d.j_formed = false;
  d.factor_uses = 0;
  arena.Fill(d.ut, n, n, 0.0);
  for (Vector* vec : {&d.v, &d.lam_star, &d.dir, &d.m_new, &d.z, &d.u, &d.r, &d.norm2})
    arena.Fill(*vec, n, 0.0);
  d.updates = 0;
}

// A variable j without curvature (column j of H zero: L's row and column j
// are √e_j alone, e_j the proximal weight) has x_j = c_j − (g_j + (Nλ)_j)/e_j,
// and the multipliers that balance a large g_j (an L1 slack's penalty ρ)
// leave ε·|g_j|/e_j of round-off in x_j; its column of M_W, 1/√e_j against
// a/√h for the other variables, also skews the Gram matrix the additions and
// the dependence tests work on. At the default σ the MPCs' slacks (ρ = 1e6,
// e_j = 1e-6·max H_ii ≈ 3e-8) lost x_j to 4e-3, and QPs of the LTV MPC ran
// out of outer or inner iterations (docs/qp.md §3.1, "Variables without
// curvature"). So e_j ≥ kProxPerGradient·|g_j| (1e-7: measured between
// 1e-11, too small for some of the campaign's QPs, and 1e-6, where LP-like
// problems start to need more outer iterations): the round-off is then
// ~1e-9 of x_j's unit, and the proximal iterations stay exact (e only scales
// their step: e_j·|Δx_j| against |g_j|). Raised only (a new factor starts
// from σ again); true when a weight changed: the cached columns, J and the
// working set's LDLᵀ are then stale.
bool RaiseProxWeights(HessianFactor& f, const ProblemData& p) noexcept {
  if (!f.has_prox) return false;  // e = 0: H positive definite
  bool raised = false;
  for (int j = 0; j < p.n(); ++j) {
    const double need = kProxPerGradient * std::abs(p.g(j));
    if (f.e(j) == 0.0 || !(need > f.e(j)) || !p.WithoutCurvature(j)) continue;
    f.SetWeightWithoutCurvature(j, need);
    raised = true;
  }
  return raised;
}

bool PrepareDual(Ws& ws) noexcept {
  Wset& w = ws.active_set;
  DualState& d = ws.dual;
  if (RaiseProxWeights(ws.factor, ws.problem)) {
    d.ForgetFactor();
    w.jr_valid = false;
  }
  const bool rebuild = !w.jr_valid || d.updates > kRefreshUpdates;
  if (d.factor_uses < 2) ++d.factor_uses;
  if (!d.j_formed && d.factor_uses == 2 && d.j.size() > 0 && !ws.factor.diagonal) {
    ws.factor.InverseTranspose(d.j);
    d.j_formed = true;
  }
  if (rebuild) {
    RebuildDual(ws);
  } else {
    for (int k = w.q - 1; k >= 0; --k) {  // sides whose bound was removed
      if (!std::isfinite(BoundOf(ws.problem, w.w_row[k], w.w_side[k]))) Remove(w, d, k);
    }
  }
  w.w_u.head(w.q).setZero();
  d.u_is_star = false;
  return rebuild;
}

InnerResult RunDualInner(Ws& ws, bool discard_if_poor, Vector& dy, int& iterations) noexcept {
  const ProblemData& p = ws.problem;
  Wset& w = ws.active_set;
  DualState& d = ws.dual;
  ActiveSetVectors& v = ws.gi;
  std::fill(w.redundant.begin(), w.redundant.end(), std::int8_t{0});
  SolveForGradient(ws.factor, d, v.g_eff, d.v);
  d.u_is_star = false;
  for (int k = 0; k < w.q; ++k) {  // any λ ≥ 0 on W is a dual-feasible start
    if (!IsEquality(p, w.w_row[k])) w.w_u(k) = std::max(w.w_u(k), 0.0);
  }
  bool check_poor = discard_if_poor && w.q > 0;
  bool star_known = false;  // d.lam_star is already λ* (refinement, or an addition)
  int refinements = 0;      // since the last addition
  for (;;) {
    if (!star_known) LambdaStar(w, p, d);
    star_known = false;
    if (!d.lam_star.head(w.q).allFinite()) return InnerResult::kNumerical;
    if (check_poor) {
      check_poor = false;
      if (CarriedSetIsPoor(w, p, d.lam_star)) {
        for (int k = 0; k < w.q; ++k) w.slot_of_row[w.w_row[k]] = -1;
        w.q = 0;
        continue;
      }
    }
    // Step from λ towards λ*: the first inequality to reach 0 leaves W.
    d.dir.head(w.q) = d.lam_star.head(w.q) - w.w_u.head(w.q);
    double t = 1.0;
    int block = -1;
    for (int k = 0; k < w.q; ++k) {
      if (IsEquality(p, w.w_row[k]) || d.lam_star(k) >= 0.0) continue;
      const double ratio = w.w_u(k) / -d.dir(k);
      if (block < 0 || ratio < t) {
        t = ratio;
        block = k;
      }
    }
    if (iterations >= ws.iteration_cap) return InnerResult::kMaxIterations;
    if (block >= 0) {
      w.w_u.head(w.q) += t * d.dir.head(w.q);
      w.w_u(block) = 0.0;
      Remove(w, d, block);
      ++iterations;
      continue;
    }
    w.w_u.head(w.q) = d.lam_star.head(w.q);
    Primal(w, ws.factor, d, v.x);
    if (!v.x.allFinite()) return InnerResult::kNumerical;
    int side = 0;
    int row = SelectRow(w, p, ws.settings, v.x, v.ax, side);
    // Refinement of round-off only: a step that would leave the dual-feasible
    // set is beyond the accuracy of the factor and is not taken (the KKT
    // test of the caller decides).
    while (row < 0 && refinements < kMaxRefinements &&
           RefinementStep(w, p, ws.settings, d, v.x, v.ax) && StaysDualFeasible(w, p, d.dir)) {
      ++refinements;
      w.w_u.head(w.q) += d.dir.head(w.q);
      // the invariant of d.u_is_star, u = v + M_W·lam_star, at the refined λ
      // (lam_star is not read again before LambdaStar or an addition sets it)
      d.lam_star.head(w.q) = w.w_u.head(w.q);
      d.z.noalias() = d.m.leftCols(w.q) * d.dir.head(w.q);
      if (d.u_is_star) {
        d.u += d.z;
        ++d.u_carried;
      }
      NegativeBackSolve(ws.factor, d, d.z, d.r);
      v.x += d.r;
      row = SelectRow(w, p, ws.settings, v.x, v.ax, side);
    }
    if (row < 0) return InnerResult::kOptimal;
    bool appended = false;
    const InnerResult res = AddRow(ws, row, side, dy, iterations, appended);
    if (res != InnerResult::kOptimal) return res;
    star_known = appended;  // λ* of the new W is known
    refinements = 0;
    ++iterations;
  }
}

}  // namespace fmpc::qp::internal
