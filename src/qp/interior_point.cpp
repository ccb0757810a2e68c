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
using Vectors = IpmVectors;

constexpr double kRegPrimal = 1e-9;     // δ relative to max(1, max H_ii)
constexpr double kRegDual = 1e-9;       // δ_E
constexpr int kNewtonRefinement = 2;    // refinement steps on the full Newton system
constexpr double kStepFraction = 0.99;  // fraction to the boundary
constexpr double kInitialSlack = 1.0;   // lower limit of the starting s and z
constexpr double kInitialProx = 1.0;    // proximal weight (× max(1, max H_ii)) of the start solve

// Lower triangle of the reduced matrix [H + AᵀDA + (prox + δ)I, A_Eᵀ; A_E, −δ_E I]
// at the iterate pt into k (factorised in place next). nonzero: scratch (n).
void Assemble(const ProblemData& pd, const IpmRows& rows, const Vectors& pt, double prox,
              double reg_p, double reg_d, Matrix& k, std::span<int> nonzero) {
  const int n = pd.n();
  for (int j = 0; j < n; ++j) {
    k.col(j).segment(j, n - j) = pd.h.col(j).tail(n - j);
    k(j, j) += prox;
  }
  for (int i = 0; i < pd.m(); ++i) {
    double di = 0.0;
    if (rows.has_l[i]) di += pt.zl(i) / pt.sl(i);
    if (rows.has_u[i]) di += pt.zu(i) / pt.su(i);
    if (di == 0.0) continue;
    const auto a = pd.at.col(i);
    int nnz = 0;
    for (int j = 0; j < n; ++j) {
      if (a(j) != 0.0) nonzero[nnz++] = j;
    }
    for (int p = 0; p < nnz; ++p) {
      const int jc = nonzero[p];
      const double s = di * a(jc);
      for (int q = p; q < nnz; ++q) k(nonzero[q], jc) += s * a(nonzero[q]);
    }
  }
  for (int e = 0; e < rows.me; ++e) {
    const auto a = pd.at.col(rows.eq_rows[e]);
    for (int j = 0; j < n; ++j) k(n + e, j) = a(j);
    for (int c = n; c <= n + e; ++c) k(n + e, c) = 0.0;
  }
  for (int j = 0; j < n; ++j) k(j, j) += reg_p;
  for (int e = 0; e < rows.me; ++e) k(n + e, n + e) -= reg_d;
}

