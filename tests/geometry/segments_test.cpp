// Segment paths against closed forms: lines and arcs exactly, clothoids
// against an independent composite-Simpson Fresnel quadrature.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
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

/// ∫_0^L (cos, sin)(ψ0 + κ0 σ + ½ c σ²) dσ by composite Simpson (2e5 panels,
/// error ~ L⁵ max|f''''| / (180 n⁴) < 1e-12 m for the cases below).
std::pair<double, double> SimpsonClothoid(double psi0, double k0, double c, double length) {
  constexpr int kPanels = 200000;
  const double h = length / kPanels;
  double sx = 0.0, sy = 0.0;
  for (int i = 0; i <= kPanels; ++i) {
    const double t = i * h;
    const double w = (i == 0 || i == kPanels) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    const double psi = psi0 + k0 * t + 0.5 * c * t * t;
    sx += w * std::cos(psi);
    sy += w * std::sin(psi);
  }
  return {sx * h / 3.0, sy * h / 3.0};
}

TEST(SegmentPath, LineIsExact) {
  const Pose2 start{3.0, -2.0, 0.7};
  const Segment line = Line(42.0);
  const Path path = BuildSegmentPath(start, {&line, 1});
  EXPECT_DOUBLE_EQ(path.length(), 42.0);
  EXPECT_FALSE(path.closed());
  EXPECT_EQ(path.Wrap(50.0), 50.0);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> station(-10.0, 52.0);  // includes the extensions
  for (int i = 0; i < 200; ++i) {
    const double s = station(rng);
    const PathSample p = path.Sample(s);
    EXPECT_NEAR(p.x, 3.0 + s * std::cos(0.7), 1e-12);
    EXPECT_NEAR(p.y, -2.0 + s * std::sin(0.7), 1e-12);
    EXPECT_NEAR(p.psi, 0.7, 1e-14);
    EXPECT_EQ(p.kappa, 0.0);
    EXPECT_EQ(p.dkappa, 0.0);
    EXPECT_EQ(p.ddkappa, 0.0);
    EXPECT_EQ(p.s, s);
  }
}

TEST(SegmentPath, ArcsAreExactCircles) {
  for (const double kappa : {1.0 / 25.0, -1.0 / 7.5, 1.0}) {
    const Pose2 start{1.0, 2.0, -0.3};
    const Segment arc = ArcByAngle(kappa, 1.5 * kPi);
    const double radius = 1.0 / kappa;
    EXPECT_NEAR(arc.length, 1.5 * kPi * std::abs(radius), 1e-12);
    const Path path = BuildSegmentPath(start, {&arc, 1});
    EXPECT_NEAR(path.length(), arc.length, 1e-12);
    // Centre: start + R·(−sin ψ0, cos ψ0) (to the left for κ > 0).
    const double cx = start.x - radius * std::sin(start.psi);
    const double cy = start.y + radius * std::cos(start.psi);
    for (int i = 0; i <= 500; ++i) {
      const double s = path.length() * i / 500.0;
      const PathSample p = path.Sample(s);
      const double psi = start.psi + kappa * s;
      EXPECT_NEAR(p.psi, psi, 1e-12);
      EXPECT_NEAR(p.x, cx + radius * std::sin(psi), 1e-9) << "s = " << s;
      EXPECT_NEAR(p.y, cy - radius * std::cos(psi), 1e-9) << "s = " << s;
      EXPECT_NEAR(p.kappa, kappa, 1e-9);
      EXPECT_NEAR(p.dkappa, 0.0, 1e-9);
      EXPECT_NEAR(p.ddkappa, 0.0, 1e-7);
    }
  }
}

TEST(SegmentPath, ClothoidMatchesIndependentQuadrature) {
  struct Case {
    double length, k0, k1;
  };
  for (const Case c : {Case{80.0, 0.0, 0.05}, Case{150.0, -0.02, 0.04}, Case{30.0, 0.2, -0.1}}) {
    const Pose2 start{-5.0, 10.0, 1.2};
    const Segment g = Clothoid(c.length, c.k0, c.k1);
    const Path path = BuildSegmentPath(start, {&g, 1});
    const double rate = (c.k1 - c.k0) / c.length;
    EXPECT_NEAR(path.length(), c.length, 1e-12);
    for (const double frac : {0.25, 0.5, 0.77, 1.0}) {
      const double s = frac * c.length;
      const auto [dx, dy] = SimpsonClothoid(start.psi, c.k0, rate, s);
      const PathSample p = path.Sample(s);
      EXPECT_NEAR(p.x, start.x + dx, 1e-9) << "s = " << s;
      EXPECT_NEAR(p.y, start.y + dy, 1e-9) << "s = " << s;
      EXPECT_NEAR(p.psi, start.psi + c.k0 * s + 0.5 * rate * s * s, 1e-12);
      EXPECT_NEAR(p.kappa, c.k0 + rate * s, 1e-12);
      EXPECT_NEAR(p.dkappa, rate, 1e-9);
      EXPECT_NEAR(p.ddkappa, 0.0, 1e-7);
    }
  }
}

