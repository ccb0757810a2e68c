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
// and the normal load m g cos θ cos φ (GravityOnSlope).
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

/// Gravity on the sloped road in the body frame, per unit mass.
struct SlopeGravity {
  double ax = 0.0;           ///< along body x [m/s²] (−g sin θ when Δψ = 0)
  double ay = 0.0;           ///< along body y [m/s²] (−g cos θ sin φ when Δψ = 0)
  double load_factor = 1.0;  ///< share of the weight pressing into the road, cos θ cos φ [-]
};

/// Gravity for grade θ [rad], bank φ [rad] and body yaw relative to the road's
/// direction heading = ψ − ψ_road [rad] (formulas in the header comment).
[[nodiscard]] inline SlopeGravity GravityOnSlope(double grade, double bank,
                                                 double heading) noexcept {
  const double gx = -kGravity * std::sin(grade);
  const double gy = -kGravity * std::cos(grade) * std::sin(bank);
  const double c = std::cos(heading), s = std::sin(heading);
  return {c * gx + s * gy, -s * gx + c * gy, std::cos(grade) * std::cos(bank)};
}

}  // namespace fmpc::vehicle
