// Cholesky factor of H + diag(e) with a proximal diagonal e where H is
// singular. The inverse factor L⁻ᵀ of the Goldfarb–Idnani method is formed by
// a triangular solve only when the first constraint enters the active set;
// the unconstrained solution takes two triangular solves (Solve).
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "workspace.hpp"

namespace fmpc::qp::internal {
namespace {

// A pivot |d_j| ≤ max(kPivotTol·H_jj, kZeroDiagonalTol·max_i H_ii) counts as
// zero: H is singular there and the pivot receives the proximal weight σ.
// Relative to H_jj because that bounds the round-off of the pivot of a PSD H
// (d_j = H_jj − Σ_k L_jk², each L_jk² ≤ H_jj: the error is O(n·eps·H_jj)),
// whatever the other variables' scales; the floor catches a zero column. A
// threshold relative to max H_ii alone (1e-10, before) took a real curvature
// of 4e-4 beside one of 2e7 for zero and gave it σ = 19: its proximal loop
// converged at the rate σ/(σ + 4e-4) (docs/reliability.md).
constexpr double kPivotTol = 1e-10;
constexpr double kZeroDiagonalTol = 1e-14;
// From this size on the positive definite case goes to Eigen's blocked
// (cache-friendly) Cholesky first; below it the column code is as fast.
constexpr Eigen::Index kBlockedMinSize = 128;
// Factor by which the uniform shift τ grows between attempts when H has a
// (slightly) negative eigenvalue.
constexpr double kShiftGrowth = 2.0;
// LowerProxWeights divides a weight by this, and not below kProxFloor·σ
// (nor kProxPerGradient·|g_j|): at most two lowerings from σ.
constexpr double kProxLowering = 100.0;
constexpr double kProxFloor = 1e-4;

// The zero-pivot threshold of column j (kPivotTol): floor = kZeroDiagonalTol·max H_ii.
double ZeroPivot(double h_jj, double floor) noexcept { return std::max(floor, kPivotTol * h_jj); }

// The pivot rule of one diagonal entry: d + shift, or + sigma when it is
// numerically zero; false when it is clearly negative. e_out: the added weight.
bool Pivot(double d, double shift, double sigma, double zero_pivot, double& pivot,
           double& e_out) noexcept {
  pivot = d + shift;
  e_out = shift;
  if (pivot <= zero_pivot) {
    if (pivot < -zero_pivot) return false;
    pivot += sigma;
    e_out += sigma;
  }
  return true;
}

// The loops below reproduce Eigen 3.4's kernels for n ≤ kSmallKernelN, which
// are single panels of this width (argued for x86-64 without FMA).
static_assert(kSmallKernelN <= EIGEN_TUNE_TRIANGULAR_PANEL_WIDTH);
constexpr Eigen::Index kSmallN = kSmallKernelN;

// col (rows j..n−1 of column j of L) −= L(j:n, 0:j)·L(j, 0:j)ᵀ: what Eigen's
// column-major matrix–vector kernel computes for j < 128 columns (one block):
// each entry's sum from 0 over the columns in order, then col − sum. (For a
// single row, j = n − 1, Eigen takes its dot-product path instead, col −= sum:
// the same value but for the sign of a zero result.)
void SubtractUpdate(const Matrix& lo, Eigen::Index j, double* col) noexcept {
  const Eigen::Index n = lo.rows();
  double sum[kSmallN] = {};
  for (Eigen::Index k = 0; k < j; ++k) {
    const double ljk = lo(j, k);
    const double* const lk = lo.col(k).data();
    for (Eigen::Index i = j; i < n; ++i) sum[i - j] += lk[i] * ljk;
  }
  for (Eigen::Index i = j; i < n; ++i) col[i - j] -= sum[i - j];
}

// L Lᵀ = H + shift·I + diag(extra), extra_j = sigma on deficient pivots
// (left-looking column Cholesky, the pivot rule needs each pivot in turn).
// Returns false when a pivot is clearly negative.
bool TryFactorize(const Matrix& h, double shift, double sigma, double zero_floor,
                  HessianFactor& f) noexcept {
  const Eigen::Index n = h.rows();
  Matrix& lo = f.lower;
  for (Eigen::Index j = 0; j < n; ++j) {
    auto col = lo.col(j).tail(n - j);
    col = h.col(j).tail(n - j);
    if (j > 0 && n <= kSmallN) {
      SubtractUpdate(lo, j, col.data());
    } else if (j > 0) {
      col.noalias() -= lo.block(j, 0, n - j, j) * lo.row(j).head(j).transpose();
    }
    double pivot = 0.0;
    if (!Pivot(col(0), shift, sigma, ZeroPivot(h(j, j), zero_floor), pivot, f.e(j))) return false;
    const double root = std::sqrt(pivot);
    col(0) = root;
    col.tail(n - j - 1) /= root;
  }
  return true;
}

// Diagonal H: L = diag(√pivot), O(n).
bool TryFactorizeDiagonal(const Matrix& h, double shift, double sigma, double zero_floor,
                          HessianFactor& f) noexcept {
  for (Eigen::Index j = 0; j < h.rows(); ++j) {
    double pivot = 0.0;
    if (!Pivot(h(j, j), shift, sigma, ZeroPivot(h(j, j), zero_floor), pivot, f.e(j))) return false;
    f.lower(j, j) = std::sqrt(pivot);
  }
  return true;
}

// Blocked (cache-friendly) Cholesky in place when H is safely positive
// definite: every pivot above the zero threshold. False otherwise (the
// column code with the pivot rule then runs).
bool TryBlockedCholesky(const Matrix& h, double zero_floor, HessianFactor& f) noexcept {
  f.lower.triangularView<Eigen::Lower>() = h;
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> llt(f.lower);
  if (llt.info() != Eigen::Success) return false;
  for (Eigen::Index j = 0; j < h.rows(); ++j) {
    if (f.lower(j, j) * f.lower(j, j) <= ZeroPivot(h(j, j), zero_floor)) return false;
  }
  f.e.setZero();
  return true;
}

bool IsDiagonal(const Matrix& h) noexcept {
  const Eigen::Index n = h.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j + 1; i < n; ++i) {
      if (h(i, j) != 0.0) return false;
    }
  }
  return true;
}

