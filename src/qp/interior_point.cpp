// Mehrotra predictor–corrector interior-point method (docs/qp.md).
//
// Rows with l_i = u_i are equalities a_iᵀx = l_i (multiplier ye_i); every other
// finite side gets a slack and a multiplier: a_iᵀx − s_l = l_i, a_iᵀx + s_u = u_i,
// s, z ≥ 0. Stationarity: Hx + g + Aᵀy = 0 with y_i = ye_i or z_u,i − z_l,i.
// The Newton system (rows 1–6 below) is reduced by eliminating Δs, Δz to
//   [H + AᵀDA + δI   A_Eᵀ ] [Δx ]      D_i = z_l,i/s_l,i + z_u,i/s_u,i,
//   [A_E           −δ_E I ] [Δye],
// factorised by LDLᵀ (quasidefinite, no pivoting). Iterative refinement on the
// full Newton system removes the effect of the regularisation δ, δ_E and the
// round-off of the elimination (z/s reaches 1e20 near the solution), so the
// iterates converge to the exact KKT point.
//
//   (1) HΔx + AᵀΔy          = p1      (Δy_i = Δye_i or Δz_u,i − Δz_l,i)
//   (2) a_iᵀΔx              = p2_i    equality rows
//   (3) a_iᵀΔx − Δs_l       = p3_i    (4) −a_iᵀΔx − Δs_u = p4_i
//   (5) z_lΔs_l + s_lΔz_l   = p5_i    (6) z_uΔs_u + s_uΔz_u = p6_i
#include <algorithm>
#include <cmath>

#include "workspace.hpp"

