// What an MPC knows of its vehicle beyond the tracking model, and the force
// limits built from it (docs/theory.md §10.2, DESIGN.md §12):
//
//   F_x, F_y inside a regular N-gon inscribed in the friction circle
//     (F_x/μmg)² + (F_y/μmg)² ≤ 1 (its vertices on the circle, one at F_x = μmg);
//   |M_z| ≤ μ Σ_i F_z,i r_i, every tyre's friction force at its static load
//     F_z,i perpendicular to its lever arm r_i from the CG (the most yaw
//     moment the tyres can give);
//   −Σ T_brake/R_e ≤ F_x ≤ Σ min(T_drive/R_e, P_drive/|V|) over the driven
//     axles (the motors' and brakes' totals).
//
// The limits apply to the tyre forces: the MPC's net force plus the
// feedforward of drag and rolling resistance, F_res(v_x) = c_d v_x|v_x| +
// F_roll s(v_x/v_roll), s(z) = z/√(1+z²), the twin-track plant's own law.
#pragma once

#include <Eigen/Core>
#include <limits>

#include "fmpc/vehicle/params.hpp"

namespace fmpc::control {

struct VehicleCapability {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double drive_force_max = kInf;    ///< Σ T_drive,max / R_e over driven wheels [N]
  double drive_power_max = kInf;    ///< Σ P_drive,max over driven wheels [W]
  double brake_force_max = kInf;    ///< Σ T_brake,max / R_e [N]
  double yaw_moment_per_mu = kInf;  ///< Σ F_z,i r_i: the |M_z| limit is μ times this [N m]
  double half_width = 0.0;          ///< half the vehicle width, for the corridor [m]
  double drag = 0.0;                ///< ½ ρ C_d A [kg/m]
  double rolling_force = 0.0;       ///< f_r m g [N]
  double rolling_speed = 0.1;       ///< speed scale of the rolling-resistance sign [m/s]

  /// F_res(v_x) [N], the resistance the feedforward adds to F_x.
  [[nodiscard]] double Resistance(double vx) const noexcept;
  /// The largest drive force at speed |v| [m/s] [N].
  [[nodiscard]] double DriveForce(double v) const noexcept;
};

/// The capability of `vehicle` (static loads, the actuators' totals, its
/// resistances; half width = the larger track / 2).
[[nodiscard]] VehicleCapability CapabilityOf(const vehicle::VehicleParams& vehicle);

/// The unit normals a_p = [cos φ_p, sin φ_p], φ_p = (2p + 1) π / N, of the
/// N/2 side pairs of the friction N-gon (row p of the result), and the
/// distance of each side from the origin as a fraction of the radius:
/// |a_p · [F_x, F_y]| ≤ cos(π/N) μ m g.
[[nodiscard]] Eigen::Matrix<double, Eigen::Dynamic, 2> PolygonNormals(int sides);

}  // namespace fmpc::control
