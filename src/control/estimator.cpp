#include "fmpc/control/estimator.hpp"

#include <Eigen/Cholesky>

#include "fmpc/common/demand.hpp"

namespace fmpc::control {

DisturbanceGain DesignDisturbanceGain(const Eigen::Matrix<double, 5, 3>& b, const Matrix3d& w,
                                      const Eigen::Matrix<double, 5, 5>& v) {
  constexpr int kMaxIterations = 200000;
  constexpr double kTolerance = 1e-13;
  DisturbanceGain out;
  Matrix3d p = w;
  for (int k = 1; k <= kMaxIterations; ++k) {
    const Eigen::Matrix<double, 5, 5> s = b * p * b.transpose() + v;
    const Eigen::Matrix<double, 3, 5> pbt = p * b.transpose();
    const Matrix3d next = p - pbt * s.ldlt().solve(pbt.transpose()) + w;
    const double change = (next - p).norm();
    p = 0.5 * (next + next.transpose());
    FMPC_DEMAND(p.allFinite());
    out.iterations = k;
    if (change <= kTolerance * p.norm()) break;
  }
  const Eigen::Matrix<double, 5, 5> s = b * p * b.transpose() + v;
  out.gain = s.ldlt().solve(b * p).transpose();  // (S⁻¹ B P)ᵀ = P Bᵀ S⁻¹ (S, P symmetric)
  out.covariance = p;
  return out;
}

}  // namespace fmpc::control
