#include "fmpc/control/horizon.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "fmpc/common/demand.hpp"
#include "fmpc/common/error.hpp"

namespace fmpc::control {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Eigen 3.4's matrix-vector product (GeneralMatrixVector.h) sums every entry
// of y = M x over panels of kGemvPanel columns, left to right, when M has at
// least kGemvPanelFrom columns (in one pass over all of them otherwise).
constexpr int kGemvPanelFrom = 128;
constexpr int kGemvPanel = 16;

// y = M x for a matrix M whose non-zeros in columns j0 .. j1−1 all lie in
// rows rows(j0, j1) = {first, end}: the dense product restricted to those
// rows, panel by panel, so that every entry is summed as the dense product
// sums it (the rows left out would add an exact zero). Below kGemvPanelFrom
// columns, the dense product itself.
template <class Rows>
void BandedProduct(const Eigen::MatrixXd& m, const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::VectorXd> y, Rows rows) {
  const auto cols = static_cast<int>(m.cols());
  if (cols < kGemvPanelFrom) {
    y.noalias() = m * x;
    return;
  }
  y.setZero();
  for (int j0 = 0; j0 < cols; j0 += kGemvPanel) {
    const int width = std::min(kGemvPanel, cols - j0);
    const auto [first, end] = rows(j0, j0 + width);
    if (end <= first) continue;
    y.segment(first, end - first).noalias() +=
        m.block(first, j0, end - first, width) * x.segment(j0, width);
  }
}
}  // namespace

void HorizonOptions::Validate() const {
  if (control_steps > prediction_steps) {
    ThrowInputError({"", 0, "control_steps"},
                    "at most prediction_steps (" + std::to_string(prediction_steps) + ")",
                    std::to_string(control_steps));
  }
}

Horizon::Horizon(const HorizonOptions& options, TrackedRows tracked, HorizonLayout layout)
    : hp_(options.prediction_steps),
      hc_(options.control_steps),
      layout_(layout),
      tracked_{tracked.e, tracked.psi, tracked.v},
      input_cost_(options.input_cost),
      a_(static_cast<std::size_t>(hp_)),
      b_(static_cast<std::size_t>(hp_)),
      b1_(static_cast<std::size_t>(hp_), Matrix53d::Zero()),
      d_(static_cast<std::size_t>(hp_)),
      lambda_(3, 3 * hc_),
      carried_(5, 3 * hc_),
      carried_next_(5, 3 * hc_),
      psi_(5 * hp_, 3),
      gd_(5 * hp_, 3),
      phi_(5 * hp_, 5),
      gamma_(5 * hp_, 3 * hc_),
      gamma_t_(3 * hc_, 5 * hp_),
      dstack_(5 * hp_),
      free_(5 * hp_),
      tracked_t_(3 * hc_, 3 * hp_),
      tracked_gamma_(3 * hp_, 3 * hc_),
      weighted_gamma_(3 * hp_, 3 * hc_),
      tracked_free_(3 * hp_),
      h_(num_variables(), num_variables()),
      ct_(num_variables(), num_rows()),
      g_(num_variables()),
      l_(num_rows()),
      u_(num_rows()),
      block_count_(hc_),
      pair_a_(static_cast<std::size_t>(layout.families * hp_), RowVector5d::Zero()),
      pair_live_(static_cast<std::size_t>(layout.families * hp_), 0),
      pair_set_(static_cast<std::size_t>(layout.families * hp_), 0),
      rate_block_(static_cast<std::size_t>(layout.rate_rows), -1),
      input_block_(static_cast<std::size_t>(layout.input_rows), -1),
      row_changed_(static_cast<std::size_t>(num_rows()), 0),
      row_head_(static_cast<std::size_t>(num_rows()), 0) {
  if (hc_ == hp_) {  // the stage-wise factor's storage (BuildHessianFactored)
    factor_.setZero(3 * hc_, 3 * hc_);
    inverse_factor_.setZero(3 * hc_, 3 * hc_);
    stage_.resize(static_cast<std::size_t>(hp_));
  }
  CheckOptions(options);  // ranges and Validate(), as for a file
  FMPC_DEMAND(layout.families >= 0 && layout.rate_rows >= 0 && layout.input_rows >= 0);
  for (int t : tracked_) FMPC_DEMAND(t >= 0 && t < 5);
  // How many weighted inputs use each block (input blocking).
  block_count_.setZero();
  const int weighted = input_cost_ == InputCostHorizon::kPrediction ? hp_ : hc_;
  for (int i = 0; i < weighted; ++i) ++block_count_(Block(i));
  // Constant part of the constraint matrix: slack columns and slack bounds.
  ct_.setZero();
  const int families = layout_.families;
  for (int f = 0; f < families; ++f) {
    const int slack = 3 * hc_ + f;
    for (int i = 0; i < hp_; ++i) {
      const int row = 2 * (f * hp_ + i);
      ct_(slack, row) = -1.0;     // a x_i + b − ξ ≤ hi
      ct_(slack, row + 1) = 1.0;  // a x_i + b + ξ ≥ lo
    }
    ct_(slack, StateRows() + f) = 1.0;  // ξ_f ≥ 0
  }
  if (layout_.rate_rows > 0) {
    const int slack = 3 * hc_ + families;
    for (int k = 0; k < layout_.rate_rows; ++k) {
      ct_(slack, RateRow(k)) = -1.0;
      ct_(slack, RateRow(k) + 1) = 1.0;
    }
    ct_(slack, RateRow(layout_.rate_rows)) = 1.0;  // ξ_r ≥ 0
  }
  // RowHead's lengths: a state row of step i, SetConstraint's `used`; the others, all inputs.
  for (int row = 0; row < num_rows(); ++row) {
    const bool state = row < StateRows();
    row_head_[static_cast<std::size_t>(row)] = state ? 3 * (Block((row / 2) % hp_) + 1) : 3 * hc_;
  }
  changed_rows_.reserve(static_cast<std::size_t>(num_rows()));
  ClearConstraints();
  phi_.setZero();
  gamma_.setZero();
  gamma_t_.setZero();
  tracked_t_.setZero();
  tracked_gamma_.setZero();
  weighted_gamma_.setZero();
  tracked_free_.setZero();
  lambda_.setZero();
  psi_.setZero();
  gd_.setZero();
  dstack_.setZero();
  free_.setZero();
  h_.setZero();
  g_.setZero();
}

