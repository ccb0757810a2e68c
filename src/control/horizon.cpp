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

Horizon::Horizon(const HorizonOptions& options, TrackedRows tracked, int families)
    : hp_(options.prediction_steps),
      hc_(options.control_steps),
      families_(families),
      tracked_{tracked.e, tracked.psi, tracked.v},
      input_cost_(options.input_cost),
      a_(static_cast<std::size_t>(hp_)),
      b_(static_cast<std::size_t>(hp_)),
      d_(static_cast<std::size_t>(hp_)),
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
  FMPC_DEMAND(families >= 0);
  for (int t : tracked_) FMPC_DEMAND(t >= 0 && t < 5);
  // How many weighted inputs use each block (input blocking).
  block_count_.setZero();
  const int weighted = input_cost_ == InputCostHorizon::kPrediction ? hp_ : hc_;
  for (int i = 0; i < weighted; ++i) ++block_count_(Block(i));
  // Constant part of the constraint matrix: slack columns and slack bounds.
  c_.setZero();
  for (int f = 0; f < families_; ++f) {
    const int slack = 3 * hc_ + f;
    for (int i = 0; i < hp_; ++i) {
      const int row = 2 * (f * hp_ + i);
      c_(row, slack) = -1.0;     // a x_i + b − ξ ≤ lim
      c_(row + 1, slack) = 1.0;  // a x_i + b + ξ ≥ −lim
    }
    c_(2 * families_ * hp_ + f, slack) = 1.0;  // ξ_f ≥ 0
  }
  ClearConstraints();
  phi_.setZero();
  gamma_.setZero();
  dstack_.setZero();
  free_.setZero();
  h_.setZero();
  g_.setZero();
}

void Horizon::SetStepModel(int i, const Matrix5d& a, const Matrix53d& b, const Vector5d& d) {
  FMPC_DEMAND(i >= 0 && i < hp_);
  a_[static_cast<std::size_t>(i)] = a;
  b_[static_cast<std::size_t>(i)] = b;
  d_[static_cast<std::size_t>(i)] = d;
}

void Horizon::SetConstantModel(const Matrix5d& a, const Matrix53d& b, const Vector5d& d) {
  for (int i = 0; i < hp_; ++i) SetStepModel(i, a, b, d);
  Condense();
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
                            const Eigen::Ref<const Eigen::VectorXd>& rho) {
  FMPC_DEMAND(u_ref.cols() >= hp_ && rho.size() == families_);
  const int nu = 3 * hc_;
  free_.noalias() = phi_ * x0;
  free_ += dstack_;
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
  g_.tail(families_) = rho;
}

void Horizon::ClearConstraints() {
  const int rows = 2 * families_ * hp_;
  for (int row = 0; row < rows; row += 2) {
    c_.row(row).head(3 * hc_).setZero();
    c_.row(row + 1).head(3 * hc_).setZero();
    l_(row) = -kInf;
    u_(row) = kInf;
    l_(row + 1) = -kInf;
    u_(row + 1) = kInf;
  }
  l_.tail(families_).setZero();
  u_.tail(families_).setConstant(kInf);
}

void Horizon::SetConstraint(int f, int i, const RowVector5d& a, double b, double limit) {
  FMPC_DEMAND(f >= 0 && f < families_ && i >= 1 && i <= hp_);
  const int row = 2 * (f * hp_ + (i - 1));
  const int nu = 3 * hc_;
  const int srow = 5 * (i - 1);
  c_.row(row).head(nu).noalias() = a * gamma_.middleRows<5>(srow);
  c_.row(row + 1).head(nu) = c_.row(row).head(nu);
  const double offset = a.dot(free_.segment<5>(srow)) + b;
  u_(row) = limit - offset;
  l_(row + 1) = -limit - offset;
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
