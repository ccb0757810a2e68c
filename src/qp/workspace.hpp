// Internal: the storage of one QpSolver, sized once at construction, and the
// routines of the two algorithms that work on it (see docs/qp.md).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <span>

#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::qp {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

namespace internal {

/// The workspace's vectors and matrices are views of one block of storage
/// (Arena), placed at construction and never re-pointed; an empty view until
/// then. AlignedMax: every piece starts on a kArenaAlign boundary, so Eigen's
/// vectorised kernels see the alignment a heap Eigen::VectorXd has and take
/// the same code paths, in the same order (identical round-off). Ref, not
/// Map: a Ref nests by reference in Eigen's expressions as a plain matrix
/// does, a Map by value; with Map views GCC inlined less (A·x and Jᵀn became
/// calls) and HS118 with GI took ~8 % longer.
using Vector = Eigen::Ref<Eigen::VectorXd, Eigen::AlignedMax>;
using Matrix = Eigen::Ref<Eigen::MatrixXd, Eigen::AlignedMax>;
using VectorMap = Eigen::Map<Eigen::VectorXd, Eigen::AlignedMax>;  ///< what a Vector is bound to
using MatrixMap = Eigen::Map<Eigen::MatrixXd, Eigen::AlignedMax>;  ///< what a Matrix is bound to

/// Alignment of every piece of the arena: Eigen's AlignedMax, which a heap
/// Eigen::VectorXd has (16 bytes with SSE2 or NEON), at least max_align_t's.
/// A cache line (64) padded the many short vectors of the paper's 10/1
/// controllers by ~1.2 kB and bought no time.
inline constexpr std::size_t kArenaAlign =
    std::max<std::size_t>(EIGEN_MAX_ALIGN_BYTES, alignof(std::max_align_t));
static_assert(kArenaAlign % 16 == 0);
/// bytes rounded up to a multiple of kArenaAlign.
constexpr std::size_t ArenaRound(std::size_t bytes) noexcept {
  return (bytes + kArenaAlign - 1) / kArenaAlign * kArenaAlign;
}
/// The unit of a block the solver allocates itself (std::allocator<ArenaUnit>
/// gives kArenaAlign-aligned storage).
struct alignas(kArenaAlign) ArenaUnit {
  std::byte bytes[kArenaAlign];
};

/// Places views in one block of storage, in two passes of the same code: with
/// no block (base null) it only counts the bytes the views need (Bytes());
/// with a block of at least that many bytes, kArenaAlign-aligned, it points
/// each view at its piece and writes the piece's initial value. Construction
/// only.
class Arena {
 public:
  explicit Arena(std::byte* base) noexcept : base_(base) {}
  [[nodiscard]] std::size_t Bytes() const noexcept { return used_; }
  /// v ← size entries of the block, uninitialised (written before read).
  void Place(Vector& v, Eigen::Index size) noexcept {
    double* const data = Take<double>(size);
    if (base_ != nullptr) new (&v) Vector(VectorMap(data, size));
  }
  void Place(Matrix& a, Eigen::Index rows, Eigen::Index cols) noexcept {
    double* const data = Take<double>(rows * cols);
    if (base_ != nullptr) new (&a) Matrix(MatrixMap(data, rows, cols));
  }
  template <class T>
  void Place(std::span<T>& s, Eigen::Index size) noexcept {
    T* const data = Take<T>(size);
    if (base_ != nullptr) s = std::span<T>(data, static_cast<std::size_t>(size));
  }
  /// Place, then every entry ← value.
  template <class View, class T>
  void Fill(View& v, Eigen::Index size, T value) noexcept {
    Place(v, size);
    if (base_ != nullptr) std::fill(v.data(), v.data() + size, value);
  }
  void Fill(Matrix& a, Eigen::Index rows, Eigen::Index cols, double value) noexcept {
    Place(a, rows, cols);
    if (base_ != nullptr) a.setConstant(value);
  }

