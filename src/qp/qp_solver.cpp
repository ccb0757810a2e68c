// QpSolver: setup, input validation, dispatch to the two algorithms.
#include "fmpc/qp/qp_solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <new>
#include <string>

#include "fmpc/common/demand.hpp"
#include "fmpc/common/error.hpp"
#include "workspace.hpp"

namespace fmpc::qp {
namespace {

// Largest problem the dense solver accepts (memory grows with n² + nm).
constexpr int kMaxDimension = 100000;
// Largest n + m of the interior point: its reduced Newton matrix holds
// (n + m)² doubles (800 MB at the bound), refused before any allocation.
constexpr long kMaxIpmDimension = 10000;

InputLocation At(std::string key) {
  InputLocation where;
  where.key = std::move(key);
  return where;
}

std::string Index1(const char* name, Eigen::Index i) {
  return std::string(name) + "(" + std::to_string(i) + ")";
}
std::string Index2(const char* name, Eigen::Index i, Eigen::Index j) {
  return std::string(name) + "(" + std::to_string(i) + "," + std::to_string(j) + ")";
}
std::string SizeText(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

[[noreturn]] void ThrowBadSize(const char* name, Eigen::Index rows, Eigen::Index cols,
                               Eigen::Index want_rows, Eigen::Index want_cols) {
  ThrowInputError(At(name), "a " + SizeText(want_rows, want_cols) + " matrix",
                  SizeText(rows, cols));
}

// The check inline, the message built out of line (only on failure).
inline void RequireSize(const char* name, Eigen::Index rows, Eigen::Index cols,
                        Eigen::Index want_rows, Eigen::Index want_cols) {
  if (rows != want_rows || cols != want_cols) [[unlikely]] {
    ThrowBadSize(name, rows, cols, want_rows, want_cols);
  }
}

// Every entry finite: x·0 is 0 for a finite x and NaN otherwise, so one
// vectorised sum decides (Eigen's allFinite is a compare-and-branch loop).
template <class M>
bool AllFinite(const M& m) noexcept {
  return (m.array() * 0.0).sum() == 0.0;
}
// A matrix stored without gaps (outer stride = rows, the usual case) as one
// vector: a single linear reduction instead of a strided 2-D one.
bool AllFinite(const Eigen::Ref<const Eigen::MatrixXd>& m) noexcept {
  if (m.outerStride() != m.rows()) return (m.array() * 0.0).sum() == 0.0;
  const Eigen::Map<const Eigen::VectorXd> all(m.data(), m.size());
  return (all.array() * 0.0).sum() == 0.0;
}

void RequireFiniteMatrix(const char* name, const Eigen::Ref<const Eigen::MatrixXd>& a) {
  if (AllFinite(a)) return;  // one vectorised pass; the index only on failure
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      if (!std::isfinite(a(i, j))) {
        ThrowInputError(At(Index2(name, i, j)), "a finite number", NumberText(a(i, j)));
      }
    }
  }
}

void RequireFiniteVector(const char* name, const Eigen::Ref<const Eigen::VectorXd>& v) {
  if (AllFinite(v)) return;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v(i))) {
      ThrowInputError(At(Index1(name, i)), "a finite number", NumberText(v(i)));
    }
  }
}

// The error of row i of SetBounds (l(i) = lo, u(i) = hi), whose test failed.
[[noreturn]] void ThrowBadBounds(int i, double lo, double hi) {
  if (std::isnan(lo)) ThrowInputError(At(Index1("l", i)), "a number", "nan");
  if (std::isnan(hi)) ThrowInputError(At(Index1("u", i)), "a number", "nan");
  if (lo > hi) {
    ThrowInputError(
        At(Index1("l", i)),
        "l(" + std::to_string(i) + ") <= u(" + std::to_string(i) + ") = " + NumberText(hi),
        NumberText(lo));
  }
  // A lower bound of +inf (or an upper bound of -inf) admits no x at all.
  if (lo >= kInfiniteBound) ThrowInputError(At(Index1("l", i)), "l < +inf", NumberText(lo));
  ThrowInputError(At(Index1("u", i)), "u > -inf", NumberText(hi));
}

