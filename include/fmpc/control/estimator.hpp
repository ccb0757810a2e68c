// The offset-free MPCs' disturbance estimator (docs/theory.md §10.1).
//
// Both MPCs predict x⁺ = A x + B (u + d) + c with a constant input
// disturbance d on their three decision channels (the FMPC: the flat inputs
// of its three chains; the LTV MPC: F_x, F_y, M_z). The whole state is
// measured, so the one-step residual of the measured state,
//   r_k = y_k − (A y_{k−1} + B (u_{k−1} + d̂) + c) = B (d − d̂) + v_k,
// is a measurement of d through B. With d a random walk, d⁺ = d + w,
// w ~ N(0, W), and v ~ N(0, V), the steady-state Kalman filter of d is
//   d̂ ← d̂ + L r,   L = P Bᵀ (B P Bᵀ + V)⁻¹,
// P the stabilising solution of the discrete Riccati equation
//   P = P − P Bᵀ (B P Bᵀ + V)⁻¹ B P + W
// (the Kalman filter of the system d⁺ = d + w, r = B d + v). The error then
// decays as d̃⁺ = (I − L B) d̃, whose eigenvalues lie in [0, 1) for a full
// column rank B. The gain is designed once, at construction.
#pragma once

#include <Eigen/Core>

#include "fmpc/control/options.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::control {

using Matrix3d = Eigen::Matrix3d;

struct DisturbanceGain {
  Eigen::Matrix<double, 3, 5> gain;  ///< L
  Matrix3d covariance;               ///< P, the steady-state prior covariance of d
  int iterations = 0;                ///< Riccati iterations to convergence
};

/// L and P for residual matrix b (5×3, full column rank), disturbance
/// increment covariance w (3×3, positive definite) and residual noise
/// covariance v (5×5, positive definite). Iterates the Riccati recursion from
/// P = W to a relative change below 1e-13 (aborts on a non-finite result).
[[nodiscard]] DisturbanceGain DesignDisturbanceGain(const Eigen::Matrix<double, 5, 3>& b,
                                                    const Matrix3d& w,
                                                    const Eigen::Matrix<double, 5, 5>& v);

/// Anti-windup bound of the disturbance estimate, in acceleration units
/// [m/s², rad/s²] per channel (scaled like the channels: |d̂_k| ≤ this · scale_k).
inline constexpr double kMaxDisturbance = 30.0;

/// The offset-free estimator of `options` (offset_free, estimator,
/// horizon.sample_time) for residual matrix b (5×3, the decision input's
/// one-sample effect) and channel scale `scale` (m, m, I_z for forces): d a
/// random walk of intensity σ_d per √s in acceleration units, scaled to the
/// channels; the residual's noise from the two measurements it differences,
/// V = σ_m² (I + A Aᵀ) ≈ 2 σ_m² I. L = 0 when offset_free is off. Shared by
/// both MPCs and the NMPC (fmpc::nmpc).
[[nodiscard]] Eigen::Matrix<double, 3, 5> OffsetFreeGain(const ControllerOptions& options,
                                                         const Eigen::Matrix<double, 5, 3>& b,
                                                         const Eigen::Vector3d& scale);

/// The curvature jumps between reference points a and b (b.s ≥ a.s): κ_b
/// differs from its trapezoidal continuation κ_a + ½ (κ'_a + κ'_b)(s_b − s_a)
/// by more than kCurvatureJump. The estimators skip the update over such a
/// sample: their predictions assume a differentiable κ (the flat map reads κ',
/// the tracking models hold κ over the sample), so the residual there is an
/// artefact of the coordinates, not a disturbance (docs/theory.md §10.1).
inline constexpr double kCurvatureJump =
    1e-3;  ///< [1/m]; a clothoid's κ' step of 1e-3 1/m² over 1 m leaves 5e-4
[[nodiscard]] bool CurvatureJumps(const model::ReferencePoint& a,
                                  const model::ReferencePoint& b) noexcept;

}  // namespace fmpc::control