 private:
  template <class T>
  T* Take(Eigen::Index count) noexcept {
    static_assert(alignof(T) <= kArenaAlign);
    const std::size_t start = used_;
    const std::size_t bytes = static_cast<std::size_t>(count) * sizeof(T);
    used_ += ArenaRound(bytes);
    return base_ == nullptr || count == 0 ? nullptr : reinterpret_cast<T*>(base_ + start);
  }
  std::byte* base_;
  std::size_t used_ = 0;
};

struct ProblemData;

/// A variable without curvature has a proximal weight e_j of at least this
/// times |g_j| in the dual method (RaiseProxWeights, dual_active_set.cpp), and
/// no method lowers it below that (HessianFactor::LowerProxWeights).
inline constexpr double kProxPerGradient = 1e-7;

/// L Lᵀ = H + diag(e). e is the proximal diagonal: zero when H is safely
/// positive definite, σ on the pivots that were numerically zero, or a uniform
/// shift τ when H had (slightly) negative curvature. See docs/qp.md. No inverse
/// is stored: the active-set method forms J = L⁻ᵀ by a triangular solve when
/// the first constraint enters (InverseTranspose); with no active constraint
/// it solves with L directly (Solve).
struct HessianFactor {
  /// n×n, L in the lower triangle (only the diagonal when `diagonal`)
  Matrix lower{MatrixMap(nullptr, 0, 0)};
  Vector e{VectorMap(nullptr, 0)};  ///< n, proximal diagonal
  bool has_prox = false;            ///< e ≠ 0: proximal outer iterations are needed
  bool nonconvex = false;           ///< H has a clearly negative eigenvalue
  bool valid = false;               ///< a factor of the current H exists
  bool diagonal = false;            ///< H is diagonal: L = diag(lower), O(n) factor and solves
  double sigma = 0.0;               ///< proximal weight used on deficient pivots
  double shift = 0.0;               ///< uniform shift τ (0 unless H was indefinite)
  /// `lower` holds an UPPER triangular F with F Fᵀ = H + E in its upper
  /// triangle (SetUpperFactor: a factor given from outside, the MPCs'
  /// stage-wise one), not L; Solve and InverseTranspose honour it (J = F⁻ᵀ is
  /// then lower triangular). False after Factorize.
  bool upper = false;