double LowerBound(double v) { return v <= -kInfiniteBound ? -kInf : v; }
double UpperBound(double v) { return v >= kInfiniteBound ? kInf : v; }

}  // namespace

const char* ToString(QpStatus status) noexcept {
  static constexpr ChoiceName<QpStatus> kNames[] = {
      {"solved", QpStatus::kSolved},
      {"max_iterations", QpStatus::kMaxIterations},
      {"primal_infeasible", QpStatus::kPrimalInfeasible},
      {"dual_infeasible", QpStatus::kDualInfeasible},
      {"non_convex", QpStatus::kNonConvex},
      {"numerical_failure", QpStatus::kNumericalFailure}};
  for (const auto& [name, value] : kNames) {
    if (value == status) return name;
  }
  return "numerical_failure";
}

void QpSettings::Validate() const {
  if (solver != QpSolverKind::kActiveSet && solver != QpSolverKind::kInteriorPoint &&
      solver != QpSolverKind::kDualActiveSet) {
    ThrowInputError(At("solver"), "active_set, interior_point or dual_active_set",
                    std::to_string(static_cast<int>(solver)));
  }
}

QpSolver::Workspace::Workspace(int n_in, int m_in, const QpSettings& s) noexcept
    : n(n_in), m(m_in), settings(s) {}

void QpSolver::Workspace::Place(internal::Arena& arena) noexcept {
  arena.Fill(problem.h, n, n, 0.0);
  arena.Fill(problem.at, n, m, 0.0);
  arena.Fill(problem.row_norm, m, 0.0);
  arena.Fill(problem.tail_sq, m, 0.0);
  arena.Fill(problem.tail_from, m, n);
  arena.Fill(problem.bound_var, m, -1);  // A = 0: no row has a nonzero
  problem.general_end = m;
  arena.Fill(problem.bound_coef, m, 0.0);
  arena.Fill(problem.g, n, 0.0);
  arena.Fill(problem.l, m, -kInf);
  arena.Fill(problem.u, m, kInf);
  factor.Place(arena, n);
  for (internal::Vector* vec : {&products.hx, &products.aty}) arena.Fill(*vec, n, 0.0);
  arena.Fill(products.ax, m, 0.0);
  internal::ActiveSetState& w = active_set;
  arena.Fill(w.j, n, n, 0.0);
  arena.Fill(w.r, n, n, 0.0);
  arena.Fill(w.w_row, n, 0);
  arena.Fill(w.w_side, n, std::int8_t{0});
  arena.Fill(w.w_u, n, 0.0);
  arena.Fill(w.slot_of_row, m, -1);
  arena.Fill(w.redundant, m, std::int8_t{0});
  arena.Fill(x, n, 0.0);
  arena.Fill(y, m, 0.0);
  arena.Fill(active, m, std::int8_t{0});
  if (settings.solver == QpSolverKind::kDualActiveSet) internal::PlaceDualState(arena, dual, n, m);
  if (settings.solver != QpSolverKind::kInteriorPoint) {
    for (internal::Vector* vec : {&gi.x, &gi.jt_normal, &gi.primal_dir, &gi.dual_dir, &gi.jt_g,
                                  &gi.rt_b, &gi.g_eff, &gi.centre, &gi.outer_step}) {
      arena.Fill(*vec, n, 0.0);
    }
    arena.Fill(gi.ax, m, 0.0);
  } else {
    arena.Fill(ipm.kkt, n + m, n + m, 0.0);
    for (internal::IpmVectors* vec : {&ipm.point, &ipm.dir, &ipm.corr, &ipm.rhs, &ipm.res}) {
      vec->Place(arena, n, m);
    }
    arena.Fill(ipm.y, m, 0.0);
    arena.Fill(ipm.dy, m, 0.0);
    arena.Fill(ipm.rows.eq_rows, m, 0);
    arena.Fill(ipm.rows.eq_index, m, -1);
    arena.Fill(ipm.rows.has_l, m, std::int8_t{0});
    arena.Fill(ipm.rows.has_u, m, std::int8_t{0});
    arena.Fill(ipm.scratch.w, m, 0.0);
    arena.Fill(ipm.scratch.ad, m, 0.0);
    arena.Fill(ipm.scratch.reduced, n + m, 0.0);
    arena.Fill(ipm.scratch.nonzero, n, 0);
  }
}

