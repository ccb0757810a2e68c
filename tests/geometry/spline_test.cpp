// Waypoint smoothing spline: circles recover their curvature, the smoothing
// length has the documented frequency response, derivatives agree with
// finite differences everywhere (closed paths: across the seam too).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fmpc/geometry/builders.hpp"
#include "geometry_test_util.hpp"

namespace fmpc::geometry {
namespace {

using testing::ErrorOf;
using testing::ExpectSelfConsistent;
using ::testing::HasSubstr;
using testing::kPi;

struct Points {
  std::vector<double> x, y;
};

/// n points on a circle of `radius` around (cx, cy), counter-clockwise from
/// angle a0 through `sweep` (closed: the last point one step before the first).
Points Circle(double radius, int n, double sweep, bool closed, double cx = 0, double cy = 0,
              double a0 = 0) {
  Points p;
  const double step = sweep / (closed ? n : n - 1);
  for (int i = 0; i < n; ++i) {
    p.x.push_back(cx + radius * std::cos(a0 + i * step));
    p.y.push_back(cy + radius * std::sin(a0 + i * step));
  }
  return p;
}

TEST(WaypointSpline, ClosedCircleRecoversCurvatureEverywhere) {
  const double radius = 30.0;
  const Points c = Circle(radius, 60, 2 * kPi, true, 5.0, -3.0, 0.4);
  for (const double smoothing : {0.0, 2.0}) {
    const Path path = BuildWaypointPath(c.x, c.y, true, smoothing);
    EXPECT_TRUE(path.closed());
    EXPECT_EQ(path.winding(), 1);
    // Smoothing shrinks a circle by 1/(1 + (ℓ/R)⁶) (here < 1e-8): length ≈ 2πR.
    EXPECT_NEAR(path.length(), 2 * kPi * radius, 1e-4 * radius);
    double worst_kappa = 0.0, worst_radius = 0.0;
    for (double s = 0.0; s < path.length(); s += 0.37) {
      const PathSample p = path.Sample(s);
      worst_kappa = std::max(worst_kappa, std::abs(p.kappa * radius - 1.0));
      worst_radius = std::max(worst_radius, std::abs(std::hypot(p.x - 5.0, p.y + 3.0) - radius));
      EXPECT_NEAR(p.dkappa, 0.0, 1e-5 / radius);
    }
    EXPECT_LT(worst_kappa, 1e-4) << "smoothing " << smoothing;  // 0.01 % of 1/R
    EXPECT_LT(worst_radius, 1e-3) << "smoothing " << smoothing;
    // Across the seam and around the whole loop.
    ExpectSelfConsistent(path, -2.0, path.length() + 2.0, 0.113);
  }
}

TEST(WaypointSpline, OpenArcRecoversCurvatureAwayFromTheEnds) {
  const double radius = 50.0;
  const Points c = Circle(radius, 40, 0.5 * kPi, false, 0, 0, -0.2);  // ~2 m spacing
  for (const double smoothing : {0.0, 1.0}) {
    const Path path = BuildWaypointPath(c.x, c.y, false, smoothing);
    EXPECT_FALSE(path.closed());
    EXPECT_NEAR(path.length(), 0.5 * kPi * radius, 1e-3 * radius);
    for (double s = 0.15 * path.length(); s < 0.85 * path.length(); s += 0.5) {
      EXPECT_NEAR(path.Sample(s).kappa * radius, 1.0, 0.01) << "s = " << s;  // 1 %
    }
    // Open ends: κ jumps to 0 on the straight extension, so stay 1 cm inside.
    ExpectSelfConsistent(path, 0.01, path.length() - 0.01, 0.093);
  }
}

TEST(WaypointSpline, SmoothingLengthHasTheDocumentedFrequencyResponse) {
  // y = A sin(2π x / Λ) sampled every metre: a wiggle is scaled by
  // 1 / (1 + r⁶), r = 2πℓ/Λ (docs/geometry.md §2.2; derived for the
  // continuous functional, so a few % off for sampled data).
  const double amplitude = 0.5, wavelength = 80.0;
  Points p;
  for (int i = 0; i <= 800; ++i) {
    p.x.push_back(i);
    p.y.push_back(amplitude * std::sin(2 * kPi * i / wavelength));
  }
  for (const double r : {0.5, 1.0, 1.5}) {
    const Path path = BuildWaypointPath(p.x, p.y, false, r * wavelength / (2 * kPi));
    double peak = 0.0;
    for (double s = 300.0; s < 500.0; s += 0.25) peak = std::max(peak, std::abs(path.Sample(s).y));
    const double gain = 1.0 / (1.0 + std::pow(r, 6));
    EXPECT_NEAR(peak / amplitude, gain, 0.03 * gain) << "r = " << r;
  }
}

TEST(WaypointSpline, SmoothingRemovesPointNoise) {
  // Points of a circle (R = 150 m) with ±0.1 m noise every 5 m, as in the
  // track data: smoothing over ℓ = 6 m cuts the curvature noise > 10× versus
  // the almost interpolating spline and keeps the mean curvature.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> noise(-0.1, 0.1);
  const double radius = 150.0;
  Points c = Circle(radius, 188, 2 * kPi, true);
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    c.x[i] += noise(rng);
    c.y[i] += noise(rng);
  }
  double rms[2] = {0.0, 0.0};
  for (int k = 0; k < 2; ++k) {
    const Path path = BuildWaypointPath(c.x, c.y, true, k == 0 ? 0.0 : 6.0);
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (double s = 0.0; s < path.length(); s += 0.5, ++n) {
      const double d = path.Sample(s).kappa * radius - 1.0;
      sum += d;
      sum2 += d * d;
    }
    rms[k] = std::sqrt(sum2 / n);
    // Mean curvature 2π/L: the noise lengthens the loop by up to ~0.2 %.
    EXPECT_NEAR(sum / n, 0.0, 3e-3) << "smoothing " << k;
    if (k == 1) ExpectSelfConsistent(path, -3.0, path.length() + 3.0, 0.71);
  }
  EXPECT_LT(rms[1], 0.1 * rms[0]) << "rms of kappa R - 1: " << rms[0] << " -> " << rms[1];
}

TEST(WaypointSpline, SCurveIsSelfConsistentAndPassesNearThePoints) {
  Points p;
  for (int i = 0; i <= 60; ++i) {
    p.x.push_back(3.0 * i);
    p.y.push_back(8.0 * std::sin(i / 6.0) + 0.02 * i * i);
  }
  const Path path = BuildWaypointPath(p.x, p.y, false, 0.0);
  double s = 0.0;
  for (std::size_t i = 0; i < p.x.size(); ++i) {  // near-interpolation: within 5 mm
    const Projection q = path.Project(p.x[i], p.y[i], s, 10.0);
    EXPECT_LT(std::abs(q.e), 5e-3) << "point " << i;
    s = q.s;
  }
  ExpectSelfConsistent(path, 0.01, path.length() - 0.01, 0.173);
}

TEST(WaypointSpline, TwoPointsGiveALine) {
  const std::vector<double> x{1.0, 4.0}, y{1.0, 5.0};
  const Path path = BuildWaypointPath(x, y, false, 3.0);
  EXPECT_DOUBLE_EQ(path.length(), 5.0);
  EXPECT_NEAR(path.Sample(2.5).x, 2.5, 1e-12);
  EXPECT_NEAR(path.Sample(2.5).y, 3.0, 1e-12);
  EXPECT_EQ(path.Sample(2.5).kappa, 0.0);
}

TEST(WaypointSpline, RejectsBadInput) {
  const std::vector<double> one{1.0}, two{0.0, 1.0}, three{0.0, 1.0, 2.0};
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(one, one, false, 0.0); }),
              HasSubstr("x: expected at least 2 waypoints, got 1"));
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(two, two, true, 0.0); }),
              HasSubstr("x: expected at least 3 waypoints for a closed path, got 2"));
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(two, three, false, 0.0); }),
              HasSubstr("y: expected 2 values (as many as x), got 3"));
  const std::vector<double> nan_x{0.0, std::nan(""), 2.0};
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(nan_x, three, false, 0.0); }),
              HasSubstr("x[1]: expected a finite number, got nan"));
  const std::vector<double> inf_y{0.0, 1.0, INFINITY};
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(three, inf_y, false, 0.0); }),
              HasSubstr("y[2]: expected a finite number, got inf"));
  const std::vector<double> rx{0.0, 1.0, 1.0, 2.0}, ry{0.0, 0.0, 0.0, 1.0};
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(rx, ry, false, 0.0); }),
              HasSubstr("waypoints[2]: expected a waypoint distinct from the previous one"));
  const std::vector<double> cx{0.0, 1.0, 1.0, 0.0}, cy{0.0, 0.0, 1.0, 0.0};
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(cx, cy, true, 0.0); }),
              HasSubstr("waypoints[0]: expected a last waypoint distinct from the first"));
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(three, two, false, 0.0); }),
              HasSubstr("y: expected 3 values"));
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(three, three, false, -1.0); }),
              HasSubstr("smoothing"));
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(three, three, false, 0.0, 20.0); }),
              HasSubstr("sample_spacing"));
}

}  // namespace
}  // namespace fmpc::geometry