namespace fmpc::qp::internal {
namespace {

using Ws = QpSolver::Workspace;
using Vectors = QpSolver::Workspace::IpmVectors;

constexpr double kRegPrimal = 1e-9;     // δ relative to max(1, max H_ii)
constexpr double kRegDual = 1e-9;       // δ_E
constexpr int kNewtonRefinement = 2;    // refinement steps on the full Newton system
constexpr double kStepFraction = 0.99;  // fraction to the boundary
constexpr double kInitialSlack = 1.0;   // lower limit of the starting s and z
constexpr double kInitialProx = 1.0;    // proximal weight (× max(1, max H_ii)) of the start solve

struct Sizes {
  int n = 0, m = 0, me = 0, nc = 0;
  [[nodiscard]] int dim() const { return n + me; }
};

// Lower triangle of the reduced matrix [H + AᵀDA + (prox + δ)I, A_Eᵀ; A_E, −δ_E I]
// (factorised in place next).
void Assemble(Ws& ws, const Sizes& sz, double prox, double reg_p, double reg_d) {
  const int n = sz.n;
  Eigen::MatrixXd& k = ws.kkt;
  for (int j = 0; j < n; ++j) {
    k.col(j).segment(j, n - j) = ws.h.col(j).tail(n - j);
    k(j, j) += prox;
  }
  for (int i = 0; i < ws.m; ++i) {
    double di = 0.0;
    if (ws.has_l[i]) di += ws.ip_zl(i) / ws.ip_sl(i);
    if (ws.has_u[i]) di += ws.ip_zu(i) / ws.ip_su(i);
    if (di == 0.0) continue;
    const auto a = ws.at.col(i);
    int nnz = 0;
    for (int j = 0; j < n; ++j) {
      if (a(j) != 0.0) ws.nz[nnz++] = j;
    }
    for (int p = 0; p < nnz; ++p) {
      const int jc = ws.nz[p];
      const double s = di * a(jc);
      for (int q = p; q < nnz; ++q) k(ws.nz[q], jc) += s * a(ws.nz[q]);
    }
  }
  for (int e = 0; e < sz.me; ++e) {
    const auto a = ws.at.col(ws.eq_rows[e]);
    for (int j = 0; j < n; ++j) k(n + e, j) = a(j);
    for (int c = n; c <= n + e; ++c) k(n + e, c) = 0.0;
  }
  for (int j = 0; j < n; ++j) k(j, j) += reg_p;
  for (int e = 0; e < sz.me; ++e) k(n + e, n + e) -= reg_d;
}

// In-place LDLᵀ of the lower triangle (right-looking, column operations). A
// pivot of the wrong sign is replaced by ±reg (n positive pivots, then negative).
void FactorLdl(Eigen::MatrixXd& k, int dim, int n, double reg_p, double reg_d) {
  for (int j = 0; j < dim; ++j) {
    double dj = k(j, j);
    if (j < n && !(dj >= reg_p)) dj = reg_p;
    if (j >= n && !(dj <= -reg_d)) dj = -reg_d;
    k(j, j) = dj;
    const int rest = dim - j - 1;
    if (rest == 0) continue;
    auto col = k.col(j).segment(j + 1, rest);  // unscaled column (= L·d)
    for (int c = 0; c < rest; ++c) {
      const double f = col(c) / dj;
      if (f != 0.0) k.col(j + 1 + c).segment(j + 1 + c, rest - c) -= f * col.segment(c, rest - c);
    }
    col /= dj;
  }
}

// v ← (L D Lᵀ)⁻¹ v on the leading dim entries.
void SolveLdl(const Eigen::MatrixXd& k, int dim, Eigen::VectorXd& v) {
  for (int j = 0; j + 1 < dim; ++j)
    v.segment(j + 1, dim - j - 1) -= v(j) * k.col(j).segment(j + 1, dim - j - 1);
  for (int j = 0; j < dim; ++j) v(j) /= k(j, j);
  for (int j = dim - 2; j >= 0; --j) {
    v(j) -= k.col(j).segment(j + 1, dim - j - 1).dot(v.segment(j + 1, dim - j - 1));
  }
}

// Solves rows 1–6 for the right-hand side `p` (fields x, ye, sl, su, zl, zu
// hold p1..p6) into `d`.
void SolveNewton(Ws& ws, const Sizes& sz, const Vectors& p, Vectors& d) {
  const int n = sz.n;
  for (int i = 0; i < ws.m; ++i) {
    double wi = 0.0;
    if (ws.has_u[i]) wi += (p.zu(i) + ws.ip_zu(i) * p.su(i)) / ws.ip_su(i);
    if (ws.has_l[i]) wi -= (p.zl(i) + ws.ip_zl(i) * p.sl(i)) / ws.ip_sl(i);
    ws.ip_w(i) = wi;
  }
  ws.ip_kr.head(n) = p.x;
  ws.ip_kr.head(n).noalias() -= ws.at * ws.ip_w;
  for (int e = 0; e < sz.me; ++e) ws.ip_kr(n + e) = p.ye(ws.eq_rows[e]);
  SolveLdl(ws.kkt, sz.dim(), ws.ip_kr);
  d.x = ws.ip_kr.head(n);
  for (int e = 0; e < sz.me; ++e) d.ye(ws.eq_rows[e]) = ws.ip_kr(n + e);
  ws.ip_ad.noalias() = ws.at.transpose() * d.x;
  for (int i = 0; i < ws.m; ++i) {
    if (ws.has_l[i]) {
      d.sl(i) = ws.ip_ad(i) - p.sl(i);
      d.zl(i) = (p.zl(i) - ws.ip_zl(i) * d.sl(i)) / ws.ip_sl(i);
    }
    if (ws.has_u[i]) {
      d.su(i) = -ws.ip_ad(i) - p.su(i);
      d.zu(i) = (p.zu(i) - ws.ip_zu(i) * d.su(i)) / ws.ip_su(i);
    }
  }
}

// ytot(i) = ye_i on equality rows, zu_i − zl_i elsewhere (of an iterate or direction);
// a side without a bound contributes nothing (its entries are never written,
// so they may hold values of an earlier solve).
void Composite(const Ws& ws, const Eigen::VectorXd& ye, const Eigen::VectorXd& zl,
               const Eigen::VectorXd& zu, Eigen::VectorXd& ytot) {
  for (int i = 0; i < ws.m; ++i) {
    ytot(i) =
        ws.eq_index[i] >= 0 ? ye(i) : (ws.has_u[i] ? zu(i) : 0.0) - (ws.has_l[i] ? zl(i) : 0.0);
  }
}

// r = p − M·d for the Newton matrix M of rows 1–6.
void NewtonResidual(Ws& ws, const Vectors& p, const Vectors& d, Vectors& r) {
  Composite(ws, d.ye, d.zl, d.zu, ws.ip_w);
  r.x = p.x;
  r.x.noalias() -= ws.h * d.x;
  r.x.noalias() -= ws.at * ws.ip_w;
  ws.ip_ad.noalias() = ws.at.transpose() * d.x;
  for (int i = 0; i < ws.m; ++i) {
    if (ws.eq_index[i] >= 0) r.ye(i) = p.ye(i) - ws.ip_ad(i);
    if (ws.has_l[i]) {
      r.sl(i) = p.sl(i) - (ws.ip_ad(i) - d.sl(i));
      r.zl(i) = p.zl(i) - (ws.ip_zl(i) * d.sl(i) + ws.ip_sl(i) * d.zl(i));
    }
    if (ws.has_u[i]) {
      r.su(i) = p.su(i) - (-ws.ip_ad(i) - d.su(i));
      r.zu(i) = p.zu(i) - (ws.ip_zu(i) * d.su(i) + ws.ip_su(i) * d.zu(i));
    }
  }
}

// ws.ip_dir = M⁻¹ ws.ip_rhs with refinement on the full Newton system.
void Direction(Ws& ws, const Sizes& sz) {
  SolveNewton(ws, sz, ws.ip_rhs, ws.ip_dir);
  for (int it = 0; it < kNewtonRefinement; ++it) {
    NewtonResidual(ws, ws.ip_rhs, ws.ip_dir, ws.ip_res);
    SolveNewton(ws, sz, ws.ip_res, ws.ip_corr);
    ws.ip_dir.x += ws.ip_corr.x;
    for (int i = 0; i < ws.m; ++i) {
      if (ws.eq_index[i] >= 0) ws.ip_dir.ye(i) += ws.ip_corr.ye(i);
      if (ws.has_l[i]) {
        ws.ip_dir.sl(i) += ws.ip_corr.sl(i);
        ws.ip_dir.zl(i) += ws.ip_corr.zl(i);
      }
      if (ws.has_u[i]) {
        ws.ip_dir.su(i) += ws.ip_corr.su(i);
        ws.ip_dir.zu(i) += ws.ip_corr.zu(i);
      }
    }
  }
}

// Largest α ≤ 1 keeping s, z ≥ 0 along ws.ip_dir.
double MaxStep(const Ws& ws) {
  double alpha = 1.0;
  auto limit = [&alpha](double v, double dv) {
    if (dv < 0.0) alpha = std::min(alpha, -v / dv);
  };
  const Vectors& d = ws.ip_dir;
  for (int i = 0; i < ws.m; ++i) {
    if (ws.has_l[i]) {
      limit(ws.ip_sl(i), d.sl(i));
      limit(ws.ip_zl(i), d.zl(i));
    }
    if (ws.has_u[i]) {
      limit(ws.ip_su(i), d.su(i));
      limit(ws.ip_zu(i), d.zu(i));
    }
  }
  return alpha;
}

// Σ (s + αΔs)(z + αΔz) over all finite sides.
double Complementarity(const Ws& ws, double alpha) {
  const Vectors& d = ws.ip_dir;
  double sum = 0.0;
  for (int i = 0; i < ws.m; ++i) {
    if (ws.has_l[i]) sum += (ws.ip_sl(i) + alpha * d.sl(i)) * (ws.ip_zl(i) + alpha * d.zl(i));
    if (ws.has_u[i]) sum += (ws.ip_su(i) + alpha * d.su(i)) * (ws.ip_zu(i) + alpha * d.zu(i));
  }
  return sum;
}

// Right-hand side p1..p4 = −(residuals of rows 1–4) at the current iterate;
// p5, p6 = ξ are set by the caller.
void ResidualRhs(Ws& ws) {
  Vectors& p = ws.ip_rhs;
  Composite(ws, ws.ip_ye, ws.ip_zl, ws.ip_zu, ws.ip_ytot);
  p.x = -ws.g;  // (a negated product would evaluate into a temporary)
  p.x.noalias() -= ws.h * ws.ip_x;
  p.x.noalias() -= ws.at * ws.ip_ytot;
  ws.ip_ad.noalias() = ws.at.transpose() * ws.ip_x;
  for (int i = 0; i < ws.m; ++i) {
    const double a_x = ws.ip_ad(i);
    p.ye(i) = ws.eq_index[i] >= 0 ? ws.l(i) - a_x : 0.0;
    p.sl(i) = ws.has_l[i] ? -(a_x - ws.l(i) - ws.ip_sl(i)) : 0.0;
    p.su(i) = ws.has_u[i] ? -(ws.u(i) - a_x - ws.ip_su(i)) : 0.0;
  }
}

void WriteSummary(Ws& ws, QpStatus status, int iterations, QpSummary& summary) {
  summary.status = status;
  summary.iterations = iterations;
  summary.outer_iterations = 1;
  if (!ws.x.allFinite() || !ws.y.allFinite()) {
    ws.x.setZero();
    ws.y.setZero();
    summary.status = QpStatus::kNumericalFailure;
  }
  const KktCheck kkt = EvaluateKkt(ws, ws.x, ws.y);
  int active = 0;
  for (int i = 0; i < ws.m; ++i) {  // rows at a bound with a multiplier pushing on it
    std::int8_t side = 0;
    if (ws.y(i) > 0.0 && ws.u(i) - ws.ax(i) <= kkt.primal_tol) side = 1;
    if (ws.y(i) < 0.0 && ws.ax(i) - ws.l(i) <= kkt.primal_tol) side = -1;
    ws.active[i] = side;
    active += side != 0;
  }
  summary.active_constraints = active;
  summary.objective = kkt.finite ? kkt.objective : 0.0;
  summary.primal_residual = kkt.primal;
  summary.dual_residual = kkt.dual;
  summary.complementarity = kkt.complementarity;
  ws.have_solution = summary.status != QpStatus::kNumericalFailure;
}

}  // namespace

QpSummary SolveInteriorPoint(Ws& ws) noexcept {
  QpSummary summary;
  const int n = ws.n, m = ws.m;
  Sizes sz{n, m, 0, 0};
  // Zero rows hold or fail regardless of x: they leave no interior, so they
  // are left out (or certify infeasibility at once when violated by more than
  // the primal tolerance).
  int violated_zero_row = -1;
  for (int i = 0; i < m; ++i) {
    const bool zero = ws.row_norm(i) == 0.0;
    const double tol = ws.settings.eps_abs;
    if (zero && (ws.l(i) > tol || ws.u(i) < -tol)) violated_zero_row = i;
    const bool eq = !zero && ws.l(i) == ws.u(i);
    ws.eq_index[i] = eq ? sz.me : -1;
    if (eq) ws.eq_rows[sz.me++] = i;
    ws.has_l[i] = !zero && !eq && ws.l(i) > -kInf;
    ws.has_u[i] = !zero && !eq && ws.u(i) < kInf;
    sz.nc += ws.has_l[i] + ws.has_u[i];
  }
  const bool warm = ws.have_solution && (ws.settings.warm_start || ws.warm_pending);
  ws.warm_pending = false;
  // Direction buffers start clean: rows may have changed kind since the last
  // solve (bound added or removed, equality or not).
  for (Vectors* v : {&ws.ip_dir, &ws.ip_corr, &ws.ip_rhs, &ws.ip_res}) v->SetZero();
  if (violated_zero_row >= 0) {
    ws.x.setZero();
    ws.y.setZero();
    ws.y(violated_zero_row) = ws.l(violated_zero_row) > 0.0 ? -1.0 : 1.0;
    WriteSummary(ws, QpStatus::kPrimalInfeasible, 0, summary);
    return summary;
  }
  const double h_scale = std::max(1.0, ws.h.diagonal().cwiseAbs().maxCoeff());
  const double reg_p = kRegPrimal * h_scale;
  const double reg_d = kRegDual;

  // Starting point (after Mehrotra 1992): x̂ minimises ½xᵀHx + gᵀx +
  // ½·prox·‖x‖² + ½ Σ (distance of each finite side to its bound)², subject to
  // the equalities; s, z are then shifted positive. A warm start replaces x̂.
  for (int i = 0; i < m; ++i) {
    ws.ip_sl(i) = ws.ip_su(i) = 1.0;
    ws.ip_zl(i) = ws.has_l[i] ? 1.0 : 0.0;
    ws.ip_zu(i) = ws.has_u[i] ? 1.0 : 0.0;
  }
  ws.ip_ye.setZero();
  if (warm) {
    ws.ip_x = ws.x;
  } else {
    ws.ip_x.setZero();
    Assemble(ws, sz, kInitialProx * h_scale, reg_p, reg_d);
    FactorLdl(ws.kkt, sz.dim(), n, reg_p, reg_d);
    ResidualRhs(ws);
    for (int i = 0; i < m; ++i) {
      ws.ip_rhs.zl(i) = ws.has_l[i] ? -1.0 : 0.0;  // ξ = −s∘z (target s∘z = 0)
      ws.ip_rhs.zu(i) = ws.has_u[i] ? -1.0 : 0.0;
    }
    SolveNewton(ws, sz, ws.ip_rhs, ws.ip_dir);
    ws.ip_x = ws.ip_dir.x;
  }
  ws.ip_ad.noalias() = ws.at.transpose() * ws.ip_x;
  double min_s = kInf;
  for (int i = 0; i < m; ++i) {
    if (ws.has_l[i]) min_s = std::min(min_s, ws.ip_ad(i) - ws.l(i));
    if (ws.has_u[i]) min_s = std::min(min_s, ws.u(i) - ws.ip_ad(i));
  }
  const double shift = std::max(kInitialSlack, -1.5 * min_s);
  for (int i = 0; i < m; ++i) {
    if (ws.has_l[i]) {
      ws.ip_sl(i) = std::max(ws.ip_ad(i) - ws.l(i), 0.0) + shift;
      ws.ip_zl(i) = shift;
    }
    if (ws.has_u[i]) {
      ws.ip_su(i) = std::max(ws.u(i) - ws.ip_ad(i), 0.0) + shift;
      ws.ip_zu(i) = shift;
    }
  }
  ws.ip_dytot.setZero();
  ws.ip_dir.x.setZero();

  QpStatus status = QpStatus::kMaxIterations;
  const int cap = std::min(ws.settings.max_iterations, ws.settings.max_ipm_iterations);
  int iter = 0;
  for (;; ++iter) {
    ResidualRhs(ws);  // also ip_ytot
    const KktCheck kkt = EvaluateKkt(ws, ws.ip_x, ws.ip_ytot);
    if (!kkt.finite) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    if (kkt.Ok()) {
      status = QpStatus::kSolved;
      break;
    }
    if (iter > 0 && IsInfeasibilityCertificate(ws, ws.ip_dytot)) {
      status = QpStatus::kPrimalInfeasible;
      break;
    }
    if (iter > 0 && IsUnboundedDirection(ws, ws.ip_dir.x)) {
      status = QpStatus::kDualInfeasible;
      break;
    }
    if (iter >= cap) {
      status = QpStatus::kMaxIterations;
      break;
    }
    const double mu = sz.nc > 0 ? Complementarity(ws, 0.0) / sz.nc : 0.0;
    Assemble(ws, sz, 0.0, reg_p, reg_d);
    FactorLdl(ws.kkt, sz.dim(), n, reg_p, reg_d);

    // Predictor (affine scaling): ξ = −s∘z.
    for (int i = 0; i < m; ++i) {
      ws.ip_rhs.zl(i) = ws.has_l[i] ? -ws.ip_sl(i) * ws.ip_zl(i) : 0.0;
      ws.ip_rhs.zu(i) = ws.has_u[i] ? -ws.ip_su(i) * ws.ip_zu(i) : 0.0;
    }
    Direction(ws, sz);
    double sigma = 0.0;
    if (sz.nc > 0 && mu > 0.0) {
      const double alpha_aff = MaxStep(ws);
      const double mu_aff = Complementarity(ws, alpha_aff) / sz.nc;
      sigma = std::clamp(std::pow(mu_aff / mu, 3), 0.0, 1.0);
      // Corrector: ξ = σμ − s∘z − Δsᵃ∘Δzᵃ.
      for (int i = 0; i < m; ++i) {
        const double cl = ws.ip_dir.sl(i) * ws.ip_dir.zl(i);
        const double cu = ws.ip_dir.su(i) * ws.ip_dir.zu(i);
        ws.ip_rhs.zl(i) = ws.has_l[i] ? sigma * mu - ws.ip_sl(i) * ws.ip_zl(i) - cl : 0.0;
        ws.ip_rhs.zu(i) = ws.has_u[i] ? sigma * mu - ws.ip_su(i) * ws.ip_zu(i) - cu : 0.0;
      }
      Direction(ws, sz);
    }
    const double alpha = std::min(1.0, kStepFraction * MaxStep(ws));
    if (!(alpha > 0.0) || !ws.ip_dir.x.allFinite()) {
      status = QpStatus::kNumericalFailure;
      break;
    }
    const Vectors& d = ws.ip_dir;
    ws.ip_x += alpha * d.x;
    for (int i = 0; i < m; ++i) {
      if (ws.eq_index[i] >= 0) ws.ip_ye(i) += alpha * d.ye(i);
      if (ws.has_l[i]) {
        ws.ip_sl(i) += alpha * d.sl(i);
        ws.ip_zl(i) += alpha * d.zl(i);
      }
      if (ws.has_u[i]) {
        ws.ip_su(i) += alpha * d.su(i);
        ws.ip_zu(i) += alpha * d.zu(i);
      }
    }
    Composite(ws, d.ye, d.zl, d.zu, ws.ip_dytot);
  }

  if (status == QpStatus::kPrimalInfeasible) {
    ws.x = ws.ip_x;
    ws.y = ws.ip_dytot / ws.ip_dytot.lpNorm<Eigen::Infinity>();
  } else if (status == QpStatus::kDualInfeasible) {
    ws.x = ws.ip_dir.x / ws.ip_dir.x.lpNorm<Eigen::Infinity>();
    ws.y.setZero();
  } else {
    ws.x = ws.ip_x;
    ws.y = ws.ip_ytot;
  }
  WriteSummary(ws, status, iter, summary);
  return summary;
}

}  // namespace fmpc::qp::internal