// Eigen's two triangular solves of Solve for a lower (not diagonal, not
// upper) factor with n ≤ kSmallN (one panel each,
// TriangularSolverVector.h), operation for operation: L x = v column by
// column (an entry that is exactly zero is neither divided nor eliminated),
// then Lᵀx = v from the last row up, each row's sum being Eigen's
// cwiseProduct(...).sum() of the same contiguous segments.
void SolveSmall(const Matrix& lower, Vector& v) noexcept {
  const Eigen::Index n = lower.rows();
  double* const x = v.data();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (x[i] == 0.0) continue;
    x[i] /= lower(i, i);
    const double xi = x[i];
    const double* const li = lower.col(i).data();
    for (Eigen::Index s = i + 1; s < n; ++s) x[s] -= xi * li[s];
  }
  for (Eigen::Index i = n - 1; i >= 0; --i) {
    const Eigen::Index k = n - 1 - i;
    if (k > 0) x[i] -= lower.col(i).tail(k).cwiseProduct(v.tail(k)).sum();
    if (x[i] != 0.0) x[i] /= lower(i, i);
  }
}

}  // namespace

void HessianFactor::Place(Arena& arena, int n) noexcept {
  arena.Fill(lower, n, n, 0.0);
  arena.Fill(e, n, 0.0);
  valid = false;
}

void HessianFactor::Factorize(const Matrix& h, const QpSettings& settings) noexcept {
  const Eigen::Index n = h.rows();
  const double max_diag = n > 0 ? h.diagonal().cwiseAbs().maxCoeff() : 0.0;
  const double scale = max_diag > 0.0 ? max_diag : 1.0;
  const double zero_floor = kZeroDiagonalTol * scale;
  sigma = settings.prox_sigma * scale;
  shift = 0.0;
  nonconvex = false;
  valid = true;
  upper = false;
  diagonal = IsDiagonal(h);
  auto attempt = [&](double tau) {
    if (diagonal) return TryFactorizeDiagonal(h, tau, sigma, zero_floor, *this);
    if (tau == 0.0 && n >= kBlockedMinSize && TryBlockedCholesky(h, zero_floor, *this)) return true;
    return TryFactorize(h, tau, sigma, zero_floor, *this);
  };
  bool ok = attempt(0.0);
  if (!ok) {
    // Negative curvature: shift uniformly, up to the non-convexity threshold.
    const double limit = settings.nonconvex_tol * scale;
    for (double tau = sigma; !ok; tau *= kShiftGrowth) {
      shift = std::min(tau, limit);
      ok = attempt(shift);
      if (!ok && shift >= limit) break;
    }
  }
  if (!ok) {
    nonconvex = true;
    has_prox = false;
    return;
  }
  has_prox = e.maxCoeff() > 0.0;
}

bool HessianFactor::SetUpperFactor(const Matrix& h, const Eigen::Ref<const Eigen::MatrixXd>& f,
                                   const QpSettings& settings) noexcept {
  const Eigen::Index n = h.rows(), k = f.rows(), tail = n - k;
  const double max_diag = n > 0 ? h.diagonal().cwiseAbs().maxCoeff() : 0.0;
  const double scale = max_diag > 0.0 ? max_diag : 1.0;
  const double zero_floor = kZeroDiagonalTol * scale;
  if (k == 0) return false;
  for (Eigen::Index j = 0; j < k; ++j) {
    if (f(j, j) * f(j, j) <= ZeroPivot(h(j, j), zero_floor)) return false;
  }
  if (tail > 0 && !h.rightCols(tail).isZero(0.0)) return false;  // h symmetric: the rows too
  sigma = settings.prox_sigma * scale;
  shift = 0.0;
  nonconvex = false;
  valid = true;
  diagonal = false;
  upper = true;
  lower.topLeftCorner(k, k).triangularView<Eigen::Upper>() = f;
  lower.topRightCorner(k, tail).setZero();
  lower.bottomRightCorner(tail, tail).triangularView<Eigen::Upper>().setZero();
  lower.diagonal().tail(tail).setConstant(std::sqrt(sigma));
  e.head(k).setZero();
  e.tail(tail).setConstant(sigma);
  has_prox = tail > 0;
  return true;
}