std::size_t QpSolver::Workspace::ArenaOffset() noexcept {
  return internal::ArenaRound(sizeof(Workspace));
}

std::size_t QpSolver::Workspace::BlockBytes(int n, int m, const QpSettings& s) noexcept {
  Workspace probe(n, m, s);  // empty views: nothing is placed or written
  internal::Arena count(nullptr);
  probe.Place(count);
  return ArenaOffset() + count.Bytes();
}

QpSolver::Workspace* QpSolver::Workspace::Create(std::byte* block, std::size_t owned_units, int n,
                                                 int m, const QpSettings& s) noexcept {
  auto* ws = new (block) Workspace(n, m, s);
  ws->owned_units = owned_units;
  internal::Arena arena(block + ArenaOffset());
  ws->Place(arena);
  ws->factor.Factorize(ws->problem.h, s);  // H = 0: the O(n) diagonal path
  return ws;
}

void QpSolver::FreeWorkspace(Workspace* ws) noexcept {
  const std::size_t units = ws->owned_units;
  ws->~Workspace();
  if (units > 0) {
    std::allocator<internal::ArenaUnit>().deallocate(reinterpret_cast<internal::ArenaUnit*>(ws),
                                                     units);
  }
}

void internal::ProblemData::ClassifyRow(int i) noexcept {
  int nonzeros = 0, var = -1;
  for (int j = 0; j < at.rows() && nonzeros < 2; ++j) {
    if (at(j, i) != 0.0) {
      ++nonzeros;
      var = j;
    }
  }
  SetRowClass(i, nonzeros == 1 ? var : -1);
}

void internal::ProblemData::SetRowClass(int i, int var) noexcept {
  const auto slot = static_cast<std::size_t>(i);
  num_bound_rows += (var >= 0) - (bound_var[slot] >= 0);
  bound_var[slot] = var;
  bound_coef(i) = var >= 0 ? at(var, i) : 0.0;
  if (var < 0) {
    general_end = std::max(general_end, i + 1);
  } else if (i + 1 == general_end) {  // the last general row became a bound
    while (general_end > 0 && bound_var[static_cast<std::size_t>(general_end - 1)] >= 0) {
      --general_end;
    }
  }
}

void internal::IpmVectors::Place(Arena& arena, int n_in, int m_in) noexcept {
  arena.Fill(x, n_in, 0.0);
  for (Vector* vec : {&ye, &sl, &su, &zl, &zu}) arena.Fill(*vec, m_in, 0.0);
}

namespace {

// The constructors' checks of n, m and the settings.
void CheckSetup(int n, int m, const QpSettings& settings) {
  if (n < 1 || n > kMaxDimension) {
    ThrowInputError(At("n"), "a number of variables in [1, 100000]", std::to_string(n));
  }
  if (m < 0 || m > kMaxDimension) {
    ThrowInputError(At("m"), "a number of constraints in [0, 100000]", std::to_string(m));
  }
  CheckOptions(settings, "qp");  // the listing's ranges, then Validate()
  if (settings.solver == QpSolverKind::kInteriorPoint &&
      static_cast<long>(n) + m > kMaxIpmDimension) {
    ThrowInputError(At("m"),
                    "n + m <= " + std::to_string(kMaxIpmDimension) +
                        " for the interior point (its dense Newton matrix holds (n+m)^2 doubles, " +
                        "800 MB at the bound; use solver active_set)",
                    "n + m = " + std::to_string(n) + " + " + std::to_string(m));
  }
}

}  // namespace

std::size_t QpSolver::MemoryBytes(int n, int m, const QpSettings& settings) {
  CheckSetup(n, m, settings);
  return Workspace::BlockBytes(n, m, settings) + internal::kArenaAlign - 1;  // + alignment slack
}