void Horizon::SetStepModel(int i, const Matrix5d& a, const Matrix53d& b, const Vector5d& d,
                           const Matrix53d& b1) {
  FMPC_DEMAND(i >= 0 && i < hp_);
  a_[static_cast<std::size_t>(i)] = a;
  b_[static_cast<std::size_t>(i)] = b;
  b1_[static_cast<std::size_t>(i)] = b1;
  d_[static_cast<std::size_t>(i)] = d;
}

void Horizon::SetConstantModel(const Matrix5d& a, const Matrix53d& b, const Vector5d& d,
                               const Matrix53d& b1) {
  for (int i = 0; i < hp_; ++i) SetStepModel(i, a, b, d, b1);
  Condense();
}

void Horizon::SetLag(const Eigen::Vector3d& alpha) {
  FMPC_DEMAND((alpha.array() >= 0.0).all() && (alpha.array() < 1.0).all());
  lag_ = true;
  alpha_ = alpha;
}

void Horizon::Condense() {
  // x_{i+1} = A_i x_i + B_i U_{b(i)} + d_i, from x_0: Φ_0 = I, Γ_0 = 0, D_0 = 0.
  Matrix5d phi = Matrix5d::Identity();
  Vector5d dsum = Vector5d::Zero();
  for (int i = 0; i < hp_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int row = 5 * i;
    phi = (a_[k] * phi).eval();
    dsum = (a_[k] * dsum + d_[k]).eval();
    phi_.middleRows<5>(row) = phi;
    dstack_.segment<5>(row) = dsum;
    // Γ_{i+1} = A_i Γ_i + B_i E_{b(i)}; only blocks ≤ b(i) are non-zero.
    const int blocks = Block(i) + 1;
    if (i == 0) {
      gamma_.middleRows<5>(row).setZero();
    } else {
      gamma_.block(row, 0, 5, 3 * blocks).noalias() =
          a_[k] * gamma_.block(row - 5, 0, 5, 3 * blocks);
      gamma_.block(row, 3 * blocks, 5, 3 * (hc_ - blocks)).setZero();
    }
    gamma_.block<5, 3>(row, 3 * Block(i)) += b_[k];
    // A constant offset on every applied input: G_{i+1} = A_i G_i + B_i + B1_i.
    if (i == 0) {
      gd_.middleRows<5>(row) = b_[k] + b1_[k];
    } else {
      gd_.middleRows<5>(row) = a_[k] * gd_.middleRows<5>(row - 5) + b_[k] + b1_[k];
    }
  }
  if (lag_) CondenseLag();
  TransposeGamma();                   // SetConstraint's rows read Γᵀ
  if (!StageWise()) GatherTracked();  // stage-wise: only a dense BuildHessian needs S
  AcknowledgeRows(false);             // Γ changed: every state row of C is rebuilt
}

