#include "fmpc/control/horizon.hpp"

#include <limits>

#include "fmpc/common/demand.hpp"
#include "fmpc/common/error.hpp"

namespace fmpc::control {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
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
      dstack_(5 * hp_),
      free_(5 * hp_),
      h_(num_variables(), num_variables()),
      c_(num_rows(), num_variables()),
      g_(num_variables()),
      l_(num_rows()),
      u_(num_rows()),
      block_count_(hc_) {
  CheckOptions(options);  // ranges and Validate(), as for a file
  FMPC_DEMAND(layout.families >= 0 && layout.rate_rows >= 0 && layout.input_rows >= 0);
  for (int t : tracked_) FMPC_DEMAND(t >= 0 && t < 5);
  // How many weighted inputs use each block (input blocking).
  block_count_.setZero();
  const int weighted = input_cost_ == InputCostHorizon::kPrediction ? hp_ : hc_;
  for (int i = 0; i < weighted; ++i) ++block_count_(Block(i));
  // Constant part of the constraint matrix: slack columns and slack bounds.
  c_.setZero();
  const int families = layout_.families;
  for (int f = 0; f < families; ++f) {
    const int slack = 3 * hc_ + f;
    for (int i = 0; i < hp_; ++i) {
      const int row = 2 * (f * hp_ + i);
      c_(row, slack) = -1.0;     // a x_i + b − ξ ≤ hi
      c_(row + 1, slack) = 1.0;  // a x_i + b + ξ ≥ lo
    }
    c_(2 * families * hp_ + f, slack) = 1.0;  // ξ_f ≥ 0
  }
  if (layout_.rate_rows > 0) {
    const int slack = 3 * hc_ + families;
    for (int k = 0; k < layout_.rate_rows; ++k) {
      c_(RateRow(k), slack) = -1.0;
      c_(RateRow(k) + 1, slack) = 1.0;
    }
    c_(RateRow(layout_.rate_rows), slack) = 1.0;  // ξ_r ≥ 0
  }
  ClearConstraints();
  phi_.setZero();
  gamma_.setZero();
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

void Horizon::BuildHessian(const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  const int nu = 3 * hc_;
  h_.setZero();
  auto huu = h_.topLeftCorner(nu, nu);
  for (int i = 0; i < hp_; ++i) {
    for (int k = 0; k < 3; ++k) {
      const auto row = gamma_.row(5 * i + tracked_[static_cast<std::size_t>(k)]).head(nu);
      huu.noalias() += q(k) * row.transpose() * row;
    }
  }
  for (int j = 0; j < hc_; ++j) {
    for (int k = 0; k < 3; ++k) huu(3 * j + k, 3 * j + k) += block_count_(j) * r(k);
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
  g_.setZero();
  auto gu = g_.head(nu);
  for (int i = 0; i < hp_; ++i) {
    for (int k = 0; k < 3; ++k) {
      const int row = 5 * i + tracked_[static_cast<std::size_t>(k)];
      gu.noalias() += (q(k) * free_(row)) * gamma_.row(row).head(nu).transpose();
    }
  }
  const int weighted = input_cost_ == InputCostHorizon::kPrediction ? hp_ : hc_;
  for (int i = 0; i < weighted; ++i) {
    gu.segment<3>(3 * Block(i)) -= r.cwiseProduct(u_ref.col(i));
  }
  g_.tail(slacks()) = rho;
}

int Horizon::RateRow(int k) const { return 2 * layout_.families * hp_ + layout_.families + 2 * k; }

int Horizon::InputRow(int k) const {
  return RateRow(layout_.rate_rows) + (layout_.rate_rows > 0 ? 1 : 0) + k;
}

void Horizon::ClearConstraints() {
  const int nu = 3 * hc_;
  auto clear_pairs = [&](int first, int pairs) {
    for (int row = first; row < first + 2 * pairs; row += 2) {
      c_.row(row).head(nu).setZero();
      c_.row(row + 1).head(nu).setZero();
      l_(row) = -kInf;
      u_(row) = kInf;
      l_(row + 1) = -kInf;
      u_(row + 1) = kInf;
    }
  };
  const int families = layout_.families;
  clear_pairs(0, families * hp_);
  l_.segment(2 * families * hp_, families).setZero();
  u_.segment(2 * families * hp_, families).setConstant(kInf);
  if (layout_.rate_rows > 0) {
    clear_pairs(RateRow(0), layout_.rate_rows);
    l_(RateRow(layout_.rate_rows)) = 0.0;
    u_(RateRow(layout_.rate_rows)) = kInf;
  }
  for (int k = 0; k < layout_.input_rows; ++k) {
    c_.row(InputRow(k)).head(nu).setZero();
    l_(InputRow(k)) = -kInf;
    u_(InputRow(k)) = kInf;
  }
}

void Horizon::SetConstraint(int f, int i, const RowVector5d& a, double b, double lo, double hi) {
  FMPC_DEMAND(f >= 0 && f < layout_.families && i >= 1 && i <= hp_);
  const int row = 2 * (f * hp_ + (i - 1));
  const int nu = 3 * hc_;
  const int srow = 5 * (i - 1);
  c_.row(row).head(nu).noalias() = a * gamma_.middleRows<5>(srow);
  c_.row(row + 1).head(nu) = c_.row(row).head(nu);
  const double offset = a.dot(free_.segment<5>(srow)) + b;
  u_(row) = hi - offset;
  l_(row + 1) = lo - offset;
}

void Horizon::SetRateRow(int k, int j, const Eigen::RowVector3d& w,
                         const Eigen::RowVector3d& w_prev, double lo, double hi) {
  FMPC_DEMAND(k >= 0 && k < layout_.rate_rows && j >= 0 && j < hc_);
  const int row = RateRow(k);
  c_.row(row).head(3 * hc_).setZero();
  c_.block<1, 3>(row, 3 * j) = w;
  if (j > 0) c_.block<1, 3>(row, 3 * (j - 1)) = -w_prev;
  c_.row(row + 1).head(3 * hc_) = c_.row(row).head(3 * hc_);
  u_(row) = hi;
  l_(row + 1) = lo;
}

void Horizon::SetInputRow(int k, int j, const Eigen::RowVector3d& w, double lo, double hi) {
  FMPC_DEMAND(k >= 0 && k < layout_.input_rows && j >= 0 && j < hc_);
  const int row = InputRow(k);
  c_.row(row).head(3 * hc_).setZero();
  c_.block<1, 3>(row, 3 * j) = w;
  l_(row) = lo;
  u_(row) = hi;
}

void Horizon::Predict(const Eigen::Ref<const Eigen::VectorXd>& z,
                      Eigen::Ref<Eigen::Matrix<double, 5, Eigen::Dynamic>> states) const {
  FMPC_DEMAND(states.cols() >= hp_);
  for (int i = 0; i < hp_; ++i) {
    states.col(i).noalias() = gamma_.middleRows<5>(5 * i) * z.head(3 * hc_);
    states.col(i) += free_.segment<5>(5 * i);
  }
}

}  // namespace fmpc::control