QpSolver::QpSolver(int n, int m, const QpSettings& settings) {
  CheckSetup(n, m, settings);
  // BlockBytes is a whole number of ArenaUnits (every piece is rounded up).
  const std::size_t units = Workspace::BlockBytes(n, m, settings) / internal::kArenaAlign;
  internal::ArenaUnit* const block = std::allocator<internal::ArenaUnit>().allocate(units);
  ws_.reset(Workspace::Create(reinterpret_cast<std::byte*>(block), units, n, m, settings));
}

QpSolver::QpSolver(int n, int m, const QpSettings& settings, std::span<std::byte> memory) {
  const std::size_t need = MemoryBytes(n, m, settings);
  if (memory.size() < need) {
    ThrowInputError(At("memory"),
                    "at least " + std::to_string(need) + " bytes (QpSolver::MemoryBytes)",
                    std::to_string(memory.size()) + " bytes");
  }
  void* block = memory.data();
  std::size_t space = memory.size();
  std::align(internal::kArenaAlign, need - (internal::kArenaAlign - 1), block, space);
  ws_.reset(Workspace::Create(static_cast<std::byte*>(block), 0, n, m, settings));
}

QpSolver::~QpSolver() = default;
QpSolver::QpSolver(QpSolver&&) noexcept = default;
QpSolver& QpSolver::operator=(QpSolver&&) noexcept = default;

namespace {

// The first entry of H that is not finite or breaks symmetry beyond tol (both
// checks in one place for SetHessian and UpdateHessian); row < 0 if none.
struct MatrixDefect {
  Eigen::Index row = -1, col = -1;
  bool asymmetric = false;
  double tol = 0.0;
};

// Where FindHessianDefect's one pass found a defect: the first one in the
// order of the checks (non-finite entries before asymmetry, column-major).
MatrixDefect LocateHessianDefect(const Eigen::Ref<const Eigen::MatrixXd>& h, double tol) noexcept {
  MatrixDefect d;
  d.tol = tol;
  for (Eigen::Index j = 0; j < h.cols(); ++j) {
    for (Eigen::Index i = 0; i < h.rows(); ++i) {
      if (!std::isfinite(h(i, j))) {
        d.row = i;
        d.col = j;
        return d;
      }
    }
  }
  for (Eigen::Index j = 0; j < h.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < h.rows(); ++i) {
      if (std::abs(h(i, j) - h(j, i)) > tol) {
        d.row = i;
        d.col = j;
        d.asymmetric = true;
        return d;
      }
    }
  }
  return d;
}

// One pass over the pairs (h_ij, h_ji), i ≥ j: every entry finite (|v| ≤ max,
// false for NaN), the largest |h_ij| and the largest |h_ij − h_ji|; the
// symmetry tolerance is relative to the former. The defect is located only
// when there is one.
MatrixDefect FindHessianDefect(const Eigen::Ref<const Eigen::MatrixXd>& h,
                               double symmetry_tol) noexcept {
  constexpr double kMax = std::numeric_limits<double>::max();
  const Eigen::Index n = h.rows();
  bool finite = true;
  double largest = 0.0, asymmetry = 0.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = j; i < n; ++i) {
      const double a = std::abs(h(i, j)), b = std::abs(h(j, i));
      finite = finite && a <= kMax && b <= kMax;
      largest = std::max({largest, a, b});
      asymmetry = std::max(asymmetry, std::abs(h(i, j) - h(j, i)));
    }
  }
  const double tol = symmetry_tol * largest;
  if (finite && asymmetry <= tol) {
    MatrixDefect none;
    none.tol = tol;
    return none;
  }
  return LocateHessianDefect(h, tol);
}

// Stores H (both triangles from the lower) and factorises it (checked input).
void StoreHessian(QpSolver::Workspace& ws, const Eigen::Ref<const Eigen::MatrixXd>& H) noexcept {
  internal::Matrix& h = ws.problem.h;
  for (Eigen::Index j = 0; j < ws.n; ++j) {  // column j of the lower triangle, and its mirror
    for (Eigen::Index i = j; i < ws.n; ++i) h(i, j) = h(j, i) = H(i, j);
  }
  ws.factor.Factorize(ws.problem.h, ws.settings);
  ws.active_set.j_current = ws.active_set.jr_valid = false;
  ws.dual.ForgetFactor();
}

}  // namespace

