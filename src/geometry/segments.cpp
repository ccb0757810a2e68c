// Segment paths: lines, arcs and clothoids (docs/geometry.md §2.1).
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "quadrature.hpp"
#include "spacing.hpp"
#include "tolerances.hpp"

namespace fmpc::geometry {
namespace {

/// sin(u)/u, accurate near 0.
double Sinc(double u) { return std::abs(u) < 1e-4 ? 1.0 - u * u / 6.0 : std::sin(u) / u; }

std::string SegmentKey(std::size_t i, const char* field) {
  return "segments[" + std::to_string(i) + "]." + field;
}

}  // namespace

Segment ArcByAngle(double curvature, double angle) {
  if (!(curvature != 0.0) || !std::isfinite(curvature)) {
    ThrowInputError({"", 0, "curvature"}, "a finite non-zero arc curvature", NumberText(curvature));
  }
  if (!std::isfinite(angle) || angle == 0.0) {
    ThrowInputError({"", 0, "angle"}, "a finite non-zero turning angle", NumberText(angle));
  }
  return Arc(curvature, std::abs(angle / curvature));
}

Path BuildSegmentPath(const Pose2& start, std::span<const Segment> segments, bool closed,
                      double spacing) {
  internal::CheckSpacing(spacing);
  if (!std::isfinite(start.x) || !std::isfinite(start.y) || !std::isfinite(start.psi)) {
    ThrowInputError({"", 0, "start"}, "a finite start pose", "a NaN or inf");
  }
  if (segments.empty()) ThrowInputError({"", 0, "segments"}, "at least one segment", "none");
  double total = 0.0;  // [m] length of segments 0..i
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& g = segments[i];
    if (!(g.length > 0.0) || !std::isfinite(g.length)) {
      ThrowInputError({"", 0, SegmentKey(i, "length")}, "a finite length > 0",
                      NumberText(g.length));
    }
    total += g.length;
    internal::CheckNodeCount(total, spacing, SegmentKey(i, "length"));
    if (!std::isfinite(g.kappa_start)) {
      ThrowInputError({"", 0, SegmentKey(i, "kappa_start")}, "a finite curvature",
                      NumberText(g.kappa_start));
    }
    if (!std::isfinite(g.kappa_end)) {
      ThrowInputError({"", 0, SegmentKey(i, "kappa_end")}, "a finite curvature",
                      NumberText(g.kappa_end));
    }
  }

  std::vector<PathSample> nodes;
  Pose2 pose = start;
  double s_start = 0.0;
  for (const Segment& g : segments) {
    const std::size_t n = internal::IntervalCount(g.length, spacing);
    const double k0 = g.kappa_start;
    const double c = (g.kappa_end - g.kappa_start) / g.length;  // κ' [1/m²]
    const auto heading = [&](double sigma) { return pose.psi + sigma * (k0 + 0.5 * c * sigma); };
    double x = pose.x, y = pose.y, sigma_prev = 0.0;
    for (std::size_t k = 0; k <= n; ++k) {
      const double sigma = k == n ? g.length : g.length * static_cast<double>(k) / n;
      if (c == 0.0) {  // line or arc: chord of length σ·sinc(κσ/2) at the mean heading
        const double chord = sigma * Sinc(0.5 * k0 * sigma);
        const double mean = pose.psi + 0.5 * k0 * sigma;
        x = pose.x + chord * std::cos(mean);
        y = pose.y + chord * std::sin(mean);
      } else if (k > 0) {  // clothoid: Gauss–Legendre on each node interval
        x += internal::IntegrateGl8([&](double t) { return std::cos(heading(t)); }, sigma_prev,
                                    sigma);
        y += internal::IntegrateGl8([&](double t) { return std::sin(heading(t)); }, sigma_prev,
                                    sigma);
      }
      nodes.push_back({s_start + sigma, x, y, heading(sigma), k0 + c * sigma, c, 0.0});
      sigma_prev = sigma;
    }
    pose = {x, y, heading(g.length)};
    s_start += g.length;
    nodes.back().s = s_start;
  }

  if (closed) {
    const PathSample& first = nodes.front();
    PathSample& last = nodes.back();
    const internal::Closure closure = internal::MeasureClosure(first, last);
    if (!closure.position_closes()) {
      ThrowInputError({"", 0, "closed"}, "segments ending at the start (closed path)",
                      "an end " + NumberText(closure.gap) + " m from the start");
    }
    if (!closure.heading_closes()) {
      ThrowInputError(
          {"", 0, "closed"}, "segments ending with the start heading (mod 360 deg, closed path)",
          "a mismatch of " + NumberText(closure.mismatch * 180.0 / std::numbers::pi) + " deg");
    }
    last.x = first.x;  // remove the rounding gap so the seam is exact
    last.y = first.y;
    last.psi = first.psi + 2.0 * std::numbers::pi * closure.winding;
  }
  return Path(std::move(nodes), closed);
}

}  // namespace fmpc::geometry
