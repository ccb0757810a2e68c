// Projection: exact on lines and arcs, continuous across the seam of a
// closed track, local (a hairpin does not jump legs), global search agrees
// with brute force.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fmpc/geometry/builders.hpp"
#include "geometry_test_util.hpp"

namespace fmpc::geometry {
namespace {

using testing::kPi;

TEST(Projection, ExactOnALine) {
  const Segment line = Line(100.0);
  const Path path = BuildSegmentPath({2.0, 1.0, 0.4}, {&line, 1});
  const double c = std::cos(0.4), s = std::sin(0.4);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> along(-20.0, 120.0), across(-8.0, 8.0);
  for (int i = 0; i < 500; ++i) {
    const double s_true = along(rng), e_true = across(rng);
    const double x = 2.0 + s_true * c - e_true * s, y = 1.0 + s_true * s + e_true * c;
    const Projection p = path.Project(x, y, s_true + 3.0, 5.0);
    EXPECT_NEAR(p.s, s_true, 1e-9);
    EXPECT_NEAR(p.e, e_true, 1e-9);  // + left
    EXPECT_NEAR(p.at.x + -p.e * s, x, 1e-9);
    const Projection g = path.ProjectGlobal(x, y);
    EXPECT_NEAR(g.s, s_true, 1e-9);
    EXPECT_NEAR(g.e, e_true, 1e-9);
  }
}

TEST(Projection, ExactOnArcs) {
  for (const double kappa : {0.02, -0.1}) {
    const double radius = 1.0 / kappa;
    const Segment arc = ArcByAngle(kappa, 1.5 * kPi);
    const Pose2 start{0.0, 0.0, 0.0};
    const Path path = BuildSegmentPath(start, {&arc, 1});
    const double cy = radius;  // centre (0, R): left for κ > 0, right for κ < 0
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> angle(0.1, 1.4 * kPi), offset(-0.4, 0.4);
    for (int i = 0; i < 300; ++i) {
      const double a = angle(rng);  // turned angle along the arc
      const double e_true = offset(rng) * std::abs(radius);
      const double s_true = a * std::abs(radius);
      // Point at distance |R| − e·sign(κ) from the centre (e > 0: towards the left).
      const double psi = kappa * s_true;
      const double px = radius * std::sin(psi), py = cy - radius * std::cos(psi);
      const double x = px - e_true * std::sin(psi), y = py + e_true * std::cos(psi);
      const Projection p = path.Project(x, y, s_true - 2.0, 5.0);
      EXPECT_NEAR(p.s, s_true, 1e-9) << "kappa " << kappa << " i " << i;
      EXPECT_NEAR(p.e, e_true, 1e-9);
      EXPECT_NEAR(p.at.psi, psi, 1e-9);
    }
  }
}

TEST(Projection, ContinuousAcrossTheSeamOfATrack) {
  const Path& track = testing::Track("Monza");
  const double length = track.length();
  // A point 1.5 m left of the line, driven through the seam in 5 cm steps.
  double s_guess = length - 20.0;
  double s_prev = s_guess;
  for (double s = length - 20.0; s < length + 20.0; s += 0.05) {
    const PathSample p = track.Sample(s);
    const double x = p.x - 1.5 * std::sin(p.psi), y = p.y + 1.5 * std::cos(p.psi);
    const Projection q = track.Project(x, y, s_guess, 5.0);
    EXPECT_NEAR(q.e, 1.5, 1e-6) << "s = " << s;
    EXPECT_NEAR(std::remainder(q.s - s, length), 0.0, 1e-6) << "s = " << s;
    EXPECT_GE(q.s, 0.0);
    EXPECT_LT(q.s, length);
    // Station moves ~5 cm per step, also where it wraps from L to 0.
    EXPECT_NEAR(std::remainder(q.s - s_prev, length), s == length - 20.0 ? 0.0 : 0.05, 1e-6);
    s_prev = q.s;
    s_guess = q.s;
  }
}

TEST(Projection, HairpinDoesNotJumpLegs) {
  // Two parallel legs 10 m apart joined by a semicircle of radius 5 m.
  const std::vector<Segment> hairpin{Line(60.0), ArcByAngle(0.2, kPi), Line(60.0)};
  const Path path = BuildSegmentPath({0.0, 0.0, 0.0}, hairpin);
  // On leg A (y = 0, s = x) but 6 m towards leg B (y = 10): nearer to leg B.
  const double window = 25.0;  // longer than the 10 m gap between the legs
  for (double x = 40.0; x <= 58.0; x += 1.0) {
    const Projection p = path.Project(x, 6.0, x - 1.0, window);
    EXPECT_NEAR(p.s, x, 1e-9) << "x = " << x;  // stays on leg A
    EXPECT_NEAR(p.e, 6.0, 1e-9);
  }
  // A global search takes the nearer leg B (heading π: its left is −y, so e = +4 m).
  const Projection g = path.ProjectGlobal(50.0, 6.0);
  EXPECT_NEAR(g.s, 60.0 + 5.0 * kPi + 10.0, 1e-9);
  EXPECT_NEAR(g.e, 4.0, 1e-9);
}

TEST(Projection, StopsAtTheWindow) {
  const Segment line = Line(100.0);
  const Path path = BuildSegmentPath({}, {&line, 1});
  const Projection p = path.Project(50.0, 2.0, 10.0, 5.0);
  EXPECT_DOUBLE_EQ(p.s, 15.0);
  EXPECT_NEAR(p.e, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(path.Project(50.0, 2.0, 90.0, 5.0).s, 85.0);
}

TEST(Projection, OpenPathExtendsBeyondTheEnds) {
  const Segment arc = Arc(0.05, 20.0);
  const Path path = BuildSegmentPath({}, {&arc, 1});
  const PathSample end = path.Sample(20.0);
  const double x = end.x + 7.0 * std::cos(end.psi) + 1.0 * -std::sin(end.psi);
  const double y = end.y + 7.0 * std::sin(end.psi) + 1.0 * std::cos(end.psi);
  const Projection p = path.Project(x, y, 19.0, 10.0);
  EXPECT_NEAR(p.s, 27.0, 1e-9);
  EXPECT_NEAR(p.e, 1.0, 1e-9);
  const Projection g = path.ProjectGlobal(-4.0, -0.5);
  EXPECT_NEAR(g.s, -4.0, 1e-9);
  EXPECT_NEAR(g.e, -0.5, 1e-9);
}

TEST(Projection, GlobalAgreesWithBruteForceOnATrack) {
  const Path& track = testing::Track("Spa");
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> station(0.0, track.length()), offset(-6.0, 6.0);
  for (int i = 0; i < 12; ++i) {
    const PathSample p = track.Sample(station(rng));
    const double e = offset(rng);
    const double x = p.x - e * std::sin(p.psi), y = p.y + e * std::cos(p.psi);
    const Projection g = track.ProjectGlobal(x, y);
    double best = INFINITY;  // brute force over 1 cm samples near g.s
    for (double s = g.s - 8.0; s < g.s + 8.0; s += 0.01) {
      const PathSample q = track.Sample(s);
      best = std::min(best, std::hypot(q.x - x, q.y - y));
    }
    EXPECT_NEAR(std::abs(g.e), best, 1e-4);
    EXPECT_LE(std::abs(g.e), std::abs(e) + 1e-9);  // no farther than the point we started from
  }
}

TEST(Projection, NonFiniteInputGivesFiniteOutput) {
  const Path& track = testing::Track("Monza");
  const Projection p = track.Project(std::nan(""), 0.0, 100.0, 5.0);
  EXPECT_TRUE(std::isfinite(p.s) && std::isfinite(p.e) && std::isfinite(p.at.x));
  const Projection q = track.Project(0.0, 0.0, std::nan(""), std::nan(""));
  EXPECT_TRUE(std::isfinite(q.s) && std::isfinite(q.e));
}

}  // namespace
}  // namespace fmpc::geometry
