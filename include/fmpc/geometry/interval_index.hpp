// Implementation detail of the geometry tables (Path, SpeedProfile, Corridor):
// O(1) lookup of the interval of a sorted knot array that holds a station s.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace fmpc::geometry::internal {

/// Knots s_0 <= s_1 <= ... <= s_{n-1} (n >= 2, s_0 < s_{n-1}); repeated knots
/// are allowed (a zero-length interval keeps a jump of the tabulated values).
/// Find(s) returns i in [0, n-2] with s_i <= s < s_{i+1} and s_i < s_{i+1}
/// (right-continuous at a repeated knot), s clamped to [s_0, s_{n-1}].
/// Uniform buckets of the mean interval length make the lookup O(1) when the
/// spacing is about uniform; no allocation after construction.
class IntervalIndex {
 public:
  IntervalIndex() = default;
  /// Precondition (FMPC_DEMAND): knots sorted, at least two, first < last.
  explicit IntervalIndex(std::vector<double> knots);

  [[nodiscard]] std::size_t Find(double s) const noexcept;
  [[nodiscard]] const std::vector<double>& knots() const noexcept { return knots_; }

 private:
  std::vector<double> knots_;
  std::vector<std::uint32_t> bucket_;  ///< last knot index <= bucket start
  double inv_width_ = 0.0;             ///< 1 / bucket width [1/m]
};

}  // namespace fmpc::geometry::internal