TEST(SegmentPath, CurvatureJumpStaysAJump) {
  const std::vector<Segment> segments{Line(20.0), Arc(0.05, 30.0), Line(10.0)};
  const Path path = BuildSegmentPath({}, segments);
  EXPECT_DOUBLE_EQ(path.length(), 60.0);
  for (const double joint : {20.0, 50.0}) {
    const PathSample before = path.Sample(joint - 1e-9);
    const PathSample after = path.Sample(joint + 1e-9);
    EXPECT_NEAR(std::abs(after.kappa - before.kappa), 0.05, 1e-12);  // the full jump
    for (const PathSample& p : {before, after}) {
      EXPECT_NEAR(p.dkappa, 0.0, 1e-12);
      EXPECT_NEAR(p.ddkappa, 0.0, 1e-12);
    }
    EXPECT_NEAR(after.x, before.x, 1e-8);  // position and heading continuous
    EXPECT_NEAR(after.psi, before.psi, 1e-9);
  }
  EXPECT_EQ(path.Sample(20.0).kappa, 0.05);  // right-continuous at the joint
  // End point: line 20 m, arc of radius 20 m through 1.5 rad, then 10 m at heading 1.5.
  const double r = 20.0;
  const double ex = 20.0 + r * std::sin(1.5) + 10.0 * std::cos(1.5);
  const double ey = r * (1.0 - std::cos(1.5)) + 10.0 * std::sin(1.5);
  EXPECT_NEAR(path.Sample(60.0).x, ex, 1e-9);
  EXPECT_NEAR(path.Sample(60.0).y, ey, 1e-9);
  ExpectSelfConsistent(path, 0.5, 19.5, 0.37);
  ExpectSelfConsistent(path, 20.5, 49.5, 0.37);
}

TEST(SegmentPath, ClothoidEntryIsSelfConsistent) {
  const std::vector<Segment> segments{Line(30.0), Clothoid(40.0, 0.0, 0.04), Arc(0.04, 50.0),
                                      Clothoid(25.0, 0.04, -0.02)};
  const Path path = BuildSegmentPath({0.0, 0.0, 0.3}, segments);
  // κ continuous at every joint (κ' jumps: skip 1 mm around the joints).
  for (const double joint : {30.0, 70.0, 120.0}) {
    EXPECT_NEAR(path.Sample(joint - 1e-9).kappa, path.Sample(joint + 1e-9).kappa, 1e-10);
  }
  ExpectSelfConsistent(path, 30.01, 69.99, 0.29);
  ExpectSelfConsistent(path, 70.01, 119.99, 0.29);
  ExpectSelfConsistent(path, 120.01, 145.0, 0.29);
}

TEST(SegmentPath, OpenEndsExtendAlongTheTangent) {
  const std::vector<Segment> segments{Arc(0.1, 10.0)};
  const Path path = BuildSegmentPath({0.0, 0.0, 0.0}, segments);
  const PathSample end = path.Sample(10.0);
  const PathSample beyond = path.Sample(15.0);
  EXPECT_NEAR(beyond.x, end.x + 5.0 * std::cos(end.psi), 1e-12);
  EXPECT_NEAR(beyond.y, end.y + 5.0 * std::sin(end.psi), 1e-12);
  EXPECT_EQ(beyond.psi, end.psi);
  EXPECT_EQ(beyond.kappa, 0.0);
  const PathSample before = path.Sample(-3.0);
  EXPECT_NEAR(before.x, -3.0, 1e-12);
  EXPECT_NEAR(before.y, 0.0, 1e-12);
  EXPECT_EQ(before.kappa, 0.0);
  // Non-finite stations give finite samples.
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const double s : {std::nan(""), kInf, -kInf}) {
    const PathSample p = path.Sample(s);
    EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.psi));
  }
}