void QpSolver::SetHessian(const Eigen::Ref<const Eigen::MatrixXd>& H) {
  Workspace& ws = *ws_;
  RequireSize("H", H.rows(), H.cols(), ws.n, ws.n);
  const MatrixDefect d = FindHessianDefect(H, ws.settings.symmetry_tol);
  if (d.row >= 0 && !d.asymmetric) {
    ThrowInputError(At(Index2("H", d.row, d.col)), "a finite number", NumberText(H(d.row, d.col)));
  }
  if (d.row >= 0) {
    const std::string i = std::to_string(d.row), j = std::to_string(d.col);
    ThrowInputError(At(Index2("H", d.row, d.col)),
                    "a symmetric matrix (H(" + i + "," + j + ") = H(" + j + "," + i + ") within " +
                        NumberText(d.tol) + ")",
                    NumberText(H(d.row, d.col)) + " vs " + NumberText(H(d.col, d.row)));
  }
  StoreHessian(ws, H);
}

bool QpSolver::UpdateHessian(const Eigen::Ref<const Eigen::MatrixXd>& H) noexcept {
  Workspace& ws = *ws_;
  FMPC_DEMAND(H.rows() == ws.n && H.cols() == ws.n);
  if (FindHessianDefect(H, ws.settings.symmetry_tol).row >= 0) return false;
  StoreHessian(ws, H);
  return true;
}

bool QpSolver::UpdateHessianFactored(const Eigen::Ref<const Eigen::MatrixXd>& H,
                                     const Eigen::Ref<const Eigen::MatrixXd>& F,
                                     const Eigen::Ref<const Eigen::MatrixXd>& J) noexcept {
  Workspace& ws = *ws_;
  const Eigen::Index n = ws.n, k = F.rows(), tail = n - k;
  FMPC_DEMAND(H.rows() == n && H.cols() == n && F.cols() == k && k <= n && J.rows() == k &&
              J.cols() == k);
  if (!AllFinite(H) || !AllFinite(F) || !AllFinite(J)) return false;
  ws.problem.h = H;  // symmetric as given (a precondition): no O(n²) strided mirror
  internal::ActiveSetState& w = ws.active_set;
  w.jr_valid = false;
  ws.dual.ForgetFactor();
  if (!ws.factor.SetUpperFactor(ws.problem.h, F, ws.settings)) {
    ws.factor.Factorize(ws.problem.h, ws.settings);
    w.j_current = false;
    return true;
  }
  // J = blockdiag(F⁻ᵀ, I/√σ) with Q = I: what EnsureJ would form.
  w.j.topLeftCorner(k, k) = J;
  w.j.topRightCorner(k, tail).setZero();
  w.j.bottomRows(tail).setZero();
  w.j.bottomRightCorner(tail, tail).diagonal().setConstant(1.0 / std::sqrt(ws.factor.sigma));
  w.j_current = true;
  w.updates = 0;
  return true;
}

