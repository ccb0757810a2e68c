// Dense convex QP solver (no vehicle knowledge), called by both MPCs every step.
//
//   minimise   ½ xᵀ H x + gᵀ x
//   subject to l ≤ A x ≤ u          (rows with l_i = u_i are equalities,
//                                    l_i = -inf / u_i = +inf allowed)
//
// x ∈ Rⁿ, H ∈ Rⁿˣⁿ symmetric positive semidefinite, A ∈ Rᵐˣⁿ. Multipliers y ∈ Rᵐ
// follow the convention  H x + g + Aᵀ y = 0,  y_i > 0 only where row i sits at
// u_i, y_i < 0 only where it sits at l_i.
//
// Three solvers behind one settings choice (see docs/qp.md for the maths):
//  - active_set (default): Goldfarb–Idnani dual active-set method on the cached
//    factor of H, warm-started from the previous active set; a singular H is
//    handled by partial proximal outer iterations (exact optimum, no drift).
//  - interior_point: Mehrotra predictor–corrector, for cross-checks and for
//    problems with many active constraints.
//  - dual_active_set: the dual active-set method with recursive LDLᵀ updates
//    of M_W M_Wᵀ, M = A L⁻ᵀ (Arnström–Bemporad–Axehill, DAQP) on the same
//    factor, warm start and proximal outer iterations as active_set.
//
// Usage (FMPC: constant H, a few rows of A change per step):
//   QpSolver qp(n, m, settings);      // allocates everything, in one block
//   (or QpSolver qp(n, m, settings, memory) in the caller's memory of
//    QpSolver::MemoryBytes(n, m, settings) bytes: no heap use at all)
//   qp.SetHessian(H);                 // factorises once
//   qp.SetConstraints(A);
//   every step: qp.SetConstraintRow(i, a_i) for the changed rows (or
//               UpdateConstraintRowHead(i, head) when only a leading part changes);
//               QpSummary s = qp.Solve(g, l, u);  qp.x(), qp.y()
// LTV MPC: call SetHessian(H) (refactorises into preallocated storage) and
// SetConstraints(A) every step before Solve; or UpdateHessianFactored(H, F, J)
// with the horizon's stage-wise factor (no Cholesky, no J to form; docs/qp.md §3.1).
// Receding horizon: the active set moves by one stage per step; calling
// ShiftWarmStart(rows_per_stage, vars_per_stage) before Solve starts from the
// previous solution shifted by one stage and saves most active-set changes
// (docs/qp.md §6).
//
// Errors: the constructor and every Set*/WarmStart call validate their input
// and throw fmpc::InputError naming the argument and index; none of them
// allocates after construction. Solve never throws, never allocates and never
// returns NaN; the outcome is the status of the returned summary.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "fmpc/common/options.hpp"

