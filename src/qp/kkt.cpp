// KKT residuals of the original problem and infeasibility certificates.
#include <algorithm>
#include <cmath>

#include "workspace.hpp"

namespace fmpc::qp::internal {

KktCheck EvaluateKkt(const ProblemData& problem, const QpSettings& s, const Vector& x,
                     const Vector& y, KktProducts& products) noexcept {
  const ProblemData& p = problem;
  Vector& hx = products.hx;
  Vector& ax = products.ax;
  Vector& aty = products.aty;
  KktCheck k;
  k.finite = x.allFinite() && y.allFinite();
  if (!k.finite) return k;
  hx.noalias() = p.h * x;
  ax.noalias() = p.at.transpose() * x;
  aty.noalias() = p.at * y;

  double ax_norm = 0.0, proj_norm = 0.0, y_ax = 0.0;
  for (int i = 0; i < p.m(); ++i) {
    const double a = ax(i), lo = p.l(i), hi = p.u(i), yi = y(i);
    const double proj = std::clamp(a, lo, hi);
    k.primal = std::max(k.primal, std::abs(a - proj));
    ax_norm = std::max(ax_norm, std::abs(a));
    proj_norm = std::max(proj_norm, std::abs(proj));
    y_ax += std::abs(yi * a);
    double comp = 0.0;
    if (yi > 0.0) comp = hi == kInf ? kInf : yi * std::abs(hi - a);
    if (yi < 0.0) comp = lo == -kInf ? kInf : -yi * std::abs(a - lo);
    k.complementarity = std::max(k.complementarity, comp);
  }
  k.primal_tol = s.eps_abs + s.eps_rel * std::max(ax_norm, proj_norm);

  double dual = 0.0;
  for (int j = 0; j < p.n(); ++j) dual = std::max(dual, std::abs(hx(j) + p.g(j) + aty(j)));
  k.dual = dual;
  const double hx_norm = hx.lpNorm<Eigen::Infinity>();
  const double g_norm = p.g.lpNorm<Eigen::Infinity>();
  const double aty_norm = p.m() > 0 ? aty.lpNorm<Eigen::Infinity>() : 0.0;
  k.dual_tol = s.eps_abs + s.eps_rel * std::max({hx_norm, g_norm, aty_norm});

  const double xhx = x.dot(hx);
  const double gx = p.g.dot(x);
  k.objective = 0.5 * xhx + gx;
  k.complementarity_tol = s.eps_abs + s.eps_rel * std::max({std::abs(xhx), std::abs(gx), y_ax});
  k.finite = std::isfinite(k.objective) && std::isfinite(k.dual) && std::isfinite(k.primal);
  return k;
}

bool IsUnboundedDirection(const ProblemData& p, double tol, const Vector& d, double x_norm,
                          KktProducts& products) noexcept {
  Vector& hd = products.hx;
  Vector& ad = products.ax;
  const double nd = d.lpNorm<Eigen::Infinity>();
  if (!(nd > 0.0) || !std::isfinite(nd)) return false;
  const double g_norm = p.g.lpNorm<Eigen::Infinity>();
  const double gd = p.g.dot(d);
  if (!(gd < -tol * nd * g_norm)) return false;
  hd.noalias() = p.h * d;
  const double max_diag = p.h.diagonal().cwiseAbs().maxCoeff();
  if (hd.lpNorm<Eigen::Infinity>() > tol * nd * max_diag) return false;
  // The objective along t·d/nd has its minimum at t* = nd·|gᵀd|/dᵀHd:
  // bounded unless t* ≥ max(1, ‖x‖∞)/tol. ‖Hd‖ alone, relative to max H_ii,
  // takes a small curvature beside a large one (4e-4 beside 2e7) for none.
  if (d.dot(hd) * std::max(1.0, x_norm) > tol * nd * -gd) return false;
  ad.noalias() = p.at.transpose() * d;
  for (int i = 0; i < p.m(); ++i) {
    const double slack = tol * nd * p.row_norm(i);
    if (p.u(i) < kInf && ad(i) > slack) return false;
    if (p.l(i) > -kInf && ad(i) < -slack) return false;
  }
  return true;
}

bool IsInfeasibilityCertificate(const ProblemData& p, double tol, const Vector& dy,
                                KktProducts& products) noexcept {
  Vector& aty = products.aty;
  double support = 0.0, a_scale = 0.0, b_scale = 0.0;
  for (int i = 0; i < p.m(); ++i) {
    const double yi = dy(i);
    if (yi == 0.0) continue;
    const double bound = yi > 0.0 ? p.u(i) : p.l(i);
    if (!std::isfinite(bound)) return false;
    support += yi * bound;
    a_scale += std::abs(yi) * p.row_norm(i);
    b_scale += std::abs(yi) * std::max(1.0, std::abs(bound));
  }
  if (b_scale == 0.0 || !std::isfinite(support)) return false;
  aty.noalias() = p.at * dy;
  return aty.lpNorm<Eigen::Infinity>() <= tol * a_scale && support < -tol * b_scale;
}

}  // namespace fmpc::qp::internal
