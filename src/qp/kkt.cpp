// KKT residuals of the original problem and infeasibility certificates.
#include <algorithm>
#include <cmath>

#include "workspace.hpp"

namespace fmpc::qp::internal {

KktCheck EvaluateKkt(QpSolver::Workspace& ws, const Eigen::VectorXd& x,
                     const Eigen::VectorXd& y) noexcept {
  const QpSettings& s = ws.settings;
  KktCheck k;
  k.finite = x.allFinite() && y.allFinite();
  if (!k.finite) return k;
  ws.hx.noalias() = ws.h * x;
  ws.ax.noalias() = ws.at.transpose() * x;
  ws.aty.noalias() = ws.at * y;

  double ax_norm = 0.0, proj_norm = 0.0, y_ax = 0.0;
  for (int i = 0; i < ws.m; ++i) {
    const double a = ws.ax(i), lo = ws.l(i), hi = ws.u(i), yi = y(i);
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
  for (int j = 0; j < ws.n; ++j) dual = std::max(dual, std::abs(ws.hx(j) + ws.g(j) + ws.aty(j)));
  k.dual = dual;
  const double hx_norm = ws.hx.lpNorm<Eigen::Infinity>();
  const double g_norm = ws.g.lpNorm<Eigen::Infinity>();
  const double aty_norm = ws.m > 0 ? ws.aty.lpNorm<Eigen::Infinity>() : 0.0;
  k.dual_tol = s.eps_abs + s.eps_rel * std::max({hx_norm, g_norm, aty_norm});

  const double xhx = x.dot(ws.hx);
  const double gx = ws.g.dot(x);
  k.objective = 0.5 * xhx + gx;
  k.complementarity_tol = s.eps_abs + s.eps_rel * std::max({std::abs(xhx), std::abs(gx), y_ax});
  k.finite = std::isfinite(k.objective) && std::isfinite(k.dual) && std::isfinite(k.primal);
  return k;
}

bool IsUnboundedDirection(QpSolver::Workspace& ws, const Eigen::VectorXd& d) noexcept {
  const double tol = ws.settings.infeasibility_tol;
  const double nd = d.lpNorm<Eigen::Infinity>();
  if (!(nd > 0.0) || !std::isfinite(nd)) return false;
  const double g_norm = ws.g.lpNorm<Eigen::Infinity>();
  if (!(ws.g.dot(d) < -tol * nd * g_norm)) return false;
  ws.hx.noalias() = ws.h * d;
  const double max_diag = ws.h.diagonal().cwiseAbs().maxCoeff();
  if (ws.hx.lpNorm<Eigen::Infinity>() > tol * nd * max_diag) return false;
  ws.ax.noalias() = ws.at.transpose() * d;
  for (int i = 0; i < ws.m; ++i) {
    const double slack = tol * nd * ws.row_norm(i);
    if (ws.u(i) < kInf && ws.ax(i) > slack) return false;
    if (ws.l(i) > -kInf && ws.ax(i) < -slack) return false;
  }
  return true;
}

bool IsInfeasibilityCertificate(QpSolver::Workspace& ws, const Eigen::VectorXd& dy) noexcept {
  const double tol = ws.settings.infeasibility_tol;
  double support = 0.0, a_scale = 0.0, b_scale = 0.0;
  for (int i = 0; i < ws.m; ++i) {
    const double yi = dy(i);
    if (yi == 0.0) continue;
    const double bound = yi > 0.0 ? ws.u(i) : ws.l(i);
    if (!std::isfinite(bound)) return false;
    support += yi * bound;
    a_scale += std::abs(yi) * ws.row_norm(i);
    b_scale += std::abs(yi) * std::max(1.0, std::abs(bound));
  }
  if (b_scale == 0.0 || !std::isfinite(support)) return false;
  ws.aty.noalias() = ws.at * dy;
  return ws.aty.lpNorm<Eigen::Infinity>() <= tol * a_scale && support < -tol * b_scale;
}

}  // namespace fmpc::qp::internal