void Horizon::CondenseLag() {
  // a_i = α^i a_0 + Λ_i U: Γ_{i+1} += B1_i Λ_i (and what A carries of the
  // earlier terms), Ψ_{i+1} = A_i Ψ_i + B1_i diag(α^i),
  // Λ_{i+1} = diag(α) Λ_i + diag(1 − α) E_b(i). Γ without the lag terms is
  // already in gamma_; the lag terms are accumulated in a second pass.
  lambda_.setZero();
  carried_.setZero();  // the lag terms of Γ_i so far
  Eigen::Vector3d alpha_i = Eigen::Vector3d::Ones();
  for (int i = 0; i < hp_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const int row = 5 * i;
    carried_next_.noalias() = a_[k] * carried_;
    carried_next_.noalias() += b1_[k] * lambda_;
    carried_.swap(carried_next_);
    gamma_.middleRows<5>(row) += carried_;
    const Matrix53d psi_term = b1_[k] * alpha_i.asDiagonal();
    if (i == 0) {
      psi_.middleRows<5>(row) = psi_term;
    } else {
      psi_.middleRows<5>(row) = a_[k] * psi_.middleRows<5>(row - 5) + psi_term;
    }
    lambda_.array().colwise() *= alpha_.array();
    lambda_.middleCols<3>(3 * Block(i)) +=
        Eigen::Matrix3d((Eigen::Vector3d::Ones() - alpha_).asDiagonal());
    alpha_i = alpha_i.cwiseProduct(alpha_);
  }
}

void Horizon::TransposeGamma() {
  // Γᵀ by stage over the causal part only (the rest is zero, since construction).
  for (int i = 0; i < hp_; ++i) {
    const int used = 3 * (Block(i) + 1);
    gamma_t_.block(0, 5 * i, used, 5) = gamma_.block(5 * i, 0, 5, used).transpose();
  }
}

void Horizon::GatherTracked() {
  // S: row 3i + k = the tracked row t_k of Γ_{i+1}, and Sᵀ, from the columns
  // of Γᵀ (TransposeGamma), over the causal part only.
  for (int i = 0; i < hp_; ++i) {
    const int used = 3 * (Block(i) + 1);
    for (int k = 0; k < 3; ++k) {
      const int t = 5 * i + tracked_[static_cast<std::size_t>(k)];
      tracked_gamma_.row(3 * i + k).head(used) = gamma_t_.col(t).head(used).transpose();
      tracked_t_.col(3 * i + k).head(used) = gamma_t_.col(t).head(used);
    }
  }
}

void Horizon::BuildHessian(const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  // H_uu = Sᵀ diag(q) S, S block lower triangular: stage i's rows are zero
  // beyond column 3(b(i) + 1), so block column j of H only sums stages ≥ j.
  // The lower triangle is built panel by panel of kPanelBlocks block columns
  // (one matrix product each, over the stages and columns that can be
  // non-zero), then mirrored.
  const int nu = 3 * hc_;
  if (StageWise()) GatherTracked();  // Condense left S out
  for (int i = 0; i < hp_; ++i)
    weighted_gamma_.middleRows<3>(3 * i) = q.asDiagonal() * tracked_gamma_.middleRows<3>(3 * i);
  h_.setZero();
  for (int p0 = 0; p0 < hc_; p0 += kPanelBlocks) {
    const int c0 = 3 * p0;
    const int width = 3 * std::min(kPanelBlocks, hc_ - p0);
    const int rows = 3 * hp_ - c0;  // stages p0 .. Hp−1
    h_.block(c0, c0, nu - c0, width).noalias() =
        weighted_gamma_.block(c0, c0, rows, nu - c0).transpose() *
        tracked_gamma_.block(c0, c0, rows, width);
  }
  auto huu = h_.topLeftCorner(nu, nu);
  for (int c = 1; c < nu; ++c) huu.col(c).head(c) = huu.row(c).head(c).transpose();
  for (int j = 0; j < hc_; ++j) {
    for (int k = 0; k < 3; ++k) huu(3 * j + k, 3 * j + k) += block_count_(j) * r(k);
  }
}

