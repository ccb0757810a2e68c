// Vectors of the kinodynamic tracking model, the reference at one station, and
// the model parameters (DESIGN.md §4, paper §II; maths in docs/theory.md §4).
//
// Frames and signs (ISO 8855): body x forward, y left, yaw positive
// counter-clockwise; the lateral error e is positive when the CG is to the LEFT
// of the path. ' = d/ds (s = arc length along the path [m]), a dot = d/dt.
#pragma once

#include <Eigen/Core>

namespace fmpc::model {

/// Tracking state x = [e, ψ̃, ṽ, v_y, γ]  (paper (1)):
/// lateral error [m], heading error ψ̃ = ψ − ψ_p − ψ_pv [rad], speed error
/// ṽ = V − v_r [m/s], body lateral velocity at the CG [m/s], yaw rate [rad/s].
using State = Eigen::Matrix<double, 5, 1>;
inline constexpr Eigen::Index kE = 0;
inline constexpr Eigen::Index kPsi = 1;
inline constexpr Eigen::Index kV = 2;
inline constexpr Eigen::Index kVy = 3;
inline constexpr Eigen::Index kGamma = 4;

/// Flat state x_p = [e, ė, ψ̃, ψ̃̇, ṽ]  (paper (22)) [m, m/s, rad, rad/s, m/s].
/// Same Eigen type as State (so the two cannot be overloaded on): functions
/// name which one they take.
using FlatState = Eigen::Matrix<double, 5, 1>;
inline constexpr Eigen::Index kFlatE = 0;
inline constexpr Eigen::Index kFlatDe = 1;
inline constexpr Eigen::Index kFlatPsi = 2;
inline constexpr Eigen::Index kFlatDpsi = 3;
inline constexpr Eigen::Index kFlatV = 4;

/// Input u = [F_x, F_y, M_z]: resultant force and yaw moment on the body, body
/// frame, at the CG [N, N, N m]  (paper (2)).
using Input = Eigen::Vector3d;
inline constexpr Eigen::Index kFx = 0;
inline constexpr Eigen::Index kFy = 1;
inline constexpr Eigen::Index kMz = 2;

/// Flat input ν = [ë, ψ̃̈, ṽ̇]  [m/s², rad/s², m/s²]  (paper (23)).
using FlatInput = Eigen::Vector3d;
inline constexpr Eigen::Index kNuE = 0;
inline constexpr Eigen::Index kNuPsi = 1;
inline constexpr Eigen::Index kNuV = 2;

/// Everything the model needs about the reference at station s. Filled by the
/// caller from its path and speed profile (the model knows no geometry); the
/// sideslip fields by WithSideslip() (sideslip.hpp), zero = amendment off.
struct ReferencePoint {
  double s = 0.0;         ///< station (arc length) [m]
  double x = 0.0;         ///< path point, world frame [m]
  double y = 0.0;         ///< path point, world frame [m]
  double psi_p = 0.0;     ///< path heading ψ_p [rad]
  double kappa = 0.0;     ///< curvature κ = ψ_p' [1/m]
  double dkappa = 0.0;    ///< κ' = ψ_p'' [1/m²]
  double ddkappa = 0.0;   ///< κ'' [1/m³]
  double v = 0.0;         ///< reference speed v_r [m/s]
  double dv = 0.0;        ///< v_r' [1/s]
  double ddv = 0.0;       ///< v_r'' [1/(m s)]
  double psi_pv = 0.0;    ///< sideslip amendment ψ_pv, paper (9) [rad]
  double dpsi_pv = 0.0;   ///< ψ_pv' [rad/m]
  double ddpsi_pv = 0.0;  ///< ψ_pv'' [rad/m²]
};

/// Vehicle constants the tracking model and the sideslip amendment use. The
/// scenario runner fills them from the vehicle parameters (cornering_stiffness:
/// half the rear axle's tyre-model stiffness at static load); the defaults are
/// the DESIGN §8 default car (cornering_stiffness: about 22 /rad times the
/// rear-wheel static load of that car). Every number must be finite and
/// > 0 (the listing's exclusive minimum; CheckOptions enforces it).
struct ModelParams {
  double mass = 1412.0;                  ///< m [kg]
  double yaw_inertia = 1536.7;           ///< I_z [kg m²]
  double lf = 1.06;                      ///< CG to front axle l_f [m]
  double lr = 1.85;                      ///< CG to rear axle l_r [m]
  double cornering_stiffness = 55000.0;  ///< C_y, one tyre at nominal load [N/rad]
  bool sideslip_amendment = true;        ///< use ψ_pv of paper (9); false: ψ_pv ≡ 0

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mass", self.mass,
            {.unit = "kg", .doc = "vehicle mass", .min = 0.0, .min_exclusive = true});
    v.Field("yaw_inertia", self.yaw_inertia,
            {.unit = "kg m^2", .doc = "yaw moment of inertia", .min = 0.0, .min_exclusive = true});
    v.Field("lf", self.lf,
            {.unit = "m", .doc = "CG to front axle", .min = 0.0, .min_exclusive = true});
    v.Field("lr", self.lr,
            {.unit = "m", .doc = "CG to rear axle", .min = 0.0, .min_exclusive = true});
    v.Field("cornering_stiffness", self.cornering_stiffness,
            {.unit = "N/rad",
             .doc = "one tyre's cornering stiffness at nominal load",
             .min = 0.0,
             .min_exclusive = true});
    v.Field("sideslip_amendment", self.sideslip_amendment,
            {.doc = "desired yaw includes the steady-state sideslip psi_pv (paper eq. 9)"});
  }
};

}  // namespace fmpc::model