namespace fmpc::qp {

/// |bound| ≥ kInfiniteBound (or ±inf) means no bound: the 1e20 sentinel of the
/// problem files, tolerant of decimal round-off (files hold 9.999999999999998e19).
inline constexpr double kInfiniteBound = 0.999999999e20;

/// Outcome of a solve.
enum class QpStatus {
  kSolved,         ///< KKT residuals meet the tolerances of QpSettings
  kMaxIterations,  ///< iteration cap reached before the tolerances were met
  /// No x satisfies l ≤ Ax ≤ u: y() holds a Farkas certificate, except when
  /// Solve(g, l, u) was passed a row with l > u (then y() is 0).
  kPrimalInfeasible,
  kDualInfeasible,    ///< objective unbounded below (x() holds a recession direction)
  kNonConvex,         ///< H has a clearly negative eigenvalue
  kNumericalFailure,  ///< breakdown (non-finite data or iterates, lost accuracy)
};

/// "solved", "max_iterations", "primal_infeasible", "dual_infeasible",
/// "non_convex", "numerical_failure".
[[nodiscard]] const char* ToString(QpStatus status) noexcept;

enum class QpSolverKind { kActiveSet, kInteriorPoint, kDualActiveSet };

/// Solver options. kSolved requires (both solvers), with ‖·‖ = ∞-norm:
///   primal:  ‖Ax − Π[l,u](Ax)‖ ≤ eps_abs + eps_rel·max(‖Ax‖, ‖Π[l,u](Ax)‖)
///   dual:    ‖Hx + g + Aᵀy‖   ≤ eps_abs + eps_rel·max(‖Hx‖, ‖g‖, ‖Aᵀy‖)
///   sign and complementarity:
///            max_i y_i⁺|u_i − a_iᵀx| + y_i⁻|a_iᵀx − l_i|
///                 ≤ eps_abs + eps_rel·max(|xᵀHx|, |gᵀx|, Σ_i |y_i a_iᵀx|)
///            (y⁺ = max(y,0), y⁻ = max(−y,0); a multiplier on an infinite bound fails).
/// See docs/qp.md for the algorithms and the internal constants.
struct QpSettings {
  QpSolverKind solver = QpSolverKind::kActiveSet;  ///< algorithm
  double eps_abs = 1e-9;                           ///< absolute KKT tolerance [-]
  double eps_rel = 1e-9;                           ///< relative KKT tolerance [-]
  int max_iterations = 10000;  ///< cap on active-set changes / IPM Newton steps per Solve
  /// Interior point only: a second cap on the Newton steps per Solve; the IPM
  /// stops after min(max_iterations, max_ipm_iterations) steps (kMaxIterations).
  int max_ipm_iterations = 200;
  int max_outer_iterations = 1000;  ///< cap on proximal outer iterations per Solve (singular H)
  /// Proximal weight, relative to max_i H_ii (1 if H = 0) [-]; the weights of
  /// variables without curvature are lowered when the loop stalls (docs/qp.md §3).
  double prox_sigma = 1e-6;
  double nonconvex_tol = 1e-4;  ///< eigenvalue below −nonconvex_tol·max_i H_ii => non-convex [-]
  double symmetry_tol = 1e-10;  ///< accepted |H_ij − H_ji| relative to max |H| [-]
  double infeasibility_tol = 1e-9;  ///< relative tolerance of the infeasibility certificates [-]
  /// Start each Solve from the previous active set and solution (the
  /// active-set methods; the interior point always starts cold, docs/qp.md §5).
  bool warm_start = true;
  /// Active set: also evaluate the full KKT residuals (H·x, A·x, Aᵀ·y: O(n² + nm))
  /// before reporting kSolved. Off: the termination test costs what the
  /// active-set changes cost (primal from the A·x the method computes anyway,
  /// complementarity and signs on the active rows, stationarity by construction,
  /// the proximal term when H is singular); docs/qp.md §2. On in the tests and `fmpc qp`.
  bool full_kkt_check = false;

