// Waypoint paths: quintic smoothing spline, resampled by arc length
// (docs/geometry.md §2.2).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "smoothing_spline.hpp"
#include "spacing.hpp"
#include "tolerances.hpp"

namespace fmpc::geometry {
namespace {

/// The smoothing length is at least this fraction of the mean chord, which
/// keeps the spline system well conditioned (an almost interpolating spline).
constexpr double kMinSmoothingPerChord = 0.1;

std::string Indexed(const char* name, std::size_t i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

std::string PointText(double x, double y) {
  return "(" + NumberText(x) + ", " + NumberText(y) + ")";
}

}  // namespace

Path BuildWaypointPath(std::span<const double> x, std::span<const double> y, bool closed,
                       double smoothing, double spacing) {
  internal::CheckSpacing(spacing);
  if (y.size() != x.size()) {
    ThrowInputError({"", 0, "y"}, std::to_string(x.size()) + " values (as many as x)",
                    std::to_string(y.size()));
  }
  const std::size_t n = x.size();
  if (n > kMaxWaypoints) {
    ThrowInputError({"", 0, "x"}, "at most " + std::to_string(kMaxWaypoints) + " waypoints",
                    std::to_string(n));
  }
  const std::size_t min_points = closed ? 3 : 2;
  if (n < min_points) {
    ThrowInputError({"", 0, "x"},
                    "at least " + std::to_string(min_points) + " waypoints" +
                        (closed ? " for a closed path" : ""),
                    std::to_string(n));
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]))
      ThrowInputError({"", 0, Indexed("x", i)}, "a finite number", NumberText(x[i]));
    if (!std::isfinite(y[i]))
      ThrowInputError({"", 0, Indexed("y", i)}, "a finite number", NumberText(y[i]));
  }
  for (std::size_t i = 1; i <= n; ++i) {
    if (i == n && !closed) break;
    const std::size_t j = i % n;
    if (std::hypot(x[j] - x[i - 1], y[j] - y[i - 1]) < internal::kCoincidentDistance) {
      ThrowInputError({"", 0, Indexed("waypoints", j)},
                      i == n ? "a last waypoint distinct from the first (closed path)"
                             : "a waypoint distinct from the previous one",
                      "a repeated point " + PointText(x[j], y[j]));
    }
  }
  if (!(smoothing >= 0.0) || !std::isfinite(smoothing)) {
    ThrowInputError({"", 0, "smoothing"}, "a finite smoothing length >= 0 m",
                    NumberText(smoothing));
  }
  if (n == 2) {  // open, two points: the straight line between them
    const double dx = x[1] - x[0], dy = y[1] - y[0];
    const Segment line = Line(std::hypot(dx, dy));
    return BuildSegmentPath({x[0], y[0], std::atan2(dy, dx)}, {&line, 1}, false, spacing);
  }
  double chords = 0.0;
  for (std::size_t i = 1; i <= n; ++i) {
    if (i == n && !closed) break;
    chords += std::hypot(x[i % n] - x[i - 1], y[i % n] - y[i - 1]);
  }
  // The smoothed line is about as long as its polygon: a table too large is
  // refused before the curve is fitted and resampled.
  internal::CheckNodeCount(chords, spacing, "sample_spacing");
  const double mean_chord = chords / static_cast<double>(closed ? n : n - 1);
  const double ell = std::max(smoothing, kMinSmoothingPerChord * mean_chord);
  const double lambda = std::pow(ell, 6) / mean_chord;
  const internal::QuinticCurve curve = internal::QuinticCurve::FitSmoothing(x, y, closed, lambda);
  return Path(internal::ResampleByArcLength(curve, spacing), closed);
}

}  // namespace fmpc::geometry