namespace {

// U upper triangular with U Uᵀ = m (m symmetric positive definite): the
// Cholesky factor of the reversed matrix, reversed (E m E = L Lᵀ, U = E L E).
Eigen::Matrix3d UpperCholesky(const Eigen::Matrix3d& m) {
  const Eigen::Matrix3d reversed = m.reverse();
  const Eigen::Matrix3d lower = reversed.llt().matrixL();
  return lower.reverse();
}

}  // namespace

void Horizon::BuildHessianFactored(const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  FMPC_DEMAND(StageWise());
  RiccatiBackward(q, r);
  StageWiseHessian(r);
  StageWiseFactor();
  StageWiseInverseFactor();
}

void Horizon::RiccatiBackward(const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  // x_{k+1} = A_k x_k + B_k u_k (k = 0..Hp−1) with cost Σ_{k=1..Hp} x_kᵀQx_k +
  // Σ_k u_kᵀRu_k = Σ_k (u_k + K_k x_k)ᵀRe_k(u_k + K_k x_k) for x_0 = 0.
  Matrix5d qx = Matrix5d::Zero();
  for (std::size_t k = 0; k < 3; ++k) qx(tracked_[k], tracked_[k]) += q(static_cast<int>(k));
  Matrix5d p = qx;  // P_{k+1}: closed-loop cost-to-go (Joseph form, stays PSD)
  Matrix5d w = qx;  // W_{k+1}: open-loop cost-to-go (H's blocks)
  for (int i = hp_ - 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    const Matrix5d& a = a_[k];
    const Matrix53d& b = b_[k];
    RiccatiStage& st = stage_[k];
    st.bw.noalias() = b.transpose() * w;
    const Eigen::Matrix<double, 3, 5> bp = b.transpose() * p;
    Eigen::Matrix3d re = bp * b;
    re.diagonal() += r;
    st.u = UpperCholesky(re);
    st.u_inv_t = st.u.triangularView<Eigen::Upper>().solve(Eigen::Matrix3d::Identity()).transpose();
    // K = Re⁻¹BᵀPA = U⁻ᵀU⁻¹BᵀPA.
    st.k.noalias() = st.u_inv_t * (st.u_inv_t.transpose() * (bp * a));
    st.ku.noalias() = st.k.transpose() * st.u;
    st.a_cl = a;
    st.a_cl.noalias() -= b * st.k;
    if (i == 0) break;  // P_0, W_0 are not needed
    Matrix5d next = qx;
    next.noalias() += st.a_cl.transpose() * p * st.a_cl;
    next.noalias() += st.k.transpose() * r.asDiagonal() * st.k;
    p = 0.5 * (next + next.transpose());
    Matrix5d wn = qx;
    wn.noalias() += a.transpose() * w * a;
    w = 0.5 * (wn + wn.transpose());
  }
}

void Horizon::StageWiseHessian(const Eigen::Vector3d& r) {
  // Block (i, j ≤ i): H_ij = B_iᵀW_{i+1}Γ_{i+1,j} (+R on the diagonal),
  // Γ_{i+1,j} = the 5×3 block (5i, 3j) of Γ; fixed-size block products, the
  // upper triangle by block transposes (H exactly symmetric).
  auto huu = h_.topLeftCorner(3 * hc_, 3 * hc_);
  for (int i = 0; i < hp_; ++i) {
    const Eigen::Matrix<double, 3, 5>& bw = stage_[static_cast<std::size_t>(i)].bw;
    for (int j = 0; j < i; ++j) {
      huu.block<3, 3>(3 * i, 3 * j).noalias() = bw * gamma_.block<5, 3>(5 * i, 3 * j);
      huu.block<3, 3>(3 * j, 3 * i) = huu.block<3, 3>(3 * i, 3 * j).transpose();
    }
    Eigen::Matrix3d d = bw * gamma_.block<5, 3>(5 * i, 3 * i);
    d.diagonal() += r;
    d(0, 1) = d(1, 0);
    d(0, 2) = d(2, 0);
    d(1, 2) = d(2, 1);
    huu.block<3, 3>(3 * i, 3 * i) = d;
  }
}

