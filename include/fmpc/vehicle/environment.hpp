// What the world does to a vehicle besides its actuators, at one instant: the
// road friction under it, an external force and moment on the body (side
// wind), and the road's slope (docs/vehicle.md §3.6). The twin-track plant
// (plant.hpp) and the model-exact plant (fmpc/sim/kinodynamic_plant.hpp) take
// it per step; fmpc/sim/disturbance.hpp computes it from the scenario.
//
// Slope. The road surface under the vehicle has grade θ (rad, + uphill along
// the road's direction of travel) and bank φ (rad, + left side up, i.e. the
// road falls to the right of its direction of travel). As Z-Y-X Euler angles
// of the road frame (yaw ψ_road, pitch θ nose up, roll φ left side up),
// gravity per unit mass in the road frame is
//   g_road = (−g sin θ, −g cos θ sin φ, −g cos θ cos φ)   (tangent, left, normal),
// and a vehicle yawed by Δψ = ψ − ψ_road within the road plane sees the
// in-plane part rotated by −Δψ:
//   a_x = cos Δψ g_road,x + sin Δψ g_road,y
//   a_y = −sin Δψ g_road,x + cos Δψ g_road,y
// and the normal load m g cos θ cos φ (GravityOnSlope, SlopeGravity::InBody).
#pragma once

#include <cmath>

#include "fmpc/vehicle/params.hpp"

namespace fmpc::vehicle {

/// The vehicle's surroundings at one instant (all zero but μ: a flat road in
/// still air).
struct Environment {
  double mu = 1.0;            ///< tyre-road friction under the vehicle [-]
  double side_force = 0.0;    ///< external force on the body at the CG, body +y (left) [N]
  double yaw_moment = 0.0;    ///< external yaw moment on the body, + counter-clockwise [N m]
  double grade = 0.0;         ///< road grade θ, + uphill [rad]
  double bank = 0.0;          ///< road bank φ, + left side up [rad]
  double road_heading = 0.0;  ///< yaw ψ_road of the road's direction of travel [rad]
};

/// Gravity's in-plane part in the body frame, per unit mass [m/s²].
struct BodyGravity {
  double ax = 0.0;  ///< along body x
  double ay = 0.0;  ///< along body y
};

/// Gravity on the sloped road, per unit mass, in the road frame.
struct SlopeGravity {
  double along = 0.0;        ///< along the road's direction of travel, −g sin θ [m/s²]
  double left = 0.0;         ///< to its left, −g cos θ sin φ [m/s²]
  double load_factor = 1.0;  ///< share of the weight pressing into the road, cos θ cos φ [-]

  /// In the body frame of a vehicle yawed by Δψ = ψ − ψ_road, given cos Δψ, sin Δψ.
  [[nodiscard]] BodyGravity InBody(double cos_heading, double sin_heading) const noexcept {
    return {cos_heading * along + sin_heading * left, -sin_heading * along + cos_heading * left};
  }
  /// In the body frame of a vehicle yawed by heading = Δψ [rad].
  [[nodiscard]] BodyGravity InBody(double heading) const noexcept {
    return InBody(std::cos(heading), std::sin(heading));
  }
};

/// Gravity for grade θ [rad] and bank φ [rad] (formulas in the header comment).
[[nodiscard]] inline SlopeGravity GravityOnSlope(double grade, double bank) noexcept {
  return {-kGravity * std::sin(grade), -kGravity * std::cos(grade) * std::sin(bank),
          std::cos(grade) * std::cos(bank)};
}

}  // namespace fmpc::vehicle
