#include "smoothing_spline.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "fmpc/common/error.hpp"
#include "hermite.hpp"
#include "quadrature.hpp"
#include "spacing.hpp"

namespace fmpc::geometry::internal {
namespace {

constexpr int kP = QuinticCurve::kDegree;
/// Longest parameter interval integrated by one Gauss–Legendre rule when
/// measuring arc length [m of chord parameter].
constexpr double kArcPiece = 1.0;
/// Smallest |dP/dt| accepted (the chord parameter gives |dP/dt| ≈ 1): below
/// it the smoothed curve has a cusp and its curvature is meaningless.
constexpr double kCuspSpeed = 0.01;

/// Derivatives 0..order of the kP + 1 B-spline basis functions that are
/// non-zero on knot span `span` at t (The NURBS Book, algorithm A2.3):
/// ders[k][r] = d^k/dt^k N_{span−kP+r}(t).
void BasisDerivatives(const std::vector<double>& u, int span, double t, int order,
                      double ders[5][kP + 1]) {
  double ndu[kP + 1][kP + 1] = {};
  double left[kP + 1] = {}, right[kP + 1] = {};
  ndu[0][0] = 1.0;
  for (int j = 1; j <= kP; ++j) {
    left[j] = t - u[span + 1 - j];
    right[j] = u[span + j] - t;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  for (int j = 0; j <= kP; ++j) ders[0][j] = ndu[j][kP];
  double a[2][kP + 1] = {};
  for (int r = 0; r <= kP; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= order; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = kP - k;
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = (r - 1 <= pk) ? k - 1 : kP - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      ders[k][r] = d;
      std::swap(s1, s2);
    }
  }
  double factor = kP;
  for (int k = 1; k <= order; ++k) {
    for (int j = 0; j <= kP; ++j) ders[k][j] *= factor;
    factor *= kP - k;
  }
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace

QuinticCurve QuinticCurve::FitSmoothing(std::span<const double> x, std::span<const double> y,
                                        bool periodic, double lambda) {
  const int n = static_cast<int>(x.size());
  std::vector<double> t(n + 1, 0.0);  // chord parameters; t[n]: closing chord (periodic)
  for (int i = 1; i <= n; ++i) {
    const int j = i % n;
    t[i] = t[i - 1] + std::hypot(x[j] - x[i - 1], y[j] - y[i - 1]);
  }
  QuinticCurve curve;
  curve.periodic_ = periodic;
  if (periodic) {  // knots τ_j = t_{j mod n} + T·floor(j / n), j = −kP .. n + kP
    const double period = t[n];
    for (int j = -kP; j <= n + kP; ++j) {
      const int q = j >= 0 ? j / n : -((-j + n - 1) / n);
      curve.knots_.push_back(t[j - q * n] + q * period);
    }
  } else {  // clamped: end knots repeated kP + 1 times, data parameters inside
    curve.knots_.assign(kP, t[0]);
    curve.knots_.insert(curve.knots_.end(), t.begin(), t.begin() + n);
    curve.knots_.insert(curve.knots_.end(), kP, t[n - 1]);
  }
  const int controls = periodic ? n : n + kP - 1;
  curve.controls_ = controls;
  const int spans_end = static_cast<int>(curve.knots_.size()) - kP - 1;  // one past the last span

  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd bx = Eigen::VectorXd::Zero(controls), by = Eigen::VectorXd::Zero(controls);
  double ders[5][kP + 1];
  for (int i = 0; i < n; ++i) {  // data term BᵀB, Bᵀp
    const int span = curve.FindSpan(t[i]);
    BasisDerivatives(curve.knots_, span, t[i], 0, ders);
    for (int r = 0; r <= kP; ++r) {
      const int cr = curve.ControlIndex(span - kP + r);
      bx[cr] += ders[0][r] * x[i];
      by[cr] += ders[0][r] * y[i];
      for (int q = 0; q <= kP; ++q) {
        entries.emplace_back(cr, curve.ControlIndex(span - kP + q), ders[0][r] * ders[0][q]);
      }
    }
  }
  // Penalty λ ∫ P'''² dt: per span, 3-point Gauss–Legendre (exact: degree 4).
  constexpr double kGl3X[3] = {-0.7745966692414834, 0.0, 0.7745966692414834};
  constexpr double kGl3W[3] = {0.5555555555555556, 0.8888888888888888, 0.5555555555555556};
  for (int span = kP; span < spans_end; ++span) {
    const double a = curve.knots_[span], b = curve.knots_[span + 1];
    if (!(b > a)) continue;
    for (int g = 0; g < 3; ++g) {
      const double tg = 0.5 * (a + b) + 0.5 * (b - a) * kGl3X[g];
      const double w = lambda * 0.5 * (b - a) * kGl3W[g];
      BasisDerivatives(curve.knots_, span, tg, 3, ders);
      for (int r = 0; r <= kP; ++r) {
        for (int q = 0; q <= kP; ++q) {
          entries.emplace_back(curve.ControlIndex(span - kP + r), curve.ControlIndex(span - kP + q),
                               w * ders[3][r] * ders[3][q]);
        }
      }
    }
  }
  Eigen::SparseMatrix<double> m(controls, controls);
  m.setFromTriplets(entries.begin(), entries.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(m);
  if (ldlt.info() != Eigen::Success) {
    ThrowInputError({"", 0, "smoothing"}, "a solvable smoothing-spline system",
                    "a singular one (check the waypoints)");
  }
  const Eigen::VectorXd cx = ldlt.solve(bx);
  const Eigen::VectorXd cy = ldlt.solve(by);
  if (!cx.allFinite() || !cy.allFinite()) {
    ThrowInputError({"", 0, "smoothing"}, "a solvable smoothing-spline system",
                    "a non-finite solution (check the waypoints)");
  }
  curve.control_.resize(controls);
  for (int k = 0; k < controls; ++k) curve.control_[k] = {cx[k], cy[k]};
  return curve;
}

std::vector<double> QuinticCurve::DomainKnots() const {
  std::vector<double> k(knots_.begin() + kDegree, knots_.end() - kDegree);
  k.erase(std::unique(k.begin(), k.end()), k.end());
  return k;
}

int QuinticCurve::FindSpan(double t) const {
  const int first = kDegree;
  const int last = static_cast<int>(knots_.size()) - kDegree - 2;  // last span
  if (t >= knots_[last + 1]) {
    int span = last;
    while (span > first && !(knots_[span + 1] > knots_[span])) --span;
    return span;
  }
  if (t <= knots_[first]) return first;
  const auto it = std::upper_bound(knots_.begin() + first, knots_.begin() + last + 2, t);
  return std::clamp(static_cast<int>(it - knots_.begin()) - 1, first, last);
}

int QuinticCurve::ControlIndex(int k) const { return periodic_ ? k % controls_ : k; }

void QuinticCurve::Eval(double t, int order, std::array<Eigen::Vector2d, 5>& out) const {
  const int span = FindSpan(t);
  double ders[5][kP + 1];
  BasisDerivatives(knots_, span, t, order, ders);
  for (int k = 0; k <= order; ++k) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int r = 0; r <= kP; ++r) sum += ders[k][r] * control_[ControlIndex(span - kP + r)];
    out[k] = sum;
  }
}

std::vector<PathSample> ResampleByArcLength(const QuinticCurve& curve, double spacing) {
  std::array<Eigen::Vector2d, 5> d;
  const auto speed = [&](double t) {
    curve.Eval(t, 1, d);
    return d[1].norm();
  };
  // The inverse t(s) on pieces of <= kArcPiece of the parameter: arc length
  // by Gauss–Legendre, and t, dt/ds = 1/|P'|, d²t/ds² = −(P'·P'')/|P'|⁴ at the
  // piece ends, interpolated by a quintic Hermite in s (t(s) is smooth inside
  // a knot interval; the error is far below 1e-9 m).
  const std::vector<double> knots = curve.DomainKnots();
  std::vector<Jet2> inverse;  // t(s) jets at the piece ends
  std::vector<double> arc{0.0};
  const auto jet = [&](double t) {
    curve.Eval(t, 2, d);
    const double q = d[1].squaredNorm();
    if (!(q >= kCuspSpeed * kCuspSpeed)) {
      ThrowInputError({"", 0, "smoothing"}, "a smoothed curve without cusps",
                      "a cusp near s = " + NumberText(std::round(arc.back())) +
                          " m (use less smoothing or more evenly spaced waypoints)");
    }
    return Jet2{t, 1.0 / std::sqrt(q), -d[1].dot(d[2]) / (q * q)};
  };
  inverse.push_back(jet(knots.front()));
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const std::size_t m = IntervalCount(knots[i + 1] - knots[i], kArcPiece);
    for (std::size_t j = 1; j <= m; ++j) {
      const double next =
          j == m ? knots[i + 1] : knots[i] + (knots[i + 1] - knots[i]) * static_cast<double>(j) / m;
      arc.push_back(arc.back() + IntegrateGl8(speed, inverse.back().f, next));
      inverse.push_back(jet(next));
    }
  }
  const double length = arc.back();
  CheckNodeCount(length, spacing, "sample_spacing");
  const std::size_t count = IntervalCount(length, spacing);
  std::vector<PathSample> nodes;
  nodes.reserve(count + 1);
  std::size_t piece = 0;
  for (std::size_t k = 0; k <= count; ++k) {
    const double s = k == count ? length : length * static_cast<double>(k) / count;
    while (piece + 2 < arc.size() && arc[piece + 1] < s) ++piece;
    const double h = arc[piece + 1] - arc[piece];
    const double t =
        k == count ? inverse.back().f
                   : Hermite5(inverse[piece], inverse[piece + 1], h, 1.0 / h, s - arc[piece]).f;
    curve.Eval(t, 4, d);
    const Eigen::Vector2d &a = d[1], &b = d[2], &c = d[3], &e = d[4];
    const double q = a.squaredNorm();
    const double v = std::sqrt(q);
    if (!(v >= kCuspSpeed)) {
      ThrowInputError({"", 0, "smoothing"}, "a smoothed curve without cusps",
                      "a cusp near s = " + NumberText(std::round(s)) +
                          " m (use less smoothing or more evenly spaced waypoints)");
    }
    // κ = (a×b)/|a|³ and its derivatives with respect to arc length (d/ds = (1/v) d/dt).
    const double c1 = Cross(a, b), c1t = Cross(a, c), c1tt = Cross(b, c) + Cross(a, e);
    const double qt = 2.0 * a.dot(b), qtt = 2.0 * (b.squaredNorm() + a.dot(c));
    const double qv = q * v;
    const double kappa = c1 / qv;
    const double kappa_t = c1t / qv - 1.5 * c1 * qt / (q * qv);
    const double kappa_tt = c1tt / qv - 3.0 * c1t * qt / (q * qv) - 1.5 * c1 * qtt / (q * qv) +
                            3.75 * c1 * qt * qt / (q * q * qv);
    double psi = std::atan2(a.y(), a.x());
    if (!nodes.empty()) {
      psi = nodes.back().psi + std::remainder(psi - nodes.back().psi, 2.0 * std::numbers::pi);
    }
    nodes.push_back({s, d[0].x(), d[0].y(), psi, kappa, kappa_t / v,
                     kappa_tt / q - kappa_t * qt / (2.0 * q * q)});
  }
  if (curve.periodic()) {  // the last node is the first one, a lap later
    const PathSample& first = nodes.front();
    PathSample& last = nodes.back();
    const double turns = std::round((last.psi - first.psi) / (2.0 * std::numbers::pi));
    last = {length,      first.x,      first.y,      first.psi + 2.0 * std::numbers::pi * turns,
            first.kappa, first.dkappa, first.ddkappa};
  }
  return nodes;
}

}  // namespace fmpc::geometry::internal
