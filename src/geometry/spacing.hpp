// Node spacing of the tables (private to geometry).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "fmpc/common/error.hpp"

namespace fmpc::geometry::internal {

/// Accepted node spacings of the path table [m].
inline constexpr double kMinSpacing = 0.001;
inline constexpr double kMaxSpacing = 10.0;

/// Throws InputError (key sample_spacing) unless spacing ∈ [kMinSpacing, kMaxSpacing].
inline void CheckSpacing(double spacing) {
  if (!(spacing >= kMinSpacing && spacing <= kMaxSpacing)) {
    ThrowInputError({"", 0, "sample_spacing"}, "a node spacing in [0.001, 10] m",
                    NumberText(spacing));
  }
}

/// Number of equal intervals of at most `spacing` covering `length` (>= 1).
inline std::size_t IntervalCount(double length, double spacing) {
  return static_cast<std::size_t>(std::max(1.0, std::ceil(length / spacing - 1e-9)));
}

}  // namespace fmpc::geometry::internal