  /// Places lower (n×n, 0) and e (n, 0) in the arena; no valid factor.
  void Place(Arena& arena, int n) noexcept;
  /// Factorises h (full symmetric, n×n). Never throws; may allocate only for
  /// n ≳ 1000 (Eigen's blocked kernels, see docs/qp.md §9).
  void Factorize(const Matrix& h, const QpSettings& settings) noexcept;
  /// Takes F (k×k upper triangular, F Fᵀ = H's leading k×k block) as the
  /// factor of h (n×n, full symmetric) when h is zero outside that block and
  /// every pivot F_jj² is above Factorize's zero-pivot threshold: the trailing
  /// n − k pivots get the proximal weight σ exactly as Factorize gives a zero
  /// block, E = diag(0, σI). False (factor unchanged) otherwise: then call
  /// Factorize. No heap use.
  [[nodiscard]] bool SetUpperFactor(const Matrix& h, const Eigen::Ref<const Eigen::MatrixXd>& f,
                                    const QpSettings& settings) noexcept;
  /// e_j ← weight for a variable j without curvature (H's row and column j
  /// zero: L's row and column j hold √e_j alone, in every form of the factor).
  void SetWeightWithoutCurvature(int j, double weight) noexcept {
    e(j) = weight;
    lower(j, j) = std::sqrt(weight);
  }
  /// Lowers the proximal weights of the variables without curvature (see
  /// hessian_factor.cpp) after a proximal loop stalled; true when one changed.
  bool LowerProxWeights(const ProblemData& p) noexcept;
  /// v (n) ← (L Lᵀ)⁻¹v by two triangular solves (no heap).
  void Solve(Vector& v) const noexcept;
  /// j (n×n) ← L⁻ᵀ (upper triangular; F⁻ᵀ, lower, when `upper`) by a
  /// triangular solve against I.
  void InverseTranspose(Matrix& j) const noexcept;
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

/// The problem as stored. Written by QpSolver's Set*/Update*
/// calls and Solve(g, l, u); read (never written) by both algorithms.
struct ProblemData {
  Matrix h{MatrixMap(nullptr, 0, 0)};      ///< n×n, H, both triangles (symmetrised from the lower)
  Matrix at{MatrixMap(nullptr, 0, 0)};     ///< n×m, Aᵀ: column i = row i of A
  Vector row_norm{VectorMap(nullptr, 0)};  ///< m, ‖a_i‖₂
  /// m each: ‖a_i(k..n−1)‖² for k = tail_from[i] (the stored tail that
  /// UpdateConstraintRowHead keeps; every full-row store sets k = n, sum 0).
  Vector tail_sq{VectorMap(nullptr, 0)};
  std::span<int> tail_from;
  Vector g{VectorMap(nullptr, 0)};                            ///< n, gradient
  Vector l{VectorMap(nullptr, 0)}, u{VectorMap(nullptr, 0)};  ///< m each, bounds, ±inf for no bound
  /// m: the variable j of a simple-bound row (exactly one nonzero a_ij), else −1.
  /// Such rows are handled as bounds: a_iᵀx = a_ij·x_j, Jᵀa_i = a_ij·J(j,:)ᵀ (O(n)).
  std::span<int> bound_var;
  Vector bound_coef{VectorMap(nullptr, 0)};  ///< m, a_ij of a simple-bound row (0 otherwise)
  int num_bound_rows = 0;                    ///< rows with bound_var ≥ 0
  /// One past the last general row: rows [general_end, m) are all simple
  /// bounds (the trailing bound rows of a problem in the usual [A; I] form).
  int general_end = 0;
  bool data_finite = true;      ///< g, l, u passed to Solve(g,l,u) are usable
  bool bounds_crossed = false;  ///< some l_i > u_i passed to Solve(g,l,u)
  [[nodiscard]] int n() const noexcept { return static_cast<int>(g.size()); }
  [[nodiscard]] int m() const noexcept { return static_cast<int>(l.size()); }
  /// Variable j has no curvature: H's column and row j are zero (the row
  /// too: L's row j comes from H's lower triangle, and UpdateHessianFactored
  /// stores H as given, symmetric by precondition only).
  [[nodiscard]] bool WithoutCurvature(int j) const noexcept {
    return h.col(j).isZero(0.0) && h.row(j).isZero(0.0);
  }
  /// a_iᵀx of a simple-bound row i (bound_var[i] ≥ 0): a_ij·x_j.
  [[nodiscard]] double BoundRowDot(int i, const Vector& x) const noexcept {
    return bound_coef(i) * x(bound_var[static_cast<std::size_t>(i)]);
  }
  /// a_iᵀx.
  [[nodiscard]] double RowDot(int i, const Vector& x) const noexcept {
    return bound_var[static_cast<std::size_t>(i)] >= 0 ? BoundRowDot(i, x) : at.col(i).dot(x);
  }
  /// Up to this many rows before the trailing bounds, Multiply goes row by
  /// row (a matrix–vector product's set-up costs more; HS21: one general row).
  static constexpr int kRowByRowMaxRows = 4;
  /// ax (m) ← A·x: the trailing simple bounds [general_end, m) by their one
  /// entry; the rows before them by one matrix–vector product while most of
  /// them are general and there are more than kRowByRowMaxRows (cheaper
  /// than row by row), else row by row.
  void Multiply(const Vector& x, Vector& ax) const noexcept {
    const int k = general_end, leading_bounds = num_bound_rows - (m() - k);
    if (k > kRowByRowMaxRows && 2 * leading_bounds <= k) {
      ax.head(k).noalias() = at.leftCols(k).transpose() * x;
    } else {
      for (int i = 0; i < k; ++i) ax(i) = RowDot(i, x);
    }
    for (int i = k; i < m(); ++i) ax(i) = BoundRowDot(i, x);
  }
  /// Classifies row i as a simple bound or a general row (after at.col(i) changed).
  void ClassifyRow(int i) noexcept;
  /// Row i is a simple bound on x_var (var ≥ 0: its one nonzero), or general (−1).
  void SetRowClass(int i, int var) noexcept;
};

/// The products a residual or certificate check computes (kkt.cpp). Each
/// check overwrites the ones it names; after EvaluateKkt(x, y) they are the
/// products at (x, y), which SolveInteriorPoint's summary reads (ax).
struct KktProducts {
  Vector hx{VectorMap(nullptr, 0)};   ///< n, H·x (H·d in IsUnboundedDirection)
  Vector ax{VectorMap(nullptr, 0)};   ///< m, A·x (A·d in IsUnboundedDirection)
  Vector aty{VectorMap(nullptr, 0)};  ///< n, Aᵀ·y (Aᵀ·dy in IsInfeasibilityCertificate)
};

/// The Goldfarb–Idnani working set W and its factors (active_set.cpp):
/// J = L⁻ᵀQ and JᵀN = [R; 0] for the normals N (n×q) of the active sides.
/// Kept between solves (the warm start); written by the active-set method and
/// by QpSolver's WarmStart/ResetWarmStart, SetConstraintRow (jr_valid) and
/// SetHessian (j_current).
struct ActiveSetState {
  Matrix j{MatrixMap(nullptr, 0, 0)};  ///< n×n, J = L⁻ᵀQ
  Matrix r{MatrixMap(nullptr, 0, 0)};  ///< n×n, upper-triangular R (top-left q×q used)
  std::span<int> w_row;                ///< n, active row of slot k < q
  std::span<std::int8_t> w_side;       ///< n, +1 upper (u_i), −1 lower (l_i)
  Vector w_u{VectorMap(nullptr, 0)};   ///< n, GI multiplier u_k ≥ 0 of slot k (inequalities)
  std::span<int> slot_of_row;          ///< m, slot of row i, or −1
  std::span<std::int8_t> redundant;    ///< m, dependent equality skipped this run
  int q = 0;                           ///< active-set size
  bool j_current = false;  ///< J = L⁻ᵀQ (Q orthogonal) for the current factor: q = 0 may reuse it
  /// R matches W and A, and J matches the factor when q > 0 (q = 0 needs no J:
  /// it is formed when the first constraint enters, EnsureJ in active_set.cpp)
  bool jr_valid = false;
  int updates = 0;  ///< Givens add/drop updates since J was formed as L⁻ᵀ
  /// Appends (row, side) with multiplier u as slot q (the bookkeeping of an
  /// addition; the factors are the caller's).
  void PushSlot(int row, int side, double u) noexcept {
    w_row[static_cast<std::size_t>(q)] = row;
    w_side[static_cast<std::size_t>(q)] = static_cast<std::int8_t>(side);
    w_u(q) = u;
    slot_of_row[static_cast<std::size_t>(row)] = q;
    ++q;
  }
};

/// The dual active-set method's factors (dual_active_set.cpp), for the working
/// set of ActiveSetState (same slots, w_u = λ ≥ 0 on inequalities): with the
/// one-sided rows n_kᵀx ≤ b_k of the slots (n = side·a, b = side·bound) and
/// L Lᵀ = H + E, column k of `m` is m_k = L⁻¹n_k (kept between solves: valid
/// while ActiveSetState::jr_valid) and `ut` holds L_G D Lᵀ_G = M_WᵀM_W:
/// ut(k, i) = L_G(i, k) for k < i, ut(k, k) = D_k. Sized only for that solver.
struct DualState {
  Matrix m{MatrixMap(nullptr, 0, 0)};  ///< n×n, columns m_k of the q slots
  Matrix ut{
      MatrixMap(nullptr, 0, 0)};  ///< n×n, LDLᵀ of M_WᵀM_W (upper triangle, D on the diagonal)
  Vector v{VectorMap(nullptr, 0)};         ///< n, L⁻¹g_eff
  Vector lam_star{VectorMap(nullptr, 0)};  ///< n (leading q), λ* = argmin of the dual on W
  Vector dir{VectorMap(nullptr, 0)};       ///< n (leading q), step direction of λ on W
  Vector m_new{VectorMap(nullptr, 0)};     ///< n, L⁻¹n of the row being added
  Vector z{VectorMap(nullptr, 0)};         ///< n, new row of L_G (leading q) while adding
  Vector u{VectorMap(nullptr, 0)};         ///< n, v + M_W λ (then x = −L⁻ᵀu); see u_is_star
  Vector r{VectorMap(nullptr,
                     0)};  ///< n, m_new + M_W·dir, the part of m_new outside range(M_W); scratch
  /// u = v + M_W λ* for the current W and lam_star: kept up to date through an
  /// addition (u += δλ_new·r) and a refinement step, cleared by any other change
  /// of W or λ*, so that Primal can skip its product M_W λ (dual_active_set.cpp).
  bool u_is_star = false;
  int u_carried = 0;  ///< incremental updates of u since it was formed (kMaxCarriedU)
  Vector norm2{VectorMap(nullptr, 0)};  ///< n (leading q), ‖m_k‖² of the slots
  int updates = 0;                      ///< LDLᵀ updates since the factor was built from scratch
  /// n×m, column i = L⁻¹a_i (the side applied at use) once formed: formed on
  /// the first use of row i after the factor or the row changed, read while
  /// column_stamp[i] == stamp (ColumnOf in dual_active_set.cpp).
  Matrix columns{MatrixMap(nullptr, 0, 0)};
  std::span<std::uint32_t> column_stamp;  ///< m, stamp at which column i was formed (0: never)
  std::uint32_t stamp = 1;                ///< current generation of the factor and A
  /// Every cached column is stale (the factor, or all of A, changed). O(1).
  void ForgetColumns() noexcept {
    if (++stamp == 0) {  // wrapped: no column may carry a stamp that would match again
      std::fill(column_stamp.begin(), column_stamp.end(), 0U);
      stamp = 1;
    }
  }
  /// n×n when n ≤ kExplicitInverseMaxN (else empty): J = L⁻ᵀ (F⁻ᵀ for an
  /// upper factor), dense, formed on the second solve with the same factor:
  /// then v = Jᵀg and x = −J·u are matrix–vector products instead of
  /// triangular solves (a sequence with a fixed H; a factor used once, the
  /// cold and LTV cases, never pays the O(n³/3) inverse).
  Matrix j{MatrixMap(nullptr, 0, 0)};
  bool j_formed = false;  ///< j is L⁻ᵀ of the current factor
  int factor_uses = 0;    ///< solves since the factor changed (saturates at 2)
  /// The factor changed: the cached columns and J are stale.
  void ForgetFactor() noexcept {
    ForgetColumns();
    j_formed = false;
    factor_uses = 0;
  }
  /// Cached column i is stale (row i of A changed). No-op when not sized.
  void ForgetColumn(int i) noexcept {
    if (static_cast<std::size_t>(i) < column_stamp.size()) column_stamp[i] = 0;
  }
};

/// Up to this n the GI method's small kernels (HessianFactor's column update
/// and Solve, the primal direction J2·d2) are plain loops doing the
/// operations of Eigen's kernels in the same order (identical round-off):
/// there Eigen's call and set-up cost dominates. It is Eigen's triangular
/// panel width (EIGEN_TUNE_TRIANGULAR_PANEL_WIDTH): up to it a triangular
/// solve is one panel, with no matrix–vector product inside.
inline constexpr int kSmallKernelN = 8;

/// Largest n for which DualState::j (L⁻ᵀ) is kept: above it the triangular
/// solves (n²/2 flops) are no slower than a dense product (n²).
inline constexpr int kExplicitInverseMaxN = 64;

/// Places d in the arena for n variables and m rows (dual_active_set.cpp;
/// construction only).
void PlaceDualState(Arena& arena, DualState& d, int n, int m) noexcept;

/// Vectors of one active-set solve (active_set.cpp), each named for what it
/// holds; the helpers take the ones they read or write as arguments.
struct ActiveSetVectors {
  Vector x{VectorMap(nullptr, 0)};          ///< n, GI primal iterate
  Vector jt_normal{VectorMap(nullptr, 0)};  ///< n, Jᵀn of the side being added (rotated by Append)
  Vector primal_dir{VectorMap(nullptr, 0)};  ///< n, primal step direction z = J2 J2ᵀn
  Vector dual_dir{
      VectorMap(nullptr, 0)};  ///< n (leading q), r = R⁻¹J1ᵀn: multiplier change per unit step
  Vector jt_g{VectorMap(nullptr, 0)};  ///< n, Jᵀ·g_eff (ComputePrimalDual only)
  Vector rt_b{
      VectorMap(nullptr, 0)};  ///< n (leading q), R⁻ᵀb of the active bounds (ComputePrimalDual)
  Vector g_eff{VectorMap(nullptr, 0)};  ///< n, g − e∘centre: gradient of the proximal subproblem
  Vector centre{VectorMap(nullptr, 0)};  ///< n, proximal centre x_c of the outer iteration
  Vector outer_step{
      VectorMap(nullptr, 0)};        ///< n, x − x_c of the last outer iteration (recession test)
  Vector ax{VectorMap(nullptr, 0)};  ///< m, A·x at the GI iterate (SelectRow only)
};

/// One primal-dual point of the interior-point method, or a Newton direction,
/// or a right-hand side / residual of the Newton system (interior_point.cpp).
struct IpmVectors {
  Vector x{VectorMap(nullptr, 0)};   ///< n (x, Δx, or p1 of the stationarity row)
  Vector ye{VectorMap(nullptr, 0)};  ///< m (ye, Δye, or p2 of the equality rows)
  Vector sl{VectorMap(nullptr, 0)}, su{VectorMap(nullptr, 0)}, zl{VectorMap(nullptr, 0)},
      zu{VectorMap(nullptr, 0)};  ///< m each (s, z, Δs, Δz, or p3..p6)
  void Place(Arena& arena, int n_in, int m_in) noexcept;
  void SetZero() noexcept {
    x.setZero();
    ye.setZero();
    sl.setZero();
    su.setZero();
    zl.setZero();
    zu.setZero();
  }
};

/// Kind of each row for the interior point, set at the start of each solve.
struct IpmRows {
  std::span<int> eq_rows;               ///< m (leading me), the equality rows in order
  std::span<int> eq_index;              ///< m, position of row i in eq_rows, or −1
  std::span<std::int8_t> has_l, has_u;  ///< m, the side has a slack (finite, not equality)
  int me = 0;                           ///< number of equality rows
  int nc = 0;                           ///< number of sides with a slack
};

/// Scratch of the Newton solves (SolveNewton, NewtonResidual): no value is
/// read by a later call.
struct NewtonScratch {
  Vector w{VectorMap(nullptr, 0)};   ///< m, slack-eliminated multiplier term / composite Δy
  Vector ad{VectorMap(nullptr, 0)};  ///< m, A·Δx
  Vector reduced{
      VectorMap(nullptr, 0)};  ///< n+m (leading n+me), right-hand side, then solution, of the LDLᵀ
  std::span<int> nonzero;      ///< n, indices of a row's nonzeros (Assemble)
};

/// Storage of the interior-point method (sized only when it is selected).
struct IpmState {
  Matrix kkt{
      MatrixMap(nullptr, 0, 0)};  ///< (n+m)×(n+m): reduced Newton matrix, LDLᵀ in place (lower)
  IpmVectors point;               ///< the iterate (x, ye, s, z)
  IpmVectors dir;                 ///< the Newton direction of the iteration
  IpmVectors corr;                ///< a refinement correction of dir
  IpmVectors rhs;                 ///< the Newton right-hand side
  IpmVectors res;                 ///< the residual of dir in the Newton system
  Vector y{VectorMap(nullptr, 0)};  ///< m, composite multiplier y of the iterate (ye, or z_u − z_l)
  Vector dy{VectorMap(nullptr, 0)};  ///< m, composite Δy of the last step (Farkas candidate)
  IpmRows rows;
  NewtonScratch scratch;
};

}  // namespace internal

/// All storage of one QpSolver, sized once at construction: this object and,
/// after it, the arena its views point into, one block of BlockBytes bytes
/// (the solver's one allocation, or the caller's memory).
struct QpSolver::Workspace {
  /// Bytes of the block for n, m and s (sizes already validated): this
  /// object, rounded up to kArenaAlign, then the arena.
  [[nodiscard]] static std::size_t BlockBytes(int n, int m, const QpSettings& s) noexcept;
  /// Constructs the workspace of a new solver (H = 0, A = 0, no bounds) at
  /// the start of block (BlockBytes, kArenaAlign-aligned). owned_units > 0:
  /// the block is that many ArenaUnits from std::allocator, which
  /// QpSolver::FreeWorkspace frees; 0: the caller's memory, never freed.
  [[nodiscard]] static Workspace* Create(std::byte* block, std::size_t owned_units, int n, int m,
                                         const QpSettings& s) noexcept;

