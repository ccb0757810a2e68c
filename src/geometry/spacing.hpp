// Node spacing of the tables (private to geometry).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/common/options.hpp"
#include "fmpc/geometry/builders.hpp"

namespace fmpc::geometry::internal {

/// Throws InputError (key sample_spacing) unless spacing is inside kSpacingSpec.
inline void CheckSpacing(double spacing) { CheckNumber("sample_spacing", spacing, kSpacingSpec); }

/// Throws InputError (key `key`) when a table of `length` at `spacing` would
/// have more than kMaxPathNodes nodes; checked before anything is allocated.
/// `table` names it in the message ("a path", "a speed table").
inline void CheckNodeCount(double length, double spacing, const std::string& key,
                           const std::string& table = "a path") {
  if (!(length / spacing <= kMaxPathNodes)) {
    ThrowInputError(
        {"", 0, key},
        table + " of at most " + NumberText(kMaxPathNodes) + " nodes (length / sample_spacing)",
        NumberText(std::ceil(length / spacing)) + " nodes (" + NumberText(length) + " m at " +
            NumberText(spacing) + " m)");
  }
}

/// Number of equal intervals of at most `spacing` covering `length` (>= 1).
inline std::size_t IntervalCount(double length, double spacing) {
  return static_cast<std::size_t>(std::max(1.0, std::ceil(length / spacing - 1e-9)));
}

}  // namespace fmpc::geometry::internal