namespace {

// Rows [i, i + K) of A copied into columns of Aᵀ, with each row's class
// (SetRowClass) counted in the same pass: the K entries of a column of A are
// adjacent, so one cache line serves K rows (A is column-major), and a
// simple-bound row is not scanned a second time. Then ‖a_i‖² of each copy.
template <int K>
void StoreRows(internal::ProblemData& p, const Eigen::Ref<const Eigen::MatrixXd>& A, int i) {
  const auto n = static_cast<int>(A.cols());
  double* col[K];
  int nonzeros[K] = {}, var[K] = {};
  for (int r = 0; r < K; ++r) col[r] = p.at.col(i + r).data();
  for (int j = 0; j < n; ++j) {
    const double* const a = A.data() + i + j * A.outerStride();
    for (int r = 0; r < K; ++r) {  // branch-free: a row's pattern is not predictable
      col[r][j] = a[r];
      const bool nonzero = a[r] != 0.0;
      nonzeros[r] += nonzero;
      var[r] = nonzero ? j : var[r];
    }
  }
  for (int r = 0; r < K; ++r) {
    p.SetRowClass(i + r, nonzeros[r] == 1 ? var[r] : -1);
    p.row_norm(i + r) = p.at.col(i + r).squaredNorm();  // of the contiguous copy (vectorised)
  }
}

// A into Aᵀ, four rows at a time (StoreRows); the square roots of norm()
// after the loop (independent, two per instruction).
void StoreConstraints(QpSolver::Workspace& ws,
                      const Eigen::Ref<const Eigen::MatrixXd>& A) noexcept {
  internal::ProblemData& p = ws.problem;
  int i = 0;
  for (; i + 4 <= ws.m; i += 4) StoreRows<4>(p, A, i);
  for (; i < ws.m; ++i) StoreRows<1>(p, A, i);
  p.row_norm = p.row_norm.cwiseSqrt();
  p.tail_sq.setZero();
  std::fill(p.tail_from.begin(), p.tail_from.end(), ws.n);
  ws.active_set.jr_valid = false;
  ws.dual.ForgetColumns();
}

// After row i of A was stored (finite, n entries): what depends on it;
// sq = ‖a_i‖² (the norm is that of Eigen's norm(): the square root of it).
// A full-row store (kept_tail false) leaves no kept tail (k = n, sum 0).
void FinishConstraintRow(QpSolver::Workspace& ws, int i, double sq,
                         bool kept_tail = false) noexcept {
  if (!kept_tail) {
    ws.problem.tail_from[static_cast<std::size_t>(i)] = ws.n;
    ws.problem.tail_sq(i) = 0.0;
  }
  ws.problem.row_norm(i) = std::sqrt(sq);
  ws.problem.ClassifyRow(i);
  if (ws.active_set.slot_of_row[i] >= 0) ws.active_set.jr_valid = false;
  ws.dual.ForgetColumn(i);
}

}  // namespace

void QpSolver::SetConstraints(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  Workspace& ws = *ws_;
  RequireSize("A", A.rows(), A.cols(), ws.m, ws.n);
  RequireFiniteMatrix("A", A);
  StoreConstraints(ws, A);
}

bool QpSolver::UpdateConstraints(const Eigen::Ref<const Eigen::MatrixXd>& A) noexcept {
  Workspace& ws = *ws_;
  FMPC_DEMAND(A.rows() == ws.m && A.cols() == ws.n);
  if (!AllFinite(A)) return false;
  StoreConstraints(ws, A);
  return true;
}

void QpSolver::SetConstraintRow(
    int i, const Eigen::Ref<const Eigen::VectorXd, 0, Eigen::InnerStride<>>& a) {
  Workspace& ws = *ws_;
  if (i < 0 || i >= ws.m) {
    ThrowInputError(At("i"), "a row index in [0, " + std::to_string(ws.m - 1) + "]",
                    std::to_string(i));
  }
  RequireSize("a", a.rows(), a.cols(), ws.n, 1);
  if (!AllFinite(a)) {
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      if (!std::isfinite(a(k)))
        ThrowInputError(At(Index1("a", k)), "a finite number", NumberText(a(k)));
    }
  }
  ws.problem.at.col(i) = a;  // then the norm of the contiguous copy (vectorised)
  FinishConstraintRow(ws, i, ws.problem.at.col(i).squaredNorm());
}

bool QpSolver::UpdateConstraintRow(int i, const Eigen::Ref<const Eigen::VectorXd>& a) noexcept {
  Workspace& ws = *ws_;
  FMPC_DEMAND(i >= 0 && i < ws.m && a.size() == ws.n);
  // One read of a decides finiteness too: a finite ‖a‖² has finite entries
  // (an overflowing one is checked entry by entry).
  const double sq = a.squaredNorm();
  if (!std::isfinite(sq) && !AllFinite(a)) return false;
  ws.problem.at.col(i) = a;
  FinishConstraintRow(ws, i, sq);
  return true;
}

bool QpSolver::UpdateConstraintRowHead(int i,
                                       const Eigen::Ref<const Eigen::VectorXd>& head) noexcept {
  Workspace& ws = *ws_;
  const auto k = static_cast<int>(head.size());
  FMPC_DEMAND(i >= 0 && i < ws.m && k <= ws.n);
  const double head_sq = head.squaredNorm();  // finite: finite entries (as UpdateConstraintRow)
  if (!std::isfinite(head_sq) && !AllFinite(head)) return false;
  internal::ProblemData& p = ws.problem;
  int& from = p.tail_from[static_cast<std::size_t>(i)];
  if (from != k) {
    p.tail_sq(i) = p.at.col(i).tail(ws.n - k).squaredNorm();
    from = k;
  }
  p.at.col(i).head(k) = head;
  FinishConstraintRow(ws, i, head_sq + p.tail_sq(i), true);
  return true;
}