  static constexpr ChoiceName<QpSolverKind> kSolverNames[] = {
      {"active_set", QpSolverKind::kActiveSet},
      {"interior_point", QpSolverKind::kInteriorPoint},
      {"dual_active_set", QpSolverKind::kDualActiveSet}};

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("solver", self.solver, std::span(kSolverNames),
             {.doc = "QP algorithm: active_set | interior_point | dual_active_set"});
    v.Field("eps_abs", self.eps_abs,
            {.unit = "-", .doc = "absolute KKT tolerance", .min = 1e-15, .max = 1});
    v.Field("eps_rel", self.eps_rel,
            {.unit = "-", .doc = "relative KKT tolerance", .min = 0, .max = 1});
    v.Field("max_iterations", self.max_iterations,
            {.doc = "cap on active-set changes or IPM iterations per solve", .min = 1, .max = 1e8});
    v.Field("max_ipm_iterations", self.max_ipm_iterations,
            {.doc = "interior point: cap on Newton steps per solve (with max_iterations)",
             .min = 1,
             .max = 1e8});
    v.Field("max_outer_iterations", self.max_outer_iterations,
            {.doc = "cap on proximal outer iterations per solve", .min = 1, .max = 1e8});
    v.Field("prox_sigma", self.prox_sigma,
            {.unit = "-",
             .doc = "proximal weight relative to max H_ii (lowered on a stall)",
             .min = 1e-14,
             .max = 1});
    v.Field("nonconvex_tol", self.nonconvex_tol,
            {.unit = "-",
             .doc = "relative negative curvature reported as non-convex",
             .min = 1e-12,
             .max = 1});
    v.Field("symmetry_tol", self.symmetry_tol,
            {.unit = "-", .doc = "accepted relative asymmetry of H", .min = 0, .max = 1});
    v.Field("infeasibility_tol", self.infeasibility_tol,
            {.unit = "-",
             .doc = "relative tolerance of infeasibility certificates",
             .min = 1e-15,
             .max = 1});
    v.Field("warm_start", self.warm_start,
            {.doc = "active set: warm-start from the previous solve (interior point: cold)"});
    v.Field("full_kkt_check", self.full_kkt_check,
            {.doc = "active set: recompute all KKT residuals before reporting solved"});
  }
  /// Cross-field checks only (the ranges are those of VisitFields, checked by
  /// CheckOptions): solver is one of kSolverNames. Throws InputError naming the field.
  void Validate() const;
};

/// Result of one Solve (copyable, no heap).
struct QpSummary {
  QpStatus status = QpStatus::kNumericalFailure;
  int iterations = 0;            ///< active-set changes (all outer iterations) or IPM Newton steps
  int outer_iterations = 0;      ///< proximal outer iterations (1 when H is positive definite)
  int active_constraints = 0;    ///< rows at a bound in the returned solution
  double objective = 0.0;        ///< ½xᵀHx + gᵀx at the returned x
  double primal_residual = 0.0;  ///< ‖Ax − Π[l,u](Ax)‖∞
  double dual_residual = 0.0;    ///< ‖Hx + g + Aᵀy‖∞
  double complementarity = 0.0;  ///< max_i y_i⁺|u_i − a_iᵀx| + y_i⁻|a_iᵀx − l_i|
  double solve_time_us = 0.0;    ///< wall time inside Solve (steady_clock) [µs]
};

class QpSolver {
 public:
  /// Setup: n ≥ 1 variables, m ≥ 0 constraint rows. Allocates all storage
  /// in one block (one heap allocation; nothing later). H starts as 0 and A
  /// as 0 (set them before solving). Throws InputError on bad sizes or
  /// settings (CheckOptions(settings, "qp"): keys "qp.<field>").
  QpSolver(int n, int m, const QpSettings& settings = {});
  /// Setup in the caller's memory, with no heap use at all: memory (any
  /// alignment) holds at least MemoryBytes(n, m, settings) bytes, outlives
  /// the solver and is not freed by it (a static buffer, or one from the
  /// caller's pool). Throws InputError as the constructor above, and
  /// (argument "memory") when memory is too small.
  QpSolver(int n, int m, const QpSettings& settings, std::span<std::byte> memory);
  /// Bytes of memory QpSolver(n, m, settings, memory) needs: all its storage
  /// (O(n² + nm), (n + m)² for the interior point) plus alignment slack.
  /// Throws InputError as the constructor does.
  [[nodiscard]] static std::size_t MemoryBytes(int n, int m, const QpSettings& settings = {});
  ~QpSolver();
  QpSolver(QpSolver&&) noexcept;
  QpSolver& operator=(QpSolver&&) noexcept;
  QpSolver(const QpSolver&) = delete;
  QpSolver& operator=(const QpSolver&) = delete;