void Horizon::StageWiseFactor() {
  // F = Tᵀ blockdiag(U_k): block (j, k) = Γ_{k,j}ᵀK_kᵀU_k for j < k (x_k =
  // rows 5(k−1).. of Γ), U_k for j = k; zero below the diagonal blocks.
  for (int k = 0; k < hp_; ++k) {
    const RiccatiStage& st = stage_[static_cast<std::size_t>(k)];
    factor_.block<3, 3>(3 * k, 3 * k) = st.u.triangularView<Eigen::Upper>();
    for (int j = 0; j < k; ++j) {
      factor_.block<3, 3>(3 * j, 3 * k).noalias() =
          gamma_.block<5, 3>(5 * (k - 1), 3 * j).transpose() * st.ku;
    }
  }
}

void Horizon::StageWiseInverseFactor() {
  // J = T⁻¹ blockdiag(U_k⁻ᵀ): u = J w is u_k = U_k⁻ᵀw_k − K_k x_k with
  // x_{k+1} = (A_k − B_kK_k) x_k + B_kU_k⁻ᵀw_k, x_0 = 0. Block column j:
  // U_j⁻ᵀ on the diagonal, −K_k Y_k below, Y_{j+1} = B_jU_j⁻ᵀ and
  // Y_{k+1} = (A_k − B_kK_k) Y_k (∂x_k/∂w_j); zero above the diagonal.
  for (int j = 0; j < hp_; ++j) {
    const RiccatiStage& sj = stage_[static_cast<std::size_t>(j)];
    inverse_factor_.block<3, 3>(3 * j, 3 * j) = sj.u_inv_t.triangularView<Eigen::Lower>();
    Matrix53d y = b_[static_cast<std::size_t>(j)] * sj.u_inv_t;
    for (int k = j + 1; k < hp_; ++k) {
      const RiccatiStage& sk = stage_[static_cast<std::size_t>(k)];
      inverse_factor_.block<3, 3>(3 * k, 3 * j).noalias() = -sk.k * y;
      if (k + 1 < hp_) y = (sk.a_cl * y).eval();
    }
  }
}

void Horizon::BuildGradient(const Vector5d& x0, const Eigen::Ref<const Eigen::Matrix3Xd>& u_ref,
                            const Eigen::Vector3d& q, const Eigen::Vector3d& r,
                            const Eigen::Ref<const Eigen::VectorXd>& rho,
                            const Eigen::Vector3d& input_offset, const Eigen::Vector3d& lag_state) {
  FMPC_DEMAND(u_ref.cols() >= hp_ && rho.size() == slacks());
  const int nu = 3 * hc_;
  free_.noalias() = phi_ * x0;
  free_ += dstack_;
  if (!input_offset.isZero(0.0)) free_.noalias() += gd_ * input_offset;
  if (lag_) free_.noalias() += psi_ * lag_state;
  auto gu = g_.head(nu);
  if (StageWise()) {
    StageWiseGradient(q);
  } else {
    // g_U = Sᵀ diag(q) f, f = the tracked rows of the free response.
    for (int i = 0; i < hp_; ++i) {
      for (int k = 0; k < 3; ++k) {
        tracked_free_(3 * i + k) = q(k) * free_(5 * i + tracked_[static_cast<std::size_t>(k)]);
      }
    }
    // Sᵀ's column 3i + k (stage i) is zero below row 3(b(i) + 1).
    BandedProduct(tracked_t_, tracked_free_, gu, [this, nu](int, int j1) {
      return std::pair{0, std::min(nu, 3 * (Block((j1 - 1) / 3) + 1))};
    });
  }
  const int weighted = input_cost_ == InputCostHorizon::kPrediction ? hp_ : hc_;
  for (int i = 0; i < weighted; ++i) {
    gu.segment<3>(3 * Block(i)) -= r.cwiseProduct(u_ref.col(i));
  }
  g_.tail(slacks()) = rho;
}

