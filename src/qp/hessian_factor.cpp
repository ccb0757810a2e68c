// Cholesky factor of H + diag(e) with a proximal diagonal e where H is
// singular, and the inverse factor J0 = L⁻ᵀ of the Goldfarb–Idnani method.
#include <algorithm>
#include <cmath>

#include "workspace.hpp"

namespace fmpc::qp::internal {
namespace {

// A pivot |d_j| ≤ kPivotTol·max_i H_ii counts as zero: H is singular there and
// the pivot receives the proximal weight σ (PSD up to round-off: the Schur
// complement of an exactly singular PSD matrix is O(n·eps·‖H‖)).
constexpr double kPivotTol = 1e-10;
// Factor by which the uniform shift τ grows between attempts when H has a
// (slightly) negative eigenvalue.
constexpr double kShiftGrowth = 2.0;

// L Lᵀ = H + shift·I + diag(extra), extra_j = sigma on deficient pivots.
// Returns false when a pivot is clearly negative.
bool TryFactorize(const Eigen::MatrixXd& h, double shift, double sigma, double zero_pivot,
                  HessianFactor& f) noexcept {
  const Eigen::Index n = h.rows();
  Eigen::MatrixXd& lo = f.lower;
  for (Eigen::Index j = 0; j < n; ++j) {
    auto col = lo.col(j).tail(n - j);
    col = h.col(j).tail(n - j);
    if (j > 0) col.noalias() -= lo.block(j, 0, n - j, j) * lo.row(j).head(j).transpose();
    double pivot = col(0) + shift;
    double e = shift;
    if (pivot <= zero_pivot) {
      if (pivot < -zero_pivot) return false;
      pivot += sigma;
      e += sigma;
    }
    f.e(j) = e;
    const double root = std::sqrt(pivot);
    col(0) = root;
    col.tail(n - j - 1) /= root;
  }
  return true;
}

}  // namespace

void HessianFactor::Resize(int n) {
  lower.setZero(n, n);
  j0.setZero(n, n);
  e.setZero(n);
  valid = false;
}

void HessianFactor::Factorize(const Eigen::MatrixXd& h, const QpSettings& settings) noexcept {
  const Eigen::Index n = h.rows();
  const double max_diag = n > 0 ? h.diagonal().cwiseAbs().maxCoeff() : 0.0;
  const double scale = max_diag > 0.0 ? max_diag : 1.0;
  const double zero_pivot = kPivotTol * scale;
  sigma = settings.prox_sigma * scale;
  shift = 0.0;
  nonconvex = false;
  valid = true;
  bool ok = TryFactorize(h, 0.0, sigma, zero_pivot, *this);
  if (!ok) {
    // Negative curvature: shift uniformly, up to the non-convexity threshold.
    const double limit = settings.nonconvex_tol * scale;
    for (double tau = sigma; !ok; tau *= kShiftGrowth) {
      shift = std::min(tau, limit);
      ok = TryFactorize(h, shift, sigma, zero_pivot, *this);
      if (!ok && shift >= limit) break;
    }
  }
  if (!ok) {
    nonconvex = true;
    has_prox = false;
    return;
  }
  has_prox = e.maxCoeff() > 0.0;
  // J0 = L⁻ᵀ: columns of X = L⁻¹ by forward substitution, then transpose.
  j0.setZero();
  for (Eigen::Index c = 0; c < n; ++c) {
    auto xcol = j0.col(c);
    xcol(c) = 1.0;
    for (Eigen::Index k = c; k < n; ++k) {
      xcol(k) /= lower(k, k);
      const double xk = xcol(k);
      if (xk != 0.0 && k + 1 < n) xcol.tail(n - k - 1) -= xk * lower.col(k).tail(n - k - 1);
    }
  }
  j0.transposeInPlace();
}

}  // namespace fmpc::qp::internal
