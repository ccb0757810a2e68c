// The reference a controller tracks: a path, a speed profile v_r(s) and the
// sideslip amendment ψ_pv(s) (DESIGN.md §3), and the location of a plant
// measurement on it (projection → tracking state x and flat state x_p).
#pragma once

#include <memory>

#include "fmpc/geometry/path.hpp"
#include "fmpc/geometry/speed_profile.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/sideslip.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::model {

/// A measurement located on the reference.
struct Location {
  geometry::Projection projection;  ///< s, e and the path sample at s
  ReferencePoint ref;               ///< the reference at s
  TrackingStates states;            ///< x and x_p of the measurement
};

class Reference {
 public:
  /// Shares the path and profile (several controllers and the simulator use
  /// one reference). Throws InputError if params are invalid.
  Reference(std::shared_ptr<const geometry::Path> path,
            std::shared_ptr<const geometry::SpeedProfile> speed, const ModelParams& params);

  /// Path sample + speed sample + ψ_pv at station s [m]. noexcept, no allocation.
  [[nodiscard]] ReferencePoint At(double s) const noexcept;

  /// Locates a measurement by a local projection around s_guess within
  /// `window` [m] (the path's projection window when window <= 0).
  [[nodiscard]] Location Locate(const BodyMeasurement& m, double s_guess,
                                double window = 0.0) const noexcept;
  /// Locates by a global search (the first call of a run).
  [[nodiscard]] Location LocateGlobal(const BodyMeasurement& m) const noexcept;

  [[nodiscard]] const geometry::Path& path() const noexcept { return *path_; }
  [[nodiscard]] const geometry::SpeedProfile& speed() const noexcept { return *speed_; }
  [[nodiscard]] const ModelParams& params() const noexcept { return params_; }
  [[nodiscard]] double projection_window() const noexcept { return window_; }
  void set_projection_window(double window) noexcept { window_ = window; }

 private:
  [[nodiscard]] Location FromProjection(const BodyMeasurement& m,
                                        const geometry::Projection& p) const noexcept;

  std::shared_ptr<const geometry::Path> path_;
  std::shared_ptr<const geometry::SpeedProfile> speed_;
  ModelParams params_;
  double window_ = 5.0;
};

}  // namespace fmpc::model
