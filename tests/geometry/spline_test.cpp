// Waypoint smoothing spline: circles recover their curvature, the smoothing
// length has the documented frequency response, derivatives agree with
// finite differences everywhere (closed paths: across the seam too).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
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

/// Ellipse x = a cos t, y = b sin t: curvature and its arc-length
/// derivatives in closed form (g = a² sin²t + b² cos²t, ds/dt = √g):
///   κ = ab g^{−3/2},  κ' = κ_t / √g,  κ'' = (κ_tt √g − κ_t (√g)_t) / g^{3/2}.
struct EllipseTruth {
  double psi, kappa, dkappa, ddkappa;
};
EllipseTruth Ellipse(double a, double b, double t) {
  const double g = a * a * std::sin(t) * std::sin(t) + b * b * std::cos(t) * std::cos(t);
  const double g_t = (a * a - b * b) * std::sin(2 * t);
  const double g_tt = 2 * (a * a - b * b) * std::cos(2 * t);
  const double w = std::sqrt(g), w_t = g_t / (2 * w);
  const double k_t = -1.5 * a * b * std::pow(g, -2.5) * g_t;
  const double k_tt =
      -1.5 * a * b * (std::pow(g, -2.5) * g_tt - 2.5 * std::pow(g, -3.5) * g_t * g_t);
  return {std::atan2(b * std::cos(t), -a * std::sin(t)), a * b * std::pow(g, -1.5), k_t / w,
          (k_tt * w - k_t * w_t) / (w * w * w)};
}

/// Arc length of the ellipse from t = 0 to t (|t| <= 2π): a table every
/// 2π/4096 plus the rest, each piece by composite Simpson with 8 panels
/// (error < 1e-12 m here).
class EllipseArc {
 public:
  EllipseArc(double a, double b) : a_(a), b_(b), table_(kPieces + 1, 0.0) {
    for (int j = 0; j < kPieces; ++j) table_[j + 1] = table_[j] + Simpson(j * kStep, kStep);
  }
  double operator()(double t) const {
    if (t < 0.0) return -(*this)(-t);
    const int j = std::min(static_cast<int>(t / kStep), kPieces);
    return table_[j] + Simpson(j * kStep, t - j * kStep);
  }

 private:
  static constexpr int kPieces = 4096;
  static constexpr double kStep = 2 * kPi / kPieces;
  double Simpson(double t0, double length) const {
    constexpr int kPanels = 8;
    const double h = length / kPanels;
    double sum = 0.0;
    for (int i = 0; i <= kPanels; ++i) {
      const double u = t0 + i * h;
      const double w = (i == 0 || i == kPanels) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
      sum += w * std::hypot(a_ * std::sin(u), b_ * std::cos(u));
    }
    return sum * h / 3.0;
  }
  double a_, b_;
  std::vector<double> table_;
};

TEST(WaypointSpline, EllipseMatchesTheClosedFormCurvatureAndItsDerivatives) {
  // 800 points of a 60 m × 20 m ellipse (chords 0.2–0.6 m), closed, with the
  // smallest smoothing (ℓ = 0.1 Δ̄): κ from 1/180 to 0.15 1/m, |κ'| ≤ 0.016,
  // |κ''| ≤ 0.009. Quintic-spline errors fall as Δ⁴, Δ³, Δ² for κ, κ', κ''
  // (measured 4.8e-9, 1.7e-7, 1.2e-5 here; 16×, 8×, 4× larger at 400 points).
  // A mutation dropping the b×c term of the κ'' formula gives a κ'' error of
  // 3.4e-3, i.e. 100× the tolerance.
  const double a = 60.0, b = 20.0;
  const int n = 800;
  Points p;
  for (int i = 0; i < n; ++i) {
    p.x.push_back(a * std::cos(2 * kPi * i / n));
    p.y.push_back(b * std::sin(2 * kPi * i / n));
  }
  const Path path = BuildWaypointPath(p.x, p.y, true, 0.0);
  const EllipseArc arc_length(a, b);
  EXPECT_EQ(path.winding(), 1);
  EXPECT_NEAR(path.length(), arc_length(2 * kPi), 1e-9);
  double worst[6] = {0, 0, 0, 0, 0, 0};
  for (double s = 0.0; s < path.length(); s += 0.0731) {
    const PathSample q = path.Sample(s);
    const double radial = std::hypot(q.x / a, q.y / b) - 1.0;  // ~ distance / b
    double t = std::atan2(q.y / b, q.x / a);                   // parameter of the point
    if (t < 0.0) t += 2 * kPi;
    if (s < 1.0 && t > kPi) t -= 2 * kPi;  // just before the first point
    const EllipseTruth e = Ellipse(a, b, t);
    const double err[6] = {std::abs(radial) * b,
                           std::abs(s - arc_length(t)),
                           std::abs(std::remainder(q.psi - e.psi, 2 * kPi)),
                           std::abs(q.kappa - e.kappa),
                           std::abs(q.dkappa - e.dkappa),
                           std::abs(q.ddkappa - e.ddkappa)};
    for (int k = 0; k < 6; ++k) worst[k] = std::max(worst[k], err[k]);
  }
  EXPECT_LT(worst[0], 1e-10) << "distance from the ellipse [m]";
  EXPECT_LT(worst[1], 1e-10) << "station vs ellipse arc length [m]";
  EXPECT_LT(worst[2], 1e-9) << "heading [rad]";
  EXPECT_LT(worst[3], 2e-8) << "kappa [1/m]";
  EXPECT_LT(worst[4], 6e-7) << "kappa' [1/m^2]";
  EXPECT_LT(worst[5], 4e-5) << "kappa'' [1/m^3]";
  std::printf(
      "[ ellipse  ] distance %.1e m, station %.1e m, psi %.1e rad, kappa %.1e, kappa' %.1e, "
      "kappa'' %.1e\n",
      worst[0], worst[1], worst[2], worst[3], worst[4], worst[5]);
}