  int n;
  int m;
  QpSettings settings;
  internal::ProblemData problem;
  internal::HessianFactor factor;  ///< of problem.h; written by SetHessian/UpdateHessian
  internal::KktProducts products;
  internal::ActiveSetState active_set;
  internal::ActiveSetVectors gi;  ///< (sized for both active-set methods only)
  internal::DualState dual;       ///< (sized for the dual active-set method only)
  internal::IpmState ipm;         ///< (sized for the interior point only)

  // ---- solution and warm start: written by the algorithms, read by QpSolver
  internal::Vector x{internal::VectorMap(nullptr, 0)},
      y{internal::VectorMap(nullptr, 0)};  ///< n, m
  std::span<std::int8_t> active;           ///< m, −1 / 0 / +1 per row
  bool have_solution = false;              ///< x, y, W come from a previous solve
  bool warm_pending = false;               ///< WarmStart() was called since
  /// Cap on the active-set changes of the current attempt (SolveActiveSet):
  /// settings.max_iterations, or lower from a non-empty working set.
  int iteration_cap = 0;

 private:
  friend void QpSolver::FreeWorkspace(Workspace* ws) noexcept;  // reads owned_units
  Workspace(int n_in, int m_in, const QpSettings& s) noexcept;  ///< every view empty
  /// Places every view in the arena with its initial value (both passes).
  void Place(internal::Arena& arena) noexcept;
  [[nodiscard]] static std::size_t ArenaOffset() noexcept;
  std::size_t owned_units = 0;  ///< ArenaUnits the solver allocated (0: the caller's memory)
};

namespace internal {

/// Residuals of the original problem at (x, y) (x: n, y: m) against the
/// tolerances of settings; leaves H·x, A·x, Aᵀ·y in products.
KktCheck EvaluateKkt(const ProblemData& problem, const QpSettings& settings, const Vector& x,
                     const Vector& y, KktProducts& products) noexcept;

/// Tests d (n) as a dual-infeasibility certificate: Hd ≈ 0, gᵀd < 0, the
/// minimum along d (if dᵀHd > 0) beyond max(1, x_norm)/tol (x_norm: ‖x‖∞ of
/// the iterate), Ad in the recession cone of [l, u], relative tolerance tol.
/// Overwrites products.hx, .ax.
bool IsUnboundedDirection(const ProblemData& problem, double tol, const Vector& d, double x_norm,
                          KktProducts& products) noexcept;

/// Tests dy (m) as a Farkas certificate of primal infeasibility: Aᵀdy ≈ 0 and
/// uᵀdy⁺ − lᵀdy⁻ < 0, relative tolerance tol. Overwrites products.aty.
bool IsInfeasibilityCertificate(const ProblemData& problem, double tol, const Vector& dy,
                                KktProducts& products) noexcept;

// ---- shared by the two active-set methods (active_set.cpp, dual_active_set.cpp)

/// Outcome of one inner (fixed proximal centre) active-set solve.
enum class InnerResult { kOptimal, kInfeasible, kMaxIterations, kNumerical };

/// Every one of the first `size` entries of v is finite (what allFinite()
/// decides): up to kSmallKernelN entries by a plain loop that stops at the
/// first one that is not (no call and set-up on the short vectors of a small
/// QP), above it by Eigen's vectorised allFinite (1.5× faster at n = 150).
inline bool FiniteHead(const Vector& v, Eigen::Index size) noexcept {
  if (size > kSmallKernelN) return v.head(size).allFinite();
  const double* const d = v.data();
  for (Eigen::Index i = 0; i < size; ++i) {
    if (!std::isfinite(d[i])) return false;
  }
  return true;
}
inline bool Finite(const Vector& v) noexcept { return FiniteHead(v, v.size()); }

/// A row enters the active set when violated by more than this fraction of its
/// share of the primal tolerance (so the final point meets the tolerance).
inline constexpr double kViolationFraction = 0.1;

inline bool IsEquality(const ProblemData& p, int i) { return p.l(i) == p.u(i); }
inline double BoundOf(const ProblemData& p, int i, int side) { return side > 0 ? p.u(i) : p.l(i); }
/// Slack side·(bound − aᵀx) of a one-sided row; negative when violated.
inline double Slack(double bound, double a_x, int side) { return side * (bound - a_x); }
/// The primal tolerance of one row, and the fraction of it that makes a row enter.
inline double RowTol(const QpSettings& s, double a_x, double bound) {
  return s.eps_abs + s.eps_rel * std::max(std::abs(a_x), std::abs(bound));
}
inline double ViolationTol(const QpSettings& s, double a_x, double bound) {
  return kViolationFraction * RowTol(s, a_x, bound);
}

/// The next row to add at x: an inactive equality row, else the most violated
/// inequality (violation / ‖a_i‖, beyond ViolationTol), skipping rows marked
/// redundant; −1 when none. side ← ±1; ax (m) ← A·x.
int SelectRow(const ActiveSetState& w, const ProblemData& p, const QpSettings& settings,
              const Vector& x, Vector& ax, int& side) noexcept;

/// True when more than half of the working set's inequalities have a negative
/// multiplier in lambda (leading q).
bool CarriedSetIsPoor(const ActiveSetState& w, const ProblemData& p, const Vector& lambda) noexcept;

/// Dual active-set inner solve (dual_active_set.cpp) of min ½xᵀ(H+E)x + g_effᵀx
/// s.t. l ≤ Ax ≤ u from ws.active_set with λ = ws.active_set.w_u: reads
/// ws.gi.g_eff; writes ws.gi.x, ws.gi.ax (= A·x on kOptimal), w_u; dy (m): the
/// Farkas certificate on kInfeasible. discard_if_poor: a carried-over set
/// whose λ* is mostly negative is discarded first. kMaxIterations once
/// iterations reaches ws.iteration_cap.
InnerResult RunDualInner(QpSolver::Workspace& ws, bool discard_if_poor, Vector& dy,
                         int& iterations) noexcept;

/// Before a dual solve: the LDLᵀ of the working set built from scratch when
/// A, H or W changed since (ActiveSetState::jr_valid false) or after many
/// updates, sides with an infinite bound dropped, λ = 0. Returns true when the
/// factor was built from scratch.
bool PrepareDual(QpSolver::Workspace& ws) noexcept;

/// Forgets the GI working set (J, R are rebuilt from J0 at the next solve).
void ClearActiveSet(ActiveSetState& active_set) noexcept;

/// Goldfarb–Idnani with proximal outer iterations on ws.problem and ws.factor,
/// from ws.active_set (updated) and the warm start; writes ws.x, ws.y,
/// ws.active, ws.have_solution, ws.warm_pending. Scratch: ws.gi, ws.products.
QpSummary SolveActiveSet(QpSolver::Workspace& ws) noexcept;

/// Mehrotra predictor–corrector on ws.problem from the warm start; writes
/// ws.x, ws.y, ws.active, ws.have_solution, ws.warm_pending. Scratch: ws.ipm,
/// ws.products.
QpSummary SolveInteriorPoint(QpSolver::Workspace& ws) noexcept;

}  // namespace internal
}  // namespace fmpc::qp
