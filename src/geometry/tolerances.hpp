// Geometric tolerances shared by the builders and Path (private to geometry).
#pragma once

#include <cmath>
#include <numbers>

#include "fmpc/geometry/path.hpp"

namespace fmpc::geometry::internal {

/// Consecutive input points (waypoints, track rows) closer than this are
/// "repeated" [m].
inline constexpr double kCoincidentDistance = 1e-6;

/// A closed node table's last node must be its first one a lap later, to
/// within these tolerances [m], [rad].
inline constexpr double kClosureDistance = 1e-6;
inline constexpr double kClosureHeading = 1e-6;

/// How well `last` closes a loop that starts at `first`.
struct Closure {
  double gap;       ///< distance between the two positions [m]
  int winding;      ///< turns of the loop, round((ψ_last − ψ_first) / 2π)
  double mismatch;  ///< heading mismatch ψ_last − ψ_first − 2π·winding [rad]

  [[nodiscard]] bool position_closes() const { return gap <= kClosureDistance; }
  [[nodiscard]] bool heading_closes() const { return std::abs(mismatch) <= kClosureHeading; }
};

inline Closure MeasureClosure(const PathSample& first, const PathSample& last) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const int winding = static_cast<int>(std::lround((last.psi - first.psi) / kTwoPi));
  return {std::hypot(last.x - first.x, last.y - first.y), winding,
          last.psi - first.psi - kTwoPi * winding};
}

}  // namespace fmpc::geometry::internal