void Horizon::StageWiseGradient(const Eigen::Vector3d& q) {
  // g_U = Γᵀ Q f by the adjoint recursion, O(H_p): λ_k = Q f_k + A_kᵀλ_{k+1}
  // (k = H_p..1, λ_{H_p+1} = 0) and g_{U_i} = B_iᵀλ_{i+1}; f_k = rows 5(k−1)..
  // of the free response.
  Vector5d lambda = Vector5d::Zero();
  for (int i = hp_ - 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    if (i + 1 < hp_) lambda = (a_[k + 1].transpose() * lambda).eval();
    for (std::size_t t = 0; t < 3; ++t) {
      lambda(tracked_[t]) += q(static_cast<int>(t)) * free_(5 * i + tracked_[t]);
    }
    g_.segment<3>(3 * i).noalias() = b_[k].transpose() * lambda;
  }
}

int Horizon::RateRow(int k) const { return StateRows() + layout_.families + 2 * k; }

int Horizon::InputRow(int k) const {
  return RateRow(layout_.rate_rows) + (layout_.rate_rows > 0 ? 1 : 0) + k;
}

void Horizon::ClearConstraints() {
  // Bounds now; the C rows of the state pairs lazily (FinishConstraints), so
  // that a pair set again with the same row a keeps its C row unchanged.
  l_.setConstant(-kInf);
  u_.setConstant(kInf);
  rows_finite_ = true;
  const int families = layout_.families;
  l_.segment(StateRows(), families).setZero();
  std::fill(pair_set_.begin(), pair_set_.end(), std::uint8_t{0});
  if (layout_.rate_rows > 0) {
    l_(RateRow(layout_.rate_rows)) = 0.0;
    for (int k = 0; k < layout_.rate_rows; ++k) ClearInputBlocks(RateRow(k), rate_block_, k, 2);
  }
  for (int k = 0; k < layout_.input_rows; ++k) ClearInputBlocks(InputRow(k), input_block_, k, 1);
}

void Horizon::ClearInputBlocks(int row, std::vector<int>& blocks, int k, int pairs) {
  const auto kk = static_cast<std::size_t>(k);
  const int j = blocks[kk];
  if (j < 0) return;
  for (int r = row; r < row + pairs; ++r) {
    ct_.block<3, 1>(3 * j, r).setZero();
    if (j > 0) ct_.block<3, 1>(3 * (j - 1), r).setZero();
    MarkChanged(r);
  }
  blocks[kk] = -1;
}

void Horizon::MarkChanged(int row) {
  auto& flag = row_changed_[static_cast<std::size_t>(row)];
  if (all_rows_changed_ || flag != 0) return;
  flag = 1;
  changed_rows_.push_back(row);  // each row once: capacity num_rows(), no allocation
}

void Horizon::FinishConstraints() {
  const int nu = 3 * hc_;
  for (std::size_t p = 0; p < pair_set_.size(); ++p) {
    if (pair_set_[p] != 0 || pair_live_[p] == 0) continue;
    const int row = 2 * static_cast<int>(p);
    ct_.col(row).head(nu).setZero();
    ct_.col(row + 1).head(nu).setZero();
    pair_live_[p] = 0;
    MarkChanged(row);
    MarkChanged(row + 1);
  }
}

void Horizon::AcknowledgeRows(bool sent) {
  for (int row : changed_rows_) row_changed_[static_cast<std::size_t>(row)] = 0;
  changed_rows_.clear();
  all_rows_changed_ = !sent;
}

void Horizon::SetConstraint(int f, int i, const RowVector5d& a, double b, double lo, double hi) {
  FMPC_DEMAND(f >= 0 && f < layout_.families && i >= 1 && i <= hp_);
  const int pair = f * hp_ + (i - 1);
  const auto p = static_cast<std::size_t>(pair);
  const int row = 2 * pair;
  const int srow = 5 * (i - 1);
  if (all_rows_changed_ || pair_live_[p] == 0 || pair_a_[p] != a) {
    // Γ_i is zero beyond its first b(i) + 1 blocks (so is this C row there):
    // the row is a Γ_i over those columns, from the contiguous columns of Γ_iᵀ.
    const int used = 3 * (Block(i - 1) + 1);
    const auto g = gamma_t_.middleCols<5>(srow).topRows(used);
    auto upper = ct_.col(row).head(used);
    // Each entry sums the five products in the order of Eigen's (SSE2)
    // five-term dot product, (p0 + p2) + (p1 + p3) + p4, which this row was
    // computed with before: C is the same bit for bit.
    upper = ((g.col(0) * a(0) + g.col(2) * a(2)) + (g.col(1) * a(1) + g.col(3) * a(3))) +
            g.col(4) * a(4);
    ct_.col(row + 1).head(used) = upper;
    // A finite sum has finite terms; an overflowing one is checked term by term.
    if (!std::isfinite(upper.sum()) && !upper.allFinite()) rows_finite_ = false;
    pair_a_[p] = a;
    pair_live_[p] = 1;
    MarkChanged(row);
    MarkChanged(row + 1);
  }
  pair_set_[p] = 1;
  const double offset = a.dot(free_.segment<5>(srow)) + b;
  u_(row) = hi - offset;
  l_(row + 1) = lo - offset;
}