// A proximal loop converges at the rate e_j/(e_j + h) along a variable
// without curvature whose moves cost the rest of the problem an effective
// curvature h (through the constraints it enters): σ = prox_sigma·max H_ii is
// set by the stiffest variable, and with inputs whose curvatures span 4e-4
// to 2e7 (a campaign QP of the real-time iteration, docs/reliability.md) the
// loop took 2 137 outer iterations. Each weight of such a variable is divided
// by kProxLowering, not below max(kProxFloor·σ, kProxPerGradient·|g_j|) (the
// round-off of x_j, dual_active_set.cpp). Only the diagonal of L changes
// (SetWeightWithoutCurvature); J and the working set's factors are then stale.
// The fixed point is the same KKT point: E only scales the steps. The weights
// stay lowered until the next factorisation.
bool HessianFactor::LowerProxWeights(const ProblemData& p) noexcept {
  if (!has_prox) return false;
  bool lowered = false;
  for (int j = 0; j < p.n(); ++j) {
    if (e(j) == 0.0 || !p.WithoutCurvature(j)) continue;
    const double floor = std::max(kProxFloor * sigma, kProxPerGradient * std::abs(p.g(j)));
    const double weight = std::max(e(j) / kProxLowering, floor);
    if (!(weight < e(j))) continue;
    SetWeightWithoutCurvature(j, weight);
    lowered = true;
  }
  return lowered;
}

void HessianFactor::Solve(Vector& v) const noexcept {
  if (diagonal) {
    v.array() /= lower.diagonal().array().square();
    return;
  }
  if (upper) {  // (F Fᵀ)⁻¹v = F⁻ᵀ(F⁻¹v)
    lower.triangularView<Eigen::Upper>().solveInPlace(v);
    lower.triangularView<Eigen::Upper>().transpose().solveInPlace(v);
    return;
  }
  if (lower.rows() <= kSmallN) {
    SolveSmall(lower, v);
    return;
  }
  lower.triangularView<Eigen::Lower>().solveInPlace(v);
  lower.triangularView<Eigen::Lower>().transpose().solveInPlace(v);
}

void HessianFactor::InverseTranspose(Matrix& j) const noexcept {
  j.setIdentity();
  if (diagonal) {
    j.diagonal() = lower.diagonal().cwiseInverse();
    return;
  }
  const Eigen::Index n = lower.rows();
  if (upper) {
    // Column c of J = F⁻ᵀ solves Fᵀx = e_c and is zero above row c: forward
    // substitution from row c, row k of Fᵀ being column k of F (contiguous).
    for (Eigen::Index c = 0; c < n; ++c) {
      auto x = j.col(c);
      for (Eigen::Index k = c; k < n; ++k) {
        const double rhs =
            (k == c ? 1.0 : 0.0) - lower.col(k).segment(c, k - c).dot(x.segment(c, k - c));
        x(k) = rhs / lower(k, k);
      }
    }
    return;
  }
  // Forward substitution L X = I for all columns of X = L⁻¹ at once, row by
  // row: row k of X (column k of J = Xᵀ, contiguous, zero beyond entry k) is
  // final after the division by L_kk and is then eliminated from the rows
  // below it, two rows per pass (sharing the loads of row k; a pair with
  // L_ik = 0 is skipped, and x − 0·v = x leaves one zero of a pair exact).
  // Every entry sees the same operations in the same order as column-by-column
  // substitution (identical round-off), but the divisions of one row are
  // independent and vectorise, and no transpose is needed (n³/6 flops, a
  // third of a solve against the full identity).
  for (Eigen::Index k = 0; k < n; ++k) {
    double* const jk = j.col(k).data();
    const double pivot = lower(k, k);
    for (Eigen::Index c = 0; c <= k; ++c) jk[c] /= pivot;
    const double* const lk = lower.col(k).data();
    Eigen::Index i = k + 1;
    for (; i + 1 < n; i += 2) {
      const double la = lk[i], lb = lk[i + 1];
      if (la == 0.0 && lb == 0.0) continue;
      double* __restrict const ja = j.col(i).data();
      double* __restrict const jb = j.col(i + 1).data();
      for (Eigen::Index c = 0; c <= k; ++c) {
        const double v = jk[c];
        ja[c] -= la * v;
        jb[c] -= lb * v;
      }
    }
    if (i < n) {
      double* __restrict const ja = j.col(i).data();
      const double la = lk[i];
      if (la != 0.0) {
        for (Eigen::Index c = 0; c <= k; ++c) ja[c] -= la * jk[c];
      }
    }
  }
}

}  // namespace fmpc::qp::internal
