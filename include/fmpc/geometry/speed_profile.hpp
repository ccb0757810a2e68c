// Reference speed v_r(s) along a path with its first two derivatives in s,
// stored as a table of nodes (s, v, v', v'') and queried by quintic Hermite
// interpolation, so dv = d v/ds and ddv = d dv/ds hold exactly for the
// interpolant and v is C² wherever the node data are consistent.
// The kinds (constant, ramp, ramp in time, sine, table, curvature-limited)
// are built by BuildSpeedProfile (options.hpp); docs/geometry.md §5.
#pragma once

#include <span>
#include <vector>

#include "fmpc/geometry/interval_index.hpp"

namespace fmpc::geometry {

/// The reference speed at one station.
struct SpeedSample {
  double v = 0.0;    ///< v_r [m/s]
  double dv = 0.0;   ///< v_r' = dv_r/ds [1/s]
  double ddv = 0.0;  ///< v_r'' = d²v_r/ds² [1/(m s)]
};

/// One node of the table.
struct SpeedNode {
  double s = 0.0;    ///< station [m]
  double v = 0.0;    ///< [m/s], >= 0
  double dv = 0.0;   ///< [1/s]
  double ddv = 0.0;  ///< [1/(m s)]
};

class SpeedProfile {
 public:
  /// nodes: >= 2, s strictly increasing, finite, v >= 0. period > 0: periodic
  /// (nodes span exactly [0, period], the last node equal to the first);
  /// period == 0: v held constant (dv = ddv = 0) before the first and after
  /// the last node. Throws InputError naming the node.
  SpeedProfile(std::vector<SpeedNode> nodes, double period);

  /// v_r at station s [m] (periodic profiles wrap s). noexcept, no allocation;
  /// non-finite s is treated as 0.
  [[nodiscard]] SpeedSample Sample(double s) const noexcept;

  [[nodiscard]] bool periodic() const noexcept { return period_ > 0.0; }
  [[nodiscard]] double period() const noexcept { return period_; }  ///< [m]; 0: open
  [[nodiscard]] std::span<const SpeedNode> nodes() const noexcept { return nodes_; }

 private:
  std::vector<SpeedNode> nodes_;
  double period_ = 0.0;
  internal::IntervalIndex index_;
};

}  // namespace fmpc::geometry
