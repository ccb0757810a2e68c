#include "fmpc/control/force_limits.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fmpc/common/demand.hpp"

namespace fmpc::control {

double VehicleCapability::Resistance(double vx) const noexcept {
  const double z = vx / rolling_speed;
  return drag * vx * std::abs(vx) + rolling_force * z / std::sqrt(1.0 + z * z);
}

double VehicleCapability::DriveForce(double v) const noexcept {
  const double speed = std::abs(v);
  return speed > 0.0 ? std::min(drive_force_max, drive_power_max / speed) : drive_force_max;
}

VehicleCapability CapabilityOf(const vehicle::VehicleParams& p) {
  VehicleCapability c;
  const double g = vehicle::kGravity;
  const double wheelbase = p.lf + p.lr;
  c.drive_force_max = 0.0;
  c.drive_power_max = 0.0;
  c.brake_force_max = 0.0;
  for (const vehicle::TorqueActuatorParams* axle : {&p.torque_front, &p.torque_rear}) {
    if (axle->driven) {
      c.drive_force_max += 2.0 * axle->drive_torque_max / p.wheel_radius;
      c.drive_power_max += 2.0 * axle->drive_power_max;
    }
    c.brake_force_max += 2.0 * axle->brake_torque_max / p.wheel_radius;
  }
  // Static loads per wheel and the lever arms from the CG to the contacts.
  const double fz_front = p.mass * g * p.lr / (2.0 * wheelbase);
  const double fz_rear = p.mass * g * p.lf / (2.0 * wheelbase);
  c.yaw_moment_per_mu = 2.0 * fz_front * std::hypot(p.lf, 0.5 * p.track_front) +
                        2.0 * fz_rear * std::hypot(p.lr, 0.5 * p.track_rear);
  c.half_width = 0.5 * std::max(p.track_front, p.track_rear);
  c.drag = 0.5 * p.air_density * p.drag_area;
  c.rolling_force = p.rolling_resistance * p.mass * g;
  c.rolling_speed = p.slip.rolling_speed;
  return c;
}

Eigen::Matrix<double, Eigen::Dynamic, 2> PolygonNormals(int sides) {
  FMPC_DEMAND(sides >= 4 && sides % 2 == 0);
  Eigen::Matrix<double, Eigen::Dynamic, 2> a(sides / 2, 2);
  for (int p = 0; p < sides / 2; ++p) {
    const double phi = (2.0 * p + 1.0) * std::numbers::pi / sides;
    a(p, 0) = std::cos(phi);
    a(p, 1) = std::sin(phi);
  }
  return a;
}

}  // namespace fmpc::control