// In-place LDLᵀ of the lower triangle (right-looking, column operations). A
// pivot of the wrong sign is replaced by ±reg (n positive pivots, then negative).
void FactorLdl(Matrix& k, int dim, int n, double reg_p, double reg_d) {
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
void SolveLdl(const Matrix& k, int dim, Vector& v) {
  for (int j = 0; j + 1 < dim; ++j)
    v.segment(j + 1, dim - j - 1) -= v(j) * k.col(j).segment(j + 1, dim - j - 1);
  for (int j = 0; j < dim; ++j) v(j) /= k(j, j);
  for (int j = dim - 2; j >= 0; --j) {
    v(j) -= k.col(j).segment(j + 1, dim - j - 1).dot(v.segment(j + 1, dim - j - 1));
  }
}

// The Newton system (rows 1–6) at the iterate: what every solve with it reads.
struct NewtonSystem {
  const ProblemData& pd;
  const IpmRows& rows;
  const Vectors& pt;  // the iterate (s, z enter rows 5, 6)
  const Matrix& kkt;  // LDLᵀ of the reduced matrix at pt
};

// Solves rows 1–6 for the right-hand side `p` (fields x, ye, sl, su, zl, zu
// hold p1..p6) into `d`.
void SolveNewton(const NewtonSystem& sys, const Vectors& p, Vectors& d, NewtonScratch& s) {
  const ProblemData& pd = sys.pd;
  const IpmRows& rows = sys.rows;
  const Vectors& pt = sys.pt;
  const int n = pd.n();
  for (int i = 0; i < pd.m(); ++i) {
    double wi = 0.0;
    if (rows.has_u[i]) wi += (p.zu(i) + pt.zu(i) * p.su(i)) / pt.su(i);
    if (rows.has_l[i]) wi -= (p.zl(i) + pt.zl(i) * p.sl(i)) / pt.sl(i);
    s.w(i) = wi;
  }
  s.reduced.head(n) = p.x;
  s.reduced.head(n).noalias() -= pd.at * s.w;
  for (int e = 0; e < rows.me; ++e) s.reduced(n + e) = p.ye(rows.eq_rows[e]);
  SolveLdl(sys.kkt, n + rows.me, s.reduced);
  d.x = s.reduced.head(n);
  for (int e = 0; e < rows.me; ++e) d.ye(rows.eq_rows[e]) = s.reduced(n + e);
  s.ad.noalias() = pd.at.transpose() * d.x;
  for (int i = 0; i < pd.m(); ++i) {
    if (rows.has_l[i]) {
      d.sl(i) = s.ad(i) - p.sl(i);
      d.zl(i) = (p.zl(i) - pt.zl(i) * d.sl(i)) / pt.sl(i);
    }
    if (rows.has_u[i]) {
      d.su(i) = -s.ad(i) - p.su(i);
      d.zu(i) = (p.zu(i) - pt.zu(i) * d.su(i)) / pt.su(i);
    }
  }
}

// ytot(i) = ye_i on equality rows, zu_i − zl_i elsewhere (of an iterate or direction);
// a side without a bound contributes nothing (its entries are never written,
// so they may hold values of an earlier solve).
void Composite(const IpmRows& rows, const Vector& ye, const Vector& zl, const Vector& zu,
               Vector& ytot) {
  for (int i = 0; i < ytot.size(); ++i) {
    ytot(i) = rows.eq_index[i] >= 0 ? ye(i)
                                    : (rows.has_u[i] ? zu(i) : 0.0) - (rows.has_l[i] ? zl(i) : 0.0);
  }
}

// r = p − M·d for the Newton matrix M of rows 1–6.
void NewtonResidual(const NewtonSystem& sys, const Vectors& p, const Vectors& d, Vectors& r,
                    NewtonScratch& s) {
  const ProblemData& pd = sys.pd;
  const IpmRows& rows = sys.rows;
  const Vectors& pt = sys.pt;
  Composite(rows, d.ye, d.zl, d.zu, s.w);
  r.x = p.x;
  r.x.noalias() -= pd.h * d.x;
  r.x.noalias() -= pd.at * s.w;
  s.ad.noalias() = pd.at.transpose() * d.x;
  for (int i = 0; i < pd.m(); ++i) {
    if (rows.eq_index[i] >= 0) r.ye(i) = p.ye(i) - s.ad(i);
    if (rows.has_l[i]) {
      r.sl(i) = p.sl(i) - (s.ad(i) - d.sl(i));
      r.zl(i) = p.zl(i) - (pt.zl(i) * d.sl(i) + pt.sl(i) * d.zl(i));
    }
    if (rows.has_u[i]) {
      r.su(i) = p.su(i) - (-s.ad(i) - d.su(i));
      r.zu(i) = p.zu(i) - (pt.zu(i) * d.su(i) + pt.su(i) * d.zu(i));
    }
  }
}

// dir = M⁻¹ rhs with refinement on the full Newton system (corr, res: scratch).
void Direction(const NewtonSystem& sys, const Vectors& rhs, Vectors& dir, Vectors& corr,
               Vectors& res, NewtonScratch& s) {
  const IpmRows& rows = sys.rows;
  SolveNewton(sys, rhs, dir, s);
  for (int it = 0; it < kNewtonRefinement; ++it) {
    NewtonResidual(sys, rhs, dir, res, s);
    SolveNewton(sys, res, corr, s);
    dir.x += corr.x;
    for (int i = 0; i < sys.pd.m(); ++i) {
      if (rows.eq_index[i] >= 0) dir.ye(i) += corr.ye(i);
      if (rows.has_l[i]) {
        dir.sl(i) += corr.sl(i);
        dir.zl(i) += corr.zl(i);
      }
      if (rows.has_u[i]) {
        dir.su(i) += corr.su(i);
        dir.zu(i) += corr.zu(i);
      }
    }
  }
}

// Largest α ≤ 1 keeping s, z ≥ 0 of pt along d.
double MaxStep(const IpmRows& rows, const Vectors& pt, const Vectors& d) {
  double alpha = 1.0;
  auto limit = [&alpha](double v, double dv) {
    if (dv < 0.0) alpha = std::min(alpha, -v / dv);
  };
  for (int i = 0; i < pt.sl.size(); ++i) {
    if (rows.has_l[i]) {
      limit(pt.sl(i), d.sl(i));
      limit(pt.zl(i), d.zl(i));
    }
    if (rows.has_u[i]) {
      limit(pt.su(i), d.su(i));
      limit(pt.zu(i), d.zu(i));
    }
  }
  return alpha;
}

// Σ (s + αΔs)(z + αΔz) over all finite sides of pt, Δ = d.
double Complementarity(const IpmRows& rows, const Vectors& pt, const Vectors& d, double alpha) {
  double sum = 0.0;
  for (int i = 0; i < pt.sl.size(); ++i) {
    if (rows.has_l[i]) sum += (pt.sl(i) + alpha * d.sl(i)) * (pt.zl(i) + alpha * d.zl(i));
    if (rows.has_u[i]) sum += (pt.su(i) + alpha * d.su(i)) * (pt.zu(i) + alpha * d.zu(i));
  }
  return sum;
}

// Right-hand side p1..p4 = −(residuals of rows 1–4) at the iterate pt into p,
// and its composite multiplier y (m); p5, p6 = ξ are set by the caller.
// ad: scratch (m).
void ResidualRhs(const ProblemData& pd, const IpmRows& rows, const Vectors& pt, Vectors& p,
                 Vector& y, Vector& ad) {
  Composite(rows, pt.ye, pt.zl, pt.zu, y);
  p.x = -pd.g;  // (a negated product would evaluate into a temporary)
  p.x.noalias() -= pd.h * pt.x;
  p.x.noalias() -= pd.at * y;
  ad.noalias() = pd.at.transpose() * pt.x;
  for (int i = 0; i < pd.m(); ++i) {
    const double a_x = ad(i);
    p.ye(i) = rows.eq_index[i] >= 0 ? pd.l(i) - a_x : 0.0;
    p.sl(i) = rows.has_l[i] ? -(a_x - pd.l(i) - pt.sl(i)) : 0.0;
    p.su(i) = rows.has_u[i] ? -(pd.u(i) - a_x - pt.su(i)) : 0.0;
  }
}

// Summary of the solution ws.x, ws.y (zeroed when not finite); the active
// set is read off A·x, which EvaluateKkt leaves in ws.products.ax.
void WriteSummary(Ws& ws, QpStatus status, int iterations, QpSummary& summary) {
  const ProblemData& pd = ws.problem;
  summary.status = status;
  summary.iterations = iterations;
  summary.outer_iterations = 1;
  if (!ws.x.allFinite() || !ws.y.allFinite()) {
    ws.x.setZero();
    ws.y.setZero();
    summary.status = QpStatus::kNumericalFailure;
  }
  const KktCheck kkt = EvaluateKkt(pd, ws.settings, ws.x, ws.y, ws.products);
  const Vector& ax = ws.products.ax;
  int active = 0;
  for (int i = 0; i < ws.m; ++i) {  // rows at a bound with a multiplier pushing on it
    std::int8_t side = 0;
    if (ws.y(i) > 0.0 && pd.u(i) - ax(i) <= kkt.primal_tol) side = 1;
    if (ws.y(i) < 0.0 && ax(i) - pd.l(i) <= kkt.primal_tol) side = -1;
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

// Sorts the rows into equalities and finite sides (ws.ipm.rows). Zero rows
// hold or fail regardless of x: they leave no interior, so they are left out;
// returns the last one violated by more than the primal tolerance, or −1.
int ClassifyRows(Ws& ws) {
  const ProblemData& pd = ws.problem;
  IpmRows& rows = ws.ipm.rows;
  rows.me = 0;
  rows.nc = 0;
  int violated_zero_row = -1;
  for (int i = 0; i < ws.m; ++i) {
    const bool zero = pd.row_norm(i) == 0.0;
    const double tol = ws.settings.eps_abs;
    if (zero && (pd.l(i) > tol || pd.u(i) < -tol)) violated_zero_row = i;
    const bool eq = !zero && pd.l(i) == pd.u(i);
    rows.eq_index[i] = eq ? rows.me : -1;
    if (eq) rows.eq_rows[rows.me++] = i;
    rows.has_l[i] = !zero && !eq && pd.l(i) > -kInf;
    rows.has_u[i] = !zero && !eq && pd.u(i) < kInf;
    rows.nc += rows.has_l[i] + rows.has_u[i];
  }
  return violated_zero_row;
}

// Regularisation and the reduced system's size, fixed over one solve.
struct Factoring {
  double h_scale;  // max(1, max |H_ii|)
  double reg_p;    // δ
  double reg_d;    // δ_E
  int dim;         // n + m_E
};

// Starting point (after Mehrotra 1992): x̂ minimises ½xᵀHx + gᵀx +
// ½·prox·‖x‖² + ½ Σ (distance of each finite side to its bound)², subject to
// the equalities; s, z are then shifted positive. Every solve starts here: a
// previous solution as x̂ (with s, z reset) stalled in the MPCs' closed loops
// (docs/qp.md §5).
void StartingPoint(Ws& ws, const NewtonSystem& sys, const Factoring& fa) {
  const ProblemData& pd = ws.problem;
  IpmState& ipm = ws.ipm;
  const IpmRows& rows = ipm.rows;
  Vectors& pt = ipm.point;
  NewtonScratch& scratch = ipm.scratch;
  const int m = ws.m;
  for (int i = 0; i < m; ++i) {
    pt.sl(i) = pt.su(i) = 1.0;
    pt.zl(i) = rows.has_l[i] ? 1.0 : 0.0;
    pt.zu(i) = rows.has_u[i] ? 1.0 : 0.0;
  }
  pt.ye.setZero();
  pt.x.setZero();
  Assemble(pd, rows, pt, kInitialProx * fa.h_scale, fa.reg_p, fa.reg_d, ipm.kkt, scratch.nonzero);
  FactorLdl(ipm.kkt, fa.dim, ws.n, fa.reg_p, fa.reg_d);
  ResidualRhs(pd, rows, pt, ipm.rhs, ipm.y, scratch.ad);
  for (int i = 0; i < m; ++i) {
    ipm.rhs.zl(i) = rows.has_l[i] ? -1.0 : 0.0;  // ξ = −s∘z (target s∘z = 0)
    ipm.rhs.zu(i) = rows.has_u[i] ? -1.0 : 0.0;
  }
  SolveNewton(sys, ipm.rhs, ipm.dir, scratch);
  pt.x = ipm.dir.x;
  scratch.ad.noalias() = pd.at.transpose() * pt.x;
  double min_s = kInf;
  for (int i = 0; i < m; ++i) {
    if (rows.has_l[i]) min_s = std::min(min_s, scratch.ad(i) - pd.l(i));
    if (rows.has_u[i]) min_s = std::min(min_s, pd.u(i) - scratch.ad(i));
  }
  const double shift = std::max(kInitialSlack, -1.5 * min_s);
  for (int i = 0; i < m; ++i) {
    if (rows.has_l[i]) {
      pt.sl(i) = std::max(scratch.ad(i) - pd.l(i), 0.0) + shift;
      pt.zl(i) = shift;
    }
    if (rows.has_u[i]) {
      pt.su(i) = std::max(pd.u(i) - scratch.ad(i), 0.0) + shift;
      pt.zu(i) = shift;
    }
  }
  ipm.dy.setZero();
  ipm.dir.x.setZero();
}

// One predictor–corrector step from the iterate, whose residuals are in
// ws.ipm.rhs (p1..p4); mu: its mean complementarity. False on a numerical
// failure (no positive step or a non-finite direction).
bool MehrotraStep(Ws& ws, const NewtonSystem& sys, const Factoring& fa, double mu) {
  const ProblemData& pd = ws.problem;
  IpmState& ipm = ws.ipm;
  const IpmRows& rows = ipm.rows;
  Vectors& pt = ipm.point;
  NewtonScratch& scratch = ipm.scratch;
  const int m = ws.m;
  Assemble(pd, rows, pt, 0.0, fa.reg_p, fa.reg_d, ipm.kkt, scratch.nonzero);
  FactorLdl(ipm.kkt, fa.dim, ws.n, fa.reg_p, fa.reg_d);

  // Predictor (affine scaling): ξ = −s∘z.
  for (int i = 0; i < m; ++i) {
    ipm.rhs.zl(i) = rows.has_l[i] ? -pt.sl(i) * pt.zl(i) : 0.0;
    ipm.rhs.zu(i) = rows.has_u[i] ? -pt.su(i) * pt.zu(i) : 0.0;
  }
  Direction(sys, ipm.rhs, ipm.dir, ipm.corr, ipm.res, scratch);
  if (rows.nc > 0 && mu > 0.0) {
    const double alpha_aff = MaxStep(rows, pt, ipm.dir);
    const double mu_aff = Complementarity(rows, pt, ipm.dir, alpha_aff) / rows.nc;
    const double sigma = std::clamp(std::pow(mu_aff / mu, 3), 0.0, 1.0);
    // Corrector: ξ = σμ − s∘z − Δsᵃ∘Δzᵃ.
    for (int i = 0; i < m; ++i) {
      const double cl = ipm.dir.sl(i) * ipm.dir.zl(i);
      const double cu = ipm.dir.su(i) * ipm.dir.zu(i);
      ipm.rhs.zl(i) = rows.has_l[i] ? sigma * mu - pt.sl(i) * pt.zl(i) - cl : 0.0;
      ipm.rhs.zu(i) = rows.has_u[i] ? sigma * mu - pt.su(i) * pt.zu(i) - cu : 0.0;
    }
    Direction(sys, ipm.rhs, ipm.dir, ipm.corr, ipm.res, scratch);
  }
  const double alpha = std::min(1.0, kStepFraction * MaxStep(rows, pt, ipm.dir));
  if (!(alpha > 0.0) || !ipm.dir.x.allFinite()) return false;
  const Vectors& d = ipm.dir;
  pt.x += alpha * d.x;
  for (int i = 0; i < m; ++i) {
    if (rows.eq_index[i] >= 0) pt.ye(i) += alpha * d.ye(i);
    if (rows.has_l[i]) {
      pt.sl(i) += alpha * d.sl(i);
      pt.zl(i) += alpha * d.zl(i);
    }
    if (rows.has_u[i]) {
      pt.su(i) += alpha * d.su(i);
      pt.zu(i) += alpha * d.zu(i);
    }
  }
  Composite(rows, d.ye, d.zl, d.zu, ipm.dy);
  return true;
}

// Iterates from the starting point until a termination test holds; returns
// the status, the iteration count in iter.
QpStatus Iterate(Ws& ws, const NewtonSystem& sys, const Factoring& fa, int& iter) {
  const ProblemData& pd = ws.problem;
  IpmState& ipm = ws.ipm;
  const IpmRows& rows = ipm.rows;
  const double inf_tol = ws.settings.infeasibility_tol;
  const int cap = std::min(ws.settings.max_iterations, ws.settings.max_ipm_iterations);
  for (iter = 0;; ++iter) {
    ResidualRhs(pd, rows, ipm.point, ipm.rhs, ipm.y, ipm.scratch.ad);
    const KktCheck kkt = EvaluateKkt(pd, ws.settings, ipm.point.x, ipm.y, ws.products);
    if (!kkt.finite) return QpStatus::kNumericalFailure;
    if (kkt.Ok()) return QpStatus::kSolved;
    if (iter > 0 && IsInfeasibilityCertificate(pd, inf_tol, ipm.dy, ws.products)) {
      return QpStatus::kPrimalInfeasible;
    }
    if (iter > 0 && IsUnboundedDirection(pd, inf_tol, ipm.dir.x,
                                         ipm.point.x.lpNorm<Eigen::Infinity>(), ws.products)) {
      return QpStatus::kDualInfeasible;
    }
    if (iter >= cap) return QpStatus::kMaxIterations;
    const double mu = rows.nc > 0 ? Complementarity(rows, ipm.point, ipm.dir, 0.0) / rows.nc : 0.0;
    if (!MehrotraStep(ws, sys, fa, mu)) return QpStatus::kNumericalFailure;
  }
}

}  // namespace

QpSummary SolveInteriorPoint(Ws& ws) noexcept {
  QpSummary summary;
  const ProblemData& pd = ws.problem;
  IpmState& ipm = ws.ipm;
  const int violated_zero_row = ClassifyRows(ws);
  ws.warm_pending = false;  // a warm start is not used (StartingPoint)
  // Direction buffers start clean: rows may have changed kind since the last
  // solve (bound added or removed, equality or not).
  for (Vectors* v : {&ipm.dir, &ipm.corr, &ipm.rhs, &ipm.res}) v->SetZero();
  if (violated_zero_row >= 0) {
    ws.x.setZero();
    ws.y.setZero();
    ws.y(violated_zero_row) = pd.l(violated_zero_row) > 0.0 ? -1.0 : 1.0;
    WriteSummary(ws, QpStatus::kPrimalInfeasible, 0, summary);
    return summary;
  }
  const double h_scale = std::max(1.0, pd.h.diagonal().cwiseAbs().maxCoeff());
  const Factoring fa{h_scale, kRegPrimal * h_scale, kRegDual, ws.n + ipm.rows.me};
  const NewtonSystem sys{pd, ipm.rows, ipm.point, ipm.kkt};
  StartingPoint(ws, sys, fa);
  int iter = 0;
  const QpStatus status = Iterate(ws, sys, fa, iter);
  if (status == QpStatus::kPrimalInfeasible) {
    ws.x = ipm.point.x;
    ws.y = ipm.dy / ipm.dy.lpNorm<Eigen::Infinity>();
  } else if (status == QpStatus::kDualInfeasible) {
    ws.x = ipm.dir.x / ipm.dir.x.lpNorm<Eigen::Infinity>();
    ws.y.setZero();
  } else {
    ws.x = ipm.point.x;
    ws.y = ipm.y;
  }
  WriteSummary(ws, status, iter, summary);
  return summary;
}

}  // namespace fmpc::qp::internal