TEST(WaypointSpline, ClothoidWaypointsRecoverTheLinearCurvature) {
  // Waypoints every 0.5 m on a clothoid (κ from −0.05 to 0.1 1/m over 120 m,
  // so κ' = 1.25e-3 1/m², κ'' = 0), open, smallest smoothing. Truth at each
  // station: the clothoid's κ at the projection of the spline point onto it.
  const Segment clothoid = Clothoid(120.0, -0.05, 0.1);
  const Path truth = BuildSegmentPath({10.0, -5.0, 0.3}, {&clothoid, 1});
  const double c = 0.15 / 120.0;
  Points p;
  for (int i = 0; i <= 240; ++i) {
    const PathSample q = truth.Sample(0.5 * i);
    p.x.push_back(q.x);
    p.y.push_back(q.y);
  }
  const Path path = BuildWaypointPath(p.x, p.y, false, 0.0);
  EXPECT_NEAR(path.length(), 120.0, 1e-6);  // natural ends: 1.6e-7 short
  double worst[4] = {0, 0, 0, 0};
  for (double s = 10.0; s < path.length() - 10.0; s += 0.0917) {  // 10 m away from the ends
    const PathSample q = path.Sample(s);
    const Projection on = truth.Project(q.x, q.y, s, 1.0);
    const double err[4] = {std::abs(on.e), std::abs(q.kappa - (-0.05 + c * on.s)),
                           std::abs(q.dkappa - c), std::abs(q.ddkappa)};
    for (int k = 0; k < 4; ++k) worst[k] = std::max(worst[k], err[k]);
  }
  EXPECT_LT(worst[0], 1e-10) << "distance from the clothoid [m]";
  // Measured 2.6e-10, 3.0e-9, 5.8e-8.
  EXPECT_LT(worst[1], 1e-9) << "kappa [1/m]";
  EXPECT_LT(worst[2], 1e-8) << "kappa' [1/m^2]";  // 1e-5 of κ'
  EXPECT_LT(worst[3], 2e-7) << "kappa'' [1/m^3]";
  std::printf("[ clothoid ] distance %.1e m, kappa %.1e, kappa' %.1e, kappa'' %.1e\n", worst[0],
              worst[1], worst[2], worst[3]);
}

TEST(WaypointSpline, NodeDerivativesMatchDifferencesOfTheNodeValues) {
  // Heavy smoothing (ℓ = 8 m on 40 points of the 60 m × 20 m ellipse) makes
  // the spline's speed |dP/dt| vary along the curve, so every term of the κ'
  // and κ'' formulas (§2.2) matters. Measured: 4.1e-9, 4.1e-8, 1.2e-6 (Spa:
  // 4.6e-9, 2.3e-8, 2.3e-6). Each of eight one-term mutations of those
  // formulas (a coefficient changed or a term dropped; tried by hand) fails
  // here with a κ' or κ'' error >= 1.9e-5; the closed-form tests above catch
  // only those that matter at |dP/dt| ≈ 1.
  Points p;
  for (int i = 0; i < 40; ++i) {
    p.x.push_back(60.0 * std::cos(2 * kPi * i / 40));
    p.y.push_back(20.0 * std::sin(2 * kPi * i / 40));
  }
  testing::ExpectNodesConsistent(BuildWaypointPath(p.x, p.y, true, 8.0));
  // The same on a shipped track (ℓ = 6 m, noisy OSM points).
  testing::ExpectNodesConsistent(testing::Track("Spa"));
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
  // A 1e7 m radius circle: refused before fitting (it would take minutes).
  std::vector<double> cx7, cy7;
  for (int i = 0; i < 8; ++i) {
    cx7.push_back(1e7 * std::cos(i * kPi / 4));
    cy7.push_back(1e7 * std::sin(i * kPi / 4));
  }
  EXPECT_THAT(ErrorOf([&] { (void)BuildWaypointPath(cx7, cy7, true, 0.0, 10.0); }),
              HasSubstr("sample_spacing: expected a path of at most 2e+06 nodes"));
}

}  // namespace
}  // namespace fmpc::geometry
