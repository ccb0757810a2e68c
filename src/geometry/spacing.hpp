// Node spacing of the tables (private to geometry).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "fmpc/common/options.hpp"
#include "fmpc/geometry/builders.hpp"

namespace fmpc::geometry::internal {

/// Throws InputError (key sample_spacing) unless spacing is inside kSpacingSpec.
inline void CheckSpacing(double spacing) { CheckNumber("sample_spacing", spacing, kSpacingSpec); }

/// Number of equal intervals of at most `spacing` covering `length` (>= 1).
inline std::size_t IntervalCount(double length, double spacing) {
  return static_cast<std::size_t>(std::max(1.0, std::ceil(length / spacing - 1e-9)));
}

}  // namespace fmpc::geometry::internal
