#include "fmpc/geometry/interval_index.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "fmpc/common/demand.hpp"

namespace fmpc::geometry::internal {

IntervalIndex::IntervalIndex(std::vector<double> knots) : knots_(std::move(knots)) {
  FMPC_DEMAND(knots_.size() >= 2);
  FMPC_DEMAND(std::is_sorted(knots_.begin(), knots_.end()));
  FMPC_DEMAND(knots_.front() < knots_.back());
  const std::size_t n = knots_.size();
  const std::size_t buckets = n - 1;
  const double width = (knots_.back() - knots_.front()) / static_cast<double>(buckets);
  inv_width_ = 1.0 / width;
  bucket_.resize(buckets);
  std::size_t i = 0;
  for (std::size_t b = 0; b < buckets; ++b) {
    const double start = knots_.front() + static_cast<double>(b) * width;
    while (i + 2 < n && knots_[i + 1] <= start) ++i;
    bucket_[b] = static_cast<std::uint32_t>(i);
  }
}

std::size_t IntervalIndex::Find(double s) const noexcept {
  const std::size_t n = knots_.size();
  const double offset = (s - knots_.front()) * inv_width_;
  std::size_t b = 0;
  if (offset > 0.0) {
    b = offset >= static_cast<double>(bucket_.size()) ? bucket_.size() - 1
                                                      : static_cast<std::size_t>(offset);
  }
  std::size_t i = bucket_[b];
  while (i > 0 && knots_[i] > s) --i;  // rounding of the bucket start
  while (i + 2 < n && knots_[i + 1] <= s) ++i;
  return i;
}

}  // namespace fmpc::geometry::internal