void QpSolver::SetGradient(const Eigen::Ref<const Eigen::VectorXd>& g) {
  Workspace& ws = *ws_;
  RequireSize("g", g.rows(), g.cols(), ws.n, 1);
  RequireFiniteVector("g", g);
  ws.problem.g = g;
  ws.problem.data_finite = true;
}

void QpSolver::SetBounds(const Eigen::Ref<const Eigen::VectorXd>& l,
                         const Eigen::Ref<const Eigen::VectorXd>& u) {
  Workspace& ws = *ws_;
  RequireSize("l", l.rows(), l.cols(), ws.m, 1);
  RequireSize("u", u.rows(), u.cols(), ws.m, 1);
  for (int i = 0; i < ws.m; ++i) {  // one test per row; the message only on failure
    const double lo = l(i), hi = u(i);
    if (!(lo <= hi) || lo >= kInfiniteBound || hi <= -kInfiniteBound) ThrowBadBounds(i, lo, hi);
  }
  for (int i = 0; i < ws.m; ++i) {
    ws.problem.l(i) = LowerBound(l(i));
    ws.problem.u(i) = UpperBound(u(i));
  }
  ws.problem.bounds_crossed = false;
}

QpSummary QpSolver::Solve(const Eigen::Ref<const Eigen::VectorXd>& g,
                          const Eigen::Ref<const Eigen::VectorXd>& l,
                          const Eigen::Ref<const Eigen::VectorXd>& u) noexcept {
  Workspace& ws = *ws_;
  FMPC_DEMAND(g.size() == ws.n && l.size() == ws.m && u.size() == ws.m);
  ws.problem.g = g;
  ws.problem.data_finite = AllFinite(g);
  ws.problem.bounds_crossed = false;
  for (int i = 0; i < ws.m; ++i) {
    if (std::isnan(l(i)) || std::isnan(u(i))) ws.problem.data_finite = false;
    if (l(i) > u(i) || l(i) >= kInfiniteBound || u(i) <= -kInfiniteBound) {
      ws.problem.bounds_crossed = true;  // no x satisfies this row
    }
    ws.problem.l(i) = LowerBound(l(i));
    ws.problem.u(i) = UpperBound(u(i));
  }
  return Solve();
}

QpSummary QpSolver::Solve() noexcept {
  const auto start = std::chrono::steady_clock::now();
  Workspace& ws = *ws_;
  QpSummary summary;
  if (!ws.problem.data_finite) {
    summary.status = QpStatus::kNumericalFailure;
  } else if (ws.problem.bounds_crossed) {
    summary.status = QpStatus::kPrimalInfeasible;
  } else if (ws.factor.nonconvex) {
    summary.status = QpStatus::kNonConvex;
  } else if (ws.settings.solver == QpSolverKind::kInteriorPoint) {
    summary = internal::SolveInteriorPoint(ws);
  } else {
    summary = internal::SolveActiveSet(ws);
  }
  if (summary.status == QpStatus::kNonConvex || !ws.problem.data_finite ||
      ws.problem.bounds_crossed) {
    ws.x.setZero();
    ws.y.setZero();
    std::fill(ws.active.begin(), ws.active.end(), std::int8_t{0});
  }
  const auto stop = std::chrono::steady_clock::now();
  summary.solve_time_us = std::chrono::duration<double, std::micro>(stop - start).count();
  return summary;
}

