// Internal: the storage of one QpSolver, sized once at construction, and the
// routines of the two algorithms that work on it (see docs/qp.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::qp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

namespace internal {

/// L Lᵀ = H + diag(e), J0 = L⁻ᵀ. e is the proximal diagonal: zero when H is
/// safely positive definite, σ on the pivots that were numerically zero, or a
/// uniform shift τ when H had (slightly) negative curvature. See docs/qp.md.
struct HessianFactor {
  Eigen::MatrixXd lower;   ///< n×n, L in the lower triangle
  Eigen::MatrixXd j0;      ///< n×n, L⁻ᵀ (upper triangular)
  Eigen::VectorXd e;       ///< n, proximal diagonal
  bool has_prox = false;   ///< e ≠ 0: proximal outer iterations are needed
  bool nonconvex = false;  ///< H has a clearly negative eigenvalue
  bool valid = false;      ///< a factor of the current H exists
  double sigma = 0.0;      ///< proximal weight used on deficient pivots
  double shift = 0.0;      ///< uniform shift τ (0 unless H was indefinite)

  void Resize(int n);
  /// Factorises h (full symmetric, n×n). Never allocates, never throws.
  void Factorize(const Eigen::MatrixXd& h, const QpSettings& settings) noexcept;
};

/// KKT residuals of the original problem at (x, y) and the tolerances they
/// are compared against (QpSettings documents the formulas).
struct KktCheck {
  double primal = 0.0, dual = 0.0, complementarity = 0.0;
  double primal_tol = 0.0, dual_tol = 0.0, complementarity_tol = 0.0;
  double objective = 0.0;
  bool finite = true;
  [[nodiscard]] bool Ok() const noexcept {
    return finite && primal <= primal_tol && dual <= dual_tol &&
           complementarity <= complementarity_tol;
  }
};

}  // namespace internal

struct QpSolver::Workspace {
  Workspace(int n_in, int m_in, const QpSettings& s);

  int n;
  int m;
  QpSettings settings;

  // ---- problem data -------------------------------------------------------
  Eigen::MatrixXd h;            ///< n×n, symmetric
  Eigen::MatrixXd at;           ///< n×m, column i = row i of A
  Eigen::VectorXd row_norm;     ///< m, ‖a_i‖₂
  Eigen::VectorXd g;            ///< n
  Eigen::VectorXd l, u;         ///< m, ±inf for no bound
  bool data_finite = true;      ///< g, l, u passed to Solve(g,l,u) are usable
  bool bounds_crossed = false;  ///< some l_i > u_i passed to Solve(g,l,u)

  internal::HessianFactor factor;

  // ---- active-set (Goldfarb–Idnani) state ---------------------------------
  Eigen::MatrixXd j;                   ///< n×n, J = L⁻ᵀQ
  Eigen::MatrixXd r;                   ///< n×n, upper-triangular R (top-left q×q used)
  std::vector<int> w_row;              ///< n, active row of slot k < q
  std::vector<std::int8_t> w_side;     ///< n, +1 upper (u_i), −1 lower (l_i)
  Eigen::VectorXd w_u;                 ///< n, GI multiplier (≥ 0 on inequalities)
  std::vector<int> slot_of_row;        ///< m, slot or −1
  std::vector<std::int8_t> redundant;  ///< m, dependent equality skipped this run
  int q = 0;                           ///< active-set size
  bool jr_valid = false;               ///< J, R match W, the factor and A
  int updates = 0;                     ///< Givens add/drop updates since J was rebuilt from J0

  // ---- vectors of the active-set method (n or m) ----------------------------
  Eigen::VectorXd gi_x, d, z, rv, v, c, geff, xc, dx;
  Eigen::VectorXd ax;  ///< m

  // ---- interior-point workspace (sized only when the IPM is selected) --------
  /// One Newton direction, or a right-hand side of the Newton system.
  struct IpmVectors {
    Eigen::VectorXd x;               ///< n (Δx, or p1 of the stationarity row)
    Eigen::VectorXd ye;              ///< m (Δye, or p2 of the equality rows)
    Eigen::VectorXd sl, su, zl, zu;  ///< m (Δs, Δz, or p3..p6)
    void Resize(int n_in, int m_in);
    void SetZero() noexcept {
      x.setZero();
      ye.setZero();
      sl.setZero();
      su.setZero();
      zl.setZero();
      zu.setZero();
    }
  };
  Eigen::MatrixXd kkt;  ///< (n+m)×(n+m): reduced Newton matrix, LDLᵀ in place (lower)
  Eigen::VectorXd ip_x, ip_ye, ip_sl, ip_su, ip_zl, ip_zu;  ///< iterate (n, m, m...)
  IpmVectors ip_dir, ip_corr, ip_rhs, ip_res;      ///< direction, correction, rhs, residual
  Eigen::VectorXd ip_ytot, ip_dytot, ip_w, ip_ad;  ///< m
  Eigen::VectorXd ip_kr;                           ///< n+m (reduced right-hand side)
  std::vector<int> eq_rows, eq_index, nz;          ///< m, m, n
  std::vector<std::int8_t> has_l, has_u;           ///< m

  // ---- shared vectors for residuals ------------------------------------------
  Eigen::VectorXd hx, aty;  ///< n

  // ---- solution and warm start ----------------------------------------------
  Eigen::VectorXd x, y;             ///< n, m
  std::vector<std::int8_t> active;  ///< m
  bool have_solution = false;       ///< x, y, W come from a previous solve
  bool warm_pending = false;        ///< WarmStart() was called since
};

namespace internal {

/// Residuals of the original problem at (x, y). Uses ws.ax, ws.hx, ws.aty.
KktCheck EvaluateKkt(QpSolver::Workspace& ws, const Eigen::VectorXd& x,
                     const Eigen::VectorXd& y) noexcept;

/// Goldfarb–Idnani with proximal outer iterations. Writes ws.x, ws.y, ws.active.
QpSummary SolveActiveSet(QpSolver::Workspace& ws) noexcept;

/// Mehrotra predictor–corrector. Writes ws.x, ws.y, ws.active.
QpSummary SolveInteriorPoint(QpSolver::Workspace& ws) noexcept;

/// Forgets the GI active set (J, R are rebuilt from J0 at the next solve).
void ClearActiveSet(QpSolver::Workspace& ws) noexcept;

/// Tests d (n) as a dual-infeasibility certificate: Hd ≈ 0, gᵀd < 0, Ad in the
/// recession cone of [l, u]. Uses ws.hx, ws.ax.
bool IsUnboundedDirection(QpSolver::Workspace& ws, const Eigen::VectorXd& d) noexcept;

/// Tests dy (m) as a Farkas certificate of primal infeasibility: Aᵀdy ≈ 0 and
/// uᵀdy⁺ − lᵀdy⁻ < 0. Uses ws.aty.
bool IsInfeasibilityCertificate(QpSolver::Workspace& ws, const Eigen::VectorXd& dy) noexcept;

}  // namespace internal
}  // namespace fmpc::qp