  /// H: n×n, finite, symmetric within symmetry_tol (the lower triangle is used).
  /// Factorises (into preallocated storage); a clearly indefinite H makes the
  /// next Solve return kNonConvex. Throws InputError (argument "H", index).
  void SetHessian(const Eigen::Ref<const Eigen::MatrixXd>& H);

  /// UpdateHessian with the factor given (docs/qp.md §3.1): H (n×n,
  /// symmetric: a precondition, both triangles are stored as given) whose leading k×k block is F Fᵀ
  /// with F (k×k) upper triangular and J = F⁻ᵀ (k×k, lower triangular), and which is zero outside
  /// that block (the trailing variables, e.g. L1 slacks, get the proximal weight σ as SetHessian
  /// gives a zero block; their part of J is diagonal). Skips the O(n³) Cholesky and the formation
  /// of J. When a pivot F_jj² is numerically zero or H is not zero outside the block, H is
  /// factorised as UpdateHessian would. noexcept, no allocation; false (solver
  /// unchanged) when H, F or J is not finite. F, J: the horizon's stage-wise
  /// factor (control::Horizon::BuildHessianFactored).
  [[nodiscard]] bool UpdateHessianFactored(const Eigen::Ref<const Eigen::MatrixXd>& H,
                                           const Eigen::Ref<const Eigen::MatrixXd>& F,
                                           const Eigen::Ref<const Eigen::MatrixXd>& J) noexcept;

  /// A: m×n, finite. Throws InputError (argument "A", index).
  void SetConstraints(const Eigen::Ref<const Eigen::MatrixXd>& A);

  /// Control-loop forms of SetHessian / SetConstraints: noexcept, no
  /// allocation. The sizes are a precondition; data that SetHessian /
  /// SetConstraints would reject (non-finite, asymmetric) leaves the solver
  /// unchanged and returns false.
  [[nodiscard]] bool UpdateHessian(const Eigen::Ref<const Eigen::MatrixXd>& H) noexcept;
  [[nodiscard]] bool UpdateConstraints(const Eigen::Ref<const Eigen::MatrixXd>& A) noexcept;

  /// Replaces row i (0 ≤ i < m) of A by a (n entries, finite; a row of a
  /// column-major matrix binds without a copy); H is not refactorised.
  /// Throws InputError (argument "a" / "i").
  void SetConstraintRow(int i, const Eigen::Ref<const Eigen::VectorXd, 0, Eigen::InnerStride<>>& a);
  /// Control-loop form of SetConstraintRow: noexcept, no allocation, for a
  /// contiguous a (a column of a column-major matrix, e.g. of Aᵀ; a strided
  /// expression would bind through a heap temporary). 0 ≤ i < m and n entries
  /// are a precondition; a non-finite a leaves the solver unchanged and
  /// returns false.
  [[nodiscard]] bool UpdateConstraintRow(int i,
                                         const Eigen::Ref<const Eigen::VectorXd>& a) noexcept;
  /// Segment form of UpdateConstraintRow: replaces the leading k = head.size()
  /// entries of row i (0 ≤ i < m, k ≤ n: a precondition) by head and keeps
  /// the stored entries k..n−1, for rows whose changes are confined to a
  /// known leading part (the MPCs' causal rows: the inputs up to their stage;
  /// the zero tail and the slack columns stay). O(k): the copy, the norm and
  /// the finiteness test touch the head only (the simple-bound test stops at
  /// the second nonzero, O(n) for a zero head); ‖a_iₖ..ₙ₋₁‖² is kept per row
  /// and recomputed (O(n − k), reading the stored row) only when k differs
  /// from row i's previous segment length or a full-row call stored row i in
  /// between. The row stored is the one a full update with [head, stored
  /// tail] stores (its norm may differ in the last bit: the head and the tail
  /// are summed apart). noexcept, no allocation; a non-finite head leaves the
  /// solver unchanged and returns false. head contiguous, as for UpdateConstraintRow.
  [[nodiscard]] bool UpdateConstraintRowHead(
      int i, const Eigen::Ref<const Eigen::VectorXd>& head) noexcept;

