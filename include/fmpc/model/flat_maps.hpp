// Flat maps of the tracking model (paper §III, DESIGN.md §4, docs/theory.md
// §4.3-§4.5): measurement → states, state ↔ flat state, input ↔ flat input,
// reference input, and the FMPC constraint functions of the flat state.
//
// Notation as in tracking_model.hpp: θ = ψ̃ + ψ_pv, V = ṽ + v_r, ' = d/ds.
// Reference quantities are read from `ref` (sideslip fields as filled by
// WithSideslip); params.mass and params.yaw_inertia are used. All functions
// are noexcept and allocation-free.
#pragma once

#include <Eigen/Core>

#include "fmpc/model/types.hpp"

namespace fmpc::model {

/// Plant measurement: world pose of the CG and body-frame velocities.
struct BodyMeasurement {
  double x = 0.0;         ///< CG position, world frame [m] (not used: e comes from the projection)
  double y = 0.0;         ///< CG position, world frame [m] (not used)
  double psi = 0.0;       ///< yaw angle, world frame [rad], any branch
  double vx = 0.0;        ///< body longitudinal velocity at the CG [m/s]
  double vy = 0.0;        ///< body lateral velocity at the CG [m/s]
  double yaw_rate = 0.0;  ///< γ [rad/s]
};

/// Result of projecting the CG onto the path (done by the caller).
struct PathProjection {
  double s = 0.0;      ///< station of the closest point [m]; `ref` must be taken there
  double e = 0.0;      ///< signed lateral error, left of the path positive [m]
  double psi_p = 0.0;  ///< path heading ψ_p(s) [rad], any branch
};

/// Tracking state and flat state of one measurement.
struct TrackingStates {
  State x;       ///< [e, ψ̃, ṽ, v_y, γ]
  FlatState xp;  ///< [e, ė, ψ̃, ψ̃̇, ṽ]
};

/// `angle` [rad] wrapped to (−π, π].
[[nodiscard]] double WrapAngle(double angle) noexcept;

/// ψ̃ = wrap(ψ − ψ_p − ψ_pv), θ = ψ̃ + ψ_pv, ė = v_x sin θ + v_y cos θ,
/// V = v_x cos θ − v_y sin θ, ṽ = V − v_r, ψ̃̇ = γ − (κ + ψ_pv') V.
[[nodiscard]] TrackingStates FromMeasurement(const BodyMeasurement& measurement,
                                             const PathProjection& projection,
                                             const ReferencePoint& ref) noexcept;

/// The inverse of FromMeasurement for a CG on the path normal: the pose at
/// lateral offset e from the path point of `ref`, yaw ψ_p + ψ_pv + ψ̃, and the
/// body velocities v_x = ConsistentVx(x, ref), v_y, γ of the state x.
[[nodiscard]] BodyMeasurement MeasurementFromState(const State& x,
                                                   const ReferencePoint& ref) noexcept;

/// x → x_p: ė = (v_y + V sin θ)/cos θ (from (3) with the consistent v_x) and
/// ψ̃̇ from (4). |cos θ| floored at kMinAbsCosHeading.
[[nodiscard]] FlatState StateToFlat(const State& x, const ReferencePoint& ref) noexcept;

/// x_p → x: v_y = ė cos θ − V sin θ (12), γ = ψ̃̇ + (κ + ψ_pv') V (11).
[[nodiscard]] State FlatToState(const FlatState& xp, const ReferencePoint& ref) noexcept;

/// (x_p, u) → ν: ë from (13), ṽ̇ from (5), ψ̃̈ from (14).
[[nodiscard]] FlatInput InputToFlat(const FlatState& xp, const Input& u, const ReferencePoint& ref,
                                    const ModelParams& params) noexcept;

/// (x_p, ν) → u, (15)-(17): with a = ë + κ V², b = ṽ̇ − κ V ė + v_r' V,
///   F_x/m = sin θ a + cos θ b,   F_y/m = cos θ a − sin θ b,
///   M_z/I_z = ψ̃̈ + (κ' + ψ_pv'') V² + (κ + ψ_pv')(ṽ̇ + v_r' V).
[[nodiscard]] Input FlatToInput(const FlatState& xp, const FlatInput& nu, const ReferencePoint& ref,
                                const ModelParams& params) noexcept;

/// Reference (feedforward) input u* = FlatToInput(0, 0, ref, params): the
/// forces that keep a vehicle with zero tracking error on the reference.
[[nodiscard]] Input ReferenceInput(const ReferencePoint& ref, const ModelParams& params) noexcept;

/// A scalar function of the flat state at one station and its gradient:
/// f(x_p + δ) ≈ value + gradient · δ.
struct FlatRow {
  double value = 0.0;
  Eigen::Matrix<double, 1, 5> gradient = Eigen::Matrix<double, 1, 5>::Zero();
};

/// Lateral velocity g(ė, ψ̃, ṽ; s) = ė cos θ − V sin θ (12) and its gradient
/// [0, cos θ, −ė sin θ − V cos θ, 0, −sin θ] (DESIGN §5, errata of (29)).
[[nodiscard]] FlatRow LateralVelocityRow(const FlatState& xp, const ReferencePoint& ref) noexcept;

/// Yaw rate γ(x_p) = ψ̃̇ + (κ + ψ_pv')(ṽ + v_r) (11), affine in x_p: gradient
/// [0, 0, 0, 1, κ + ψ_pv'] (exact, DESIGN §5 errata of (27)).
[[nodiscard]] FlatRow YawRateRow(const FlatState& xp, const ReferencePoint& ref) noexcept;

}  // namespace fmpc::model