void QpSolver::WarmStart(const Eigen::Ref<const Eigen::VectorXd>& x,
                         const Eigen::Ref<const Eigen::VectorXd>& y) {
  Workspace& ws = *ws_;
  RequireSize("x", x.rows(), x.cols(), ws.n, 1);
  RequireSize("y", y.rows(), y.cols(), ws.m, 1);
  RequireFiniteVector("x", x);
  RequireFiniteVector("y", y);
  internal::ClearActiveSet(ws.active_set);
  for (int i = 0; i < ws.m && ws.active_set.q < ws.n; ++i) {
    if (y(i) == 0.0) continue;
    ws.active_set.w_row[ws.active_set.q] = i;
    ws.active_set.w_side[ws.active_set.q] = y(i) > 0.0 ? 1 : -1;
    ws.active_set.slot_of_row[i] = ws.active_set.q;
    ++ws.active_set.q;
  }
  ws.active_set.jr_valid = ws.active_set.q == 0 && ws.active_set.j_current;
  ws.x = x;
  ws.y = y;
  ws.have_solution = true;
  ws.warm_pending = true;
}

void QpSolver::WarmStart(std::span<const std::int8_t> active_set) {
  Workspace& ws = *ws_;
  if (static_cast<int>(active_set.size()) != ws.m) {
    ThrowInputError(At("active_set"), std::to_string(ws.m) + " entries",
                    std::to_string(active_set.size()));
  }
  for (int i = 0; i < ws.m; ++i) {
    if (active_set[i] < -1 || active_set[i] > 1) {
      ThrowInputError(At(Index1("active_set", i)), "-1, 0 or 1", std::to_string(active_set[i]));
    }
  }
  internal::ClearActiveSet(ws.active_set);
  for (int i = 0; i < ws.m && ws.active_set.q < ws.n; ++i) {
    if (active_set[i] == 0) continue;
    ws.active_set.w_row[ws.active_set.q] = i;
    ws.active_set.w_side[ws.active_set.q] = active_set[i];
    ws.active_set.slot_of_row[i] = ws.active_set.q;
    ++ws.active_set.q;
  }
  ws.active_set.jr_valid = ws.active_set.q == 0 && ws.active_set.j_current;
  ws.warm_pending = true;
}

void QpSolver::ShiftWarmStart(int rows_per_stage, int vars_per_stage) {
  Workspace& ws = *ws_;
  if (rows_per_stage < 0 || rows_per_stage > ws.m) {
    ThrowInputError(At("rows_per_stage"), "a number of rows in [0, " + std::to_string(ws.m) + "]",
                    std::to_string(rows_per_stage));
  }
  if (vars_per_stage < 0 || vars_per_stage > ws.n) {
    ThrowInputError(At("vars_per_stage"),
                    "a number of variables in [0, " + std::to_string(ws.n) + "]",
                    std::to_string(vars_per_stage));
  }
  if (!ws.have_solution) {
    ResetWarmStart();
    return;
  }
  internal::ActiveSetState& w = ws.active_set;
  internal::ClearActiveSet(w);
  for (int i = 0; i + rows_per_stage < ws.m && w.q < ws.n; ++i) {
    const std::int8_t side =
        ws.active[static_cast<std::size_t>(i) + static_cast<std::size_t>(rows_per_stage)];
    if (side == 0) continue;
    w.w_row[w.q] = i;
    w.w_side[w.q] = side;
    w.slot_of_row[i] = w.q;
    ++w.q;
  }
  w.jr_valid = w.q == 0 && w.j_current;
  const int keep = ws.n - vars_per_stage;
  for (int j = 0; j < keep; ++j) ws.x(j) = ws.x(j + vars_per_stage);  // in place, front to back
  ws.warm_pending = true;
}

void QpSolver::ResetWarmStart() noexcept {
  internal::ClearActiveSet(ws_->active_set);
  ws_->have_solution = false;
  ws_->warm_pending = false;
}

QpSolver::VectorView QpSolver::x() const noexcept { return {ws_->x.data(), ws_->x.size()}; }
QpSolver::VectorView QpSolver::y() const noexcept { return {ws_->y.data(), ws_->y.size()}; }
std::span<const std::int8_t> QpSolver::active_set() const noexcept { return ws_->active; }
int QpSolver::num_variables() const noexcept { return ws_->n; }
int QpSolver::num_constraints() const noexcept { return ws_->m; }
const QpSettings& QpSolver::settings() const noexcept { return ws_->settings; }

}  // namespace fmpc::qp