void Horizon::SetRateRow(int k, int j, const Eigen::RowVector3d& w,
                         const Eigen::RowVector3d& w_prev, double lo, double hi) {
  FMPC_DEMAND(k >= 0 && k < layout_.rate_rows && j >= 0 && j < hc_);
  const int row = RateRow(k);
  ClearInputBlocks(row, rate_block_, k, 2);
  for (int r = row; r < row + 2; ++r) {
    ct_.block<3, 1>(3 * j, r) = w.transpose();
    if (j > 0) ct_.block<3, 1>(3 * (j - 1), r) = -w_prev.transpose();
  }
  if (!w.allFinite() || !w_prev.allFinite()) rows_finite_ = false;
  rate_block_[static_cast<std::size_t>(k)] = j;
  MarkChanged(row);
  MarkChanged(row + 1);
  u_(row) = hi;
  l_(row + 1) = lo;
}

void Horizon::SetInputRow(int k, int j, const Eigen::RowVector3d& w, double lo, double hi) {
  FMPC_DEMAND(k >= 0 && k < layout_.input_rows && j >= 0 && j < hc_);
  const int row = InputRow(k);
  ClearInputBlocks(row, input_block_, k, 1);
  ct_.block<3, 1>(3 * j, row) = w.transpose();
  if (!w.allFinite()) rows_finite_ = false;
  input_block_[static_cast<std::size_t>(k)] = j;
  MarkChanged(row);
  l_(row) = lo;
  u_(row) = hi;
}

void Horizon::ShiftActiveSet(std::span<const std::int8_t> last, int input_rows_per_step,
                             std::span<std::int8_t> next) const {
  const auto rows = static_cast<std::size_t>(num_rows());
  FMPC_DEMAND(last.size() == rows && next.size() == rows);
  FMPC_DEMAND(layout_.rate_rows % hc_ == 0);
  FMPC_DEMAND(layout_.input_rows == 0 ||
              (input_rows_per_step > 0 && layout_.input_rows % input_rows_per_step == 0));
  std::copy(last.begin(), last.end(), next.begin());  // the slack rows keep their state
  // `stages` groups of `per` rows from row `first`: group s takes group s + 1.
  auto shift = [&](int first, int stages, int per) {
    for (int s = 0; s + 1 < stages; ++s) {
      const std::ptrdiff_t to = first + s * per;
      std::copy_n(last.begin() + to + per, per, next.begin() + to);
    }
  };
  for (int f = 0; f < layout_.families; ++f) shift(2 * f * hp_, hp_, 2);
  if (layout_.rate_rows > 0) shift(RateRow(0), hc_, 2 * layout_.rate_rows / hc_);
  if (layout_.input_rows > 0) {
    shift(InputRow(0), layout_.input_rows / input_rows_per_step, input_rows_per_step);
  }
}

void Horizon::Predict(const Eigen::Ref<const Eigen::VectorXd>& z,
                      Eigen::Matrix<double, 5, Eigen::Dynamic>& states) const {
  FMPC_DEMAND(states.cols() >= hp_);
  // The stacked states x_1..x_Hp are the first 5 H_p entries of `states`
  // (column-major): one product Γ U + free response.
  Eigen::Map<Eigen::VectorXd> stacked(states.data(), 5 * hp_);
  // Γ's column j (block j/3) is zero above stage j/3 (row 5·(j/3)).
  BandedProduct(gamma_, z.head(3 * hc_), stacked, [this](int j0, int) {
    return std::pair{5 * (j0 / 3), 5 * hp_};
  });
  stacked += free_;
}

}  // namespace fmpc::control
