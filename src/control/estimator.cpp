#include "fmpc/control/estimator.hpp"

#include <Eigen/Cholesky>
#include <cmath>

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

Eigen::Matrix<double, 3, 5> OffsetFreeGain(const ControllerOptions& options,
                                           const Eigen::Matrix<double, 5, 3>& b,
                                           const Eigen::Vector3d& scale) {
  if (!options.offset_free) return Eigen::Matrix<double, 3, 5>::Zero();
  const double ts = options.horizon.sample_time;
  const EstimatorOptions& est = options.estimator;
  const Eigen::Vector3d w_diag =
      (est.disturbance_std * est.disturbance_std * ts) * scale.cwiseAbs2();
  const Eigen::Matrix<double, 5, 5> v =
      2.0 * est.measurement_std * est.measurement_std * Eigen::Matrix<double, 5, 5>::Identity();
  return DesignDisturbanceGain(b, Matrix3d(w_diag.asDiagonal()), v).gain;
}

bool CurvatureJumps(const model::ReferencePoint& a, const model::ReferencePoint& b) noexcept {
  const double continued = a.kappa + 0.5 * (a.dkappa + b.dkappa) * (b.s - a.s);
  return std::abs(b.kappa - continued) > kCurvatureJump;
}

}  // namespace fmpc::control