TEST(SegmentPath, ClosedStadiumWrapsWithoutSeam) {
  const double r = 15.0;
  const std::vector<Segment> stadium{Line(40.0), ArcByAngle(1.0 / r, kPi), Line(40.0),
                                     ArcByAngle(1.0 / r, kPi)};
  const Path path = BuildSegmentPath({0.0, 0.0, 0.0}, stadium, true);
  EXPECT_TRUE(path.closed());
  EXPECT_EQ(path.winding(), 1);
  EXPECT_NEAR(path.length(), 80.0 + 2.0 * kPi * r, 1e-12);
  const double length = path.length();
  EXPECT_NEAR(path.Wrap(length + 3.0), 3.0, 1e-12);
  EXPECT_NEAR(path.Wrap(-3.0), length - 3.0, 1e-12);
  EXPECT_EQ(path.Wrap(length), 0.0);
  for (const double s : {0.0, 5.0, 55.0, 100.0}) {  // ψ(s + L) = ψ(s) + 2π, same point
    const PathSample a = path.Sample(s);
    const PathSample b = path.Sample(s + length);
    const PathSample c = path.Sample(s - length);
    EXPECT_NEAR(b.x, a.x, 1e-9);
    EXPECT_NEAR(b.y, a.y, 1e-9);
    EXPECT_NEAR(b.psi, a.psi + 2 * kPi, 1e-9);
    EXPECT_NEAR(c.psi, a.psi - 2 * kPi, 1e-9);
    EXPECT_EQ(b.kappa, a.kappa);
  }
  const PathSample before = path.Sample(length - 1e-9);
  const PathSample after = path.Sample(length + 1e-9);
  EXPECT_NEAR(before.x, after.x, 1e-8);
  EXPECT_NEAR(before.y, after.y, 1e-8);
  EXPECT_NEAR(before.psi, after.psi, 1e-8);
}

TEST(SegmentPath, FigureEightHasWindingZero) {
  // Two full circles, left then right: closed with ψ(L) = ψ(0).
  const std::vector<Segment> eight{ArcByAngle(0.1, 2 * kPi), ArcByAngle(-0.1, 2 * kPi)};
  const Path path = BuildSegmentPath({}, eight, true);
  EXPECT_EQ(path.winding(), 0);
  EXPECT_NEAR(path.Sample(path.length() + 1.0).psi, path.Sample(1.0).psi, 1e-9);
}

TEST(SegmentPath, RejectsBadInput) {
  const Segment line = Line(10.0);
  EXPECT_THAT(ErrorOf([] { (void)BuildSegmentPath({}, {}); }), HasSubstr("segments"));
  const Segment zero = Line(0.0);
  EXPECT_THAT(ErrorOf([&] {
                (void)BuildSegmentPath({}, {&zero, 1});
              }),
              HasSubstr("segments[0].length: expected a finite length > 0, got 0"));
  const std::vector<Segment> nan_kappa{line, Arc(std::nan(""), 3.0)};
  EXPECT_THAT(ErrorOf([&] { (void)BuildSegmentPath({}, nan_kappa); }),
              HasSubstr("segments[1].kappa_start"));
  EXPECT_THAT(ErrorOf([&] {
                (void)BuildSegmentPath({}, {&line, 1}, false, 0.0);
              }),
              HasSubstr("sample_spacing"));
  EXPECT_THAT(ErrorOf([&] {
                (void)BuildSegmentPath({std::nan(""), 0, 0}, {&line, 1});
              }),
              HasSubstr("start"));
  EXPECT_THAT(ErrorOf([&] {
                (void)BuildSegmentPath({}, {&line, 1}, true);
              }),
              HasSubstr("closed: expected segments ending at the start"));
  const std::vector<Segment> almost{ArcByAngle(0.1, 2 * kPi - 0.01)};
  EXPECT_THAT(ErrorOf([&] { (void)BuildSegmentPath({}, almost, true); }), HasSubstr("closed"));
  EXPECT_THAT(ErrorOf([] { (void)ArcByAngle(0.0, 1.0); }), HasSubstr("curvature"));
}

// The node table is bounded before it is allocated (issue 15 item 4): the
// segment where length / spacing passes kMaxPathNodes is named, at once.
TEST(SegmentPath, RefusesTablesBeyondTheNodeLimit) {
  const std::vector<Segment> long_path{Line(6e5), Line(5e5)};
  EXPECT_THAT(ErrorOf([&] { (void)BuildSegmentPath({}, long_path, false, 0.5); }),
              HasSubstr("segments[1].length: expected a path of at most 2e+06 nodes"));
  const Segment huge = Line(1e300);
  EXPECT_THAT(ErrorOf([&] {
                (void)BuildSegmentPath({}, {&huge, 1});
              }),
              HasSubstr("segments[0].length: expected a path of at most"));
  (void)BuildSegmentPath({}, long_path, false, 1.0);  // 1.1e6 nodes: within the limit
}

}  // namespace
}  // namespace fmpc::geometry