  /// g: n, finite. Throws InputError (argument "g", index).
  void SetGradient(const Eigen::Ref<const Eigen::VectorXd>& g);

  /// l, u: m each, not NaN, l ≤ u (|v| ≥ kInfiniteBound or ±inf means no bound).
  /// Throws InputError (argument "l"/"u", index).
  void SetBounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                 const Eigen::Ref<const Eigen::VectorXd>& u);

  /// Solves with the stored H, A, g, l, u.
  QpSummary Solve() noexcept;

  /// Stores g, l, u (sizes n, m, m are a precondition) and solves. Does not
  /// throw: non-finite g or NaN bounds give kNumericalFailure, l_i > u_i gives
  /// kPrimalInfeasible (use SetGradient/SetBounds for a descriptive InputError).
  QpSummary Solve(const Eigen::Ref<const Eigen::VectorXd>& g,
                  const Eigen::Ref<const Eigen::VectorXd>& l,
                  const Eigen::Ref<const Eigen::VectorXd>& u) noexcept;

  /// Next Solve starts from this primal-dual guess: x (n) is the proximal centre,
  /// the active set is {i : y_i ≠ 0} (y_i > 0 upper, y_i < 0 lower). The
  /// interior point ignores it and every other warm start (docs/qp.md §5).
  /// Throws InputError on wrong sizes or non-finite values.
  void WarmStart(const Eigen::Ref<const Eigen::VectorXd>& x,
                 const Eigen::Ref<const Eigen::VectorXd>& y);

  /// Next Solve starts from this active set: active_set[i] = −1 (l_i active),
  /// +1 (u_i active) or 0, m entries. Throws InputError on other values.
  void WarmStart(std::span<const std::int8_t> active_set);

  /// Receding-horizon warm start: the next Solve starts from the last solution
  /// moved forward by one stage. Row i of the guess takes the state of row
  /// i + rows_per_stage of the last active set (the last rows_per_stage rows:
  /// inactive); x_j takes x_{j + vars_per_stage} (the last vars_per_stage
  /// entries repeat the last stage; it is the proximal centre only). Without a
  /// previous solution it is a cold start. Throws InputError unless
  /// 0 ≤ rows_per_stage ≤ m and 0 ≤ vars_per_stage ≤ n. No heap use.
  void ShiftWarmStart(int rows_per_stage, int vars_per_stage = 0);

  /// Next Solve starts cold (the previous active set and solution are forgotten).
  void ResetWarmStart() noexcept;

  /// A view of solver-owned storage (valid while the solver lives; the next
  /// Solve overwrites it). Bind it by value (`auto x = qp.x();`) or copy it
  /// into a vector: a `const Eigen::VectorXd&` bound to it is a heap copy.
  using VectorView = Eigen::Map<const Eigen::VectorXd, Eigen::AlignedMax>;
  [[nodiscard]] VectorView x() const noexcept;  ///< primal solution, n
  [[nodiscard]] VectorView y() const noexcept;  ///< multipliers, m
  /// Active set of the last solution (m entries, −1 lower / +1 upper / 0).
  [[nodiscard]] std::span<const std::int8_t> active_set() const noexcept;
  [[nodiscard]] int num_variables() const noexcept;
  [[nodiscard]] int num_constraints() const noexcept;
  [[nodiscard]] const QpSettings& settings() const noexcept;

  struct Workspace;  // defined in src/qp (all storage, sized once)

 private:
  /// Destroys the workspace and frees its block when the solver owns it.
  static void FreeWorkspace(Workspace* ws) noexcept;
  struct WorkspaceDeleter {
    void operator()(Workspace* ws) const noexcept { FreeWorkspace(ws); }
  };
  std::unique_ptr<Workspace, WorkspaceDeleter> ws_;
};

}  // namespace fmpc::qp
