// Speed profiles: closed forms, v' and v'' against finite differences, the
// curvature generator's limits, periodicity on closed paths.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "fmpc/geometry/options.hpp"
#include "geometry_test_util.hpp"

namespace fmpc::geometry {
namespace {

using testing::ErrorOf;
using ::testing::HasSubstr;
using testing::kPi;

Path Straight(double length) {
  const Segment line = Line(length);
  return BuildSegmentPath({}, {&line, 1});
}

/// dv and ddv agree with central differences (step 1e-3 m) of the profile.
void ExpectSpeedConsistent(const SpeedProfile& p, double begin, double end, double step,
                           double tol_dv = 1e-8, double tol_ddv = 1e-8) {
  constexpr double h = 1e-3;
  double worst_dv = 0.0, worst_ddv = 0.0;
  for (double s = begin; s < end; s += step) {
    const SpeedSample a = p.Sample(s - h), b = p.Sample(s + h), c = p.Sample(s);
    worst_dv = std::max(worst_dv, std::abs((b.v - a.v) / (2 * h) - c.dv));
    worst_ddv = std::max(worst_ddv, std::abs((b.dv - a.dv) / (2 * h) - c.ddv));
  }
  EXPECT_LE(worst_dv, tol_dv) << "dv vs FD of v";
  EXPECT_LE(worst_ddv, tol_ddv) << "ddv vs FD of dv";
}

TEST(SpeedProfile, Constant) {
  const Path path = Straight(100.0);
  const SpeedProfile p = BuildSpeedProfile({.type = SpeedType::kConstant, .v0 = 13.0}, path);
  EXPECT_FALSE(p.periodic());
  for (const double s : {-5.0, 0.0, 37.0, 100.0, 250.0}) {
    const SpeedSample v = p.Sample(s);
    EXPECT_EQ(v.v, 13.0);
    EXPECT_EQ(v.dv, 0.0);
    EXPECT_EQ(v.ddv, 0.0);
  }
  const SpeedProfile closed =
      BuildSpeedProfile({.type = SpeedType::kConstant, .v0 = 20.0}, testing::Track("Monza"));
  EXPECT_TRUE(closed.periodic());
  EXPECT_EQ(closed.Sample(1e5).v, 20.0);
}

TEST(SpeedProfile, RampIsAQuinticSmoothstep) {
  const Path path = Straight(200.0);
  const SpeedOptions o{.type = SpeedType::kRamp, .v0 = 5.0, .v1 = 15.0, .s0 = 40.0, .s1 = 120.0};
  const SpeedProfile p = BuildSpeedProfile(o, path);
  for (double s = -10.0; s <= 210.0; s += 0.7) {
    const double u = std::clamp((s - 40.0) / 80.0, 0.0, 1.0);
    const double v = 5.0 + 10.0 * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    const double dv = 10.0 * 30.0 * u * u * (1 - u) * (1 - u) / 80.0;
    const double ddv = 10.0 * 60.0 * u * (1 - u) * (1 - 2 * u) / (80.0 * 80.0);
    const SpeedSample q = p.Sample(s);
    EXPECT_NEAR(q.v, v, 1e-12) << s;
    EXPECT_NEAR(q.dv, dv, 1e-12) << s;
    EXPECT_NEAR(q.ddv, ddv, 1e-12) << s;
  }
  EXPECT_NEAR(p.Sample(40.0).ddv, 0.0, 1e-15);  // C²: v'' is 0 at both corners
  EXPECT_NEAR(p.Sample(120.0).ddv, 0.0, 1e-15);
  ExpectSpeedConsistent(p, 0.0, 200.0, 0.37);
}

TEST(SpeedProfile, RampInTimeFollowsVOfT) {
  const Path path = Straight(500.0);
  const SpeedOptions o{
      .type = SpeedType::kRampTime, .v0 = 8.0, .v1 = 20.0, .accel = 1.5, .t0 = 2.0, .blend = 6.0};
  const SpeedProfile p = BuildSpeedProfile(o, path);
  const double s_a = 16.0, s_b = s_a + (400.0 - 64.0) / 3.0;  // v0·t0, + (v1² − v0²)/(2a)
  for (double s = -20.0; s < 400.0; s += 0.53) {
    const SpeedSample q = p.Sample(s);
    if (s < s_a - 3.0) {
      EXPECT_NEAR(q.v, 8.0, 1e-12) << s;
    } else if (s > s_a + 3.0 && s < s_b - 3.0) {  // v² = v0² + 2a(s − s_a)
      EXPECT_NEAR(q.v, std::sqrt(64.0 + 3.0 * (s - s_a)), 1e-8) << s;
      EXPECT_NEAR(q.v * q.dv, 1.5, 1e-8) << s;  // a_x = v dv/ds
    } else if (s > s_b + 3.0) {
      EXPECT_NEAR(q.v, 20.0, 1e-12) << s;
    }
  }
  ExpectSpeedConsistent(p, -10.0, 300.0, 0.41, 1e-8, 1e-7);
  // Driving the profile in time (RK4 on ds/dt = v(s)) gives v = v0 + a (t − t0)
  // during the ramp, up to the few ms the corner blend shifts the clock.
  double s = 0.0, t = 0.0;
  const double dt = 1e-3;
  const auto v_of = [&](double x) { return p.Sample(x).v; };
  while (t < 12.0) {
    const double k1 = v_of(s), k2 = v_of(s + 0.5 * dt * k1), k3 = v_of(s + 0.5 * dt * k2),
                 k4 = v_of(s + dt * k3);
    s += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0;
    t += dt;
    if (t > 3.0 && t < 9.5) {
      EXPECT_NEAR(v_of(s), 8.0 + 1.5 * (t - 2.0), 0.02) << "t = " << t;
    }
    if (t > 11.0) {
      EXPECT_NEAR(v_of(s), 20.0, 1e-9);
    }
  }
}

TEST(SpeedProfile, DecelerationRampInTime) {
  const SpeedOptions o{
      .type = SpeedType::kRampTime, .v0 = 20.0, .v1 = 5.0, .accel = -2.0, .blend = 4.0};
  const SpeedProfile p = BuildSpeedProfile(o, Straight(200.0));
  const double s_b = (25.0 - 400.0) / -4.0;
  EXPECT_NEAR(p.Sample(50.0).v, std::sqrt(400.0 - 4.0 * 50.0), 1e-8);
  EXPECT_NEAR(p.Sample(s_b + 2.5).v, 5.0, 1e-12);
  ExpectSpeedConsistent(p, -5.0, 120.0, 0.29, 1e-7, 1e-7);
}

TEST(SpeedProfile, SineOpenAndClosed) {
  const SpeedOptions o{.type = SpeedType::kSine,
                       .v0 = 15.0,
                       .amplitude = 3.0,
                       .wavelength = 70.0,
                       .phase_deg = 30.0,
                       .sample_spacing = 0.5};
  const SpeedProfile p = BuildSpeedProfile(o, Straight(300.0));
  const double k = 2 * kPi / 70.0, phase = kPi / 6;
  for (double s = 0.0; s <= 300.0; s += 1.3) {
    const SpeedSample q = p.Sample(s);
    EXPECT_NEAR(q.v, 15.0 + 3.0 * std::sin(k * s + phase), 1e-9);
    EXPECT_NEAR(q.dv, 3.0 * k * std::cos(k * s + phase), 1e-8);
    EXPECT_NEAR(q.ddv, -3.0 * k * k * std::sin(k * s + phase), 1e-6);
  }
  ExpectSpeedConsistent(p, 0.01, 299.99, 0.37);  // open: constant beyond the ends
  // Closed: a whole number of periods per lap, so no seam.
  const Path& track = testing::Track("Hockenheim");
  const SpeedProfile c = BuildSpeedProfile(o, track);
  EXPECT_TRUE(c.periodic());
  const double length = track.length();
  const double n = std::round(length / 70.0);
  const SpeedSample a = c.Sample(length - 1e-7), b = c.Sample(1e-7);
  EXPECT_NEAR(a.v, b.v, 1e-6);
  EXPECT_NEAR(a.dv, b.dv, 1e-6);
  EXPECT_NEAR(a.ddv, b.ddv, 1e-6);
  EXPECT_NEAR(c.Sample(0.25 * length / n).v, 15.0 + 3.0 * std::sin(kPi / 2 + phase), 1e-9);
  ExpectSpeedConsistent(c, -20.0, 20.0, 0.13);
}

TEST(SpeedProfile, TableIsAC2InterpolantThroughThePoints) {
  const SpeedOptions o{.type = SpeedType::kTable,
                       .table_s = {0.0, 30.0, 45.0, 100.0, 160.0},
                       .table_v = {10.0, 14.0, 13.0, 20.0, 18.0}};
  const SpeedProfile p = BuildSpeedProfile(o, Straight(160.0));
  for (std::size_t i = 0; i < o.table_s.size(); ++i) {
    EXPECT_NEAR(p.Sample(o.table_s[i]).v, o.table_v[i], 1e-12);
  }
  EXPECT_NEAR(p.Sample(0.0).dv, 0.0, 1e-12);  // clamped ends → C¹ constant extension
  EXPECT_NEAR(p.Sample(160.0).dv, 0.0, 1e-12);
  for (const double knot : {30.0, 45.0, 100.0}) {  // C²: v'' continuous at the points
    EXPECT_NEAR(p.Sample(knot - 1e-9).ddv, p.Sample(knot + 1e-9).ddv, 1e-7);
  }
  ExpectSpeedConsistent(p, 0.01, 159.99, 0.31, 1e-8, 1e-7);
  // Periodic on a closed path, first station > 0.
  const Path& track = testing::Track("Silverstone");
  const double length = track.length();
  const SpeedOptions c{.type = SpeedType::kTable,
                       .table_s = {100.0, 1500.0, 3000.0, 5000.0},
                       .table_v = {30.0, 15.0, 40.0, 22.0}};
  const SpeedProfile q = BuildSpeedProfile(c, track);
  for (std::size_t i = 0; i < c.table_s.size(); ++i) {
    EXPECT_NEAR(q.Sample(c.table_s[i]).v, c.table_v[i], 1e-9);
  }
  const SpeedSample a = q.Sample(length - 1e-7), b = q.Sample(1e-7);
  EXPECT_NEAR(a.v, b.v, 1e-6);
  EXPECT_NEAR(a.dv, b.dv, 1e-8);
  EXPECT_NEAR(a.ddv, b.ddv, 1e-9);
  ExpectSpeedConsistent(q, -50.0, 150.0, 0.7, 1e-8, 1e-8);
  EXPECT_THAT(
      ErrorOf([&] {
        (void)BuildSpeedProfile(
            {.type = SpeedType::kTable, .table_s = {0.0, 10.0, 1e5}, .table_v = {1.0, 2.0, 3.0}},
            track);
      }),
      HasSubstr("table_s[2]: expected a station in [0, "));
  // The same table with its stations as fractions of the lap (table_s_unit:
  // lap) is the same profile; 1 is the lap's end, s = 0 again.
  SpeedOptions f = c;
  f.table_s_unit = StationUnit::kLap;
  for (double& s : f.table_s) s /= length;
  const SpeedProfile r = BuildSpeedProfile(f, track);
  for (const double s : {0.0, 77.0, 1500.0, 2222.0, length - 1.0}) {
    EXPECT_NEAR(r.Sample(s).v, q.Sample(s).v, 1e-9) << s;
  }
  f.table_s = {0.0, 0.25, 0.5, 1.0};
  f.table_v = {20.0, 30.0, 25.0, 20.0};
  const SpeedProfile lap = BuildSpeedProfile(f, track);
  EXPECT_NEAR(lap.Sample(0.5 * length).v, 25.0, 1e-9);
  EXPECT_NEAR(lap.Sample(length - 1e-7).v, 20.0, 1e-6);
  f.table_s = {0.0, 0.5, 1.5};
  f.table_v = {20.0, 30.0, 20.0};
  EXPECT_THAT(ErrorOf([&] { (void)BuildSpeedProfile(f, track); }),
              HasSubstr("table_s[2]: expected a fraction of the path length in [0, 1]"));
}

/// Checks the limits of a curvature profile on `path` at 5 cm steps.
void ExpectWithinLimits(const Path& path, const SpeedProfile& p, const SpeedOptions& o) {
  double worst_ay = 0.0, worst_ax = 0.0, worst_brake = 0.0, v_top = 0.0;
  for (double s = 0.0; s < path.length(); s += 0.05) {
    const SpeedSample q = p.Sample(s);
    worst_ay = std::max(worst_ay, q.v * q.v * std::abs(path.Sample(s).kappa) / o.ay_max);
    worst_ax = std::max(worst_ax, q.v * q.dv / o.ax_max);
    worst_brake = std::max(worst_brake, q.v * q.dv / o.ax_min);
    v_top = std::max(v_top, q.v / o.v_max);
  }
  EXPECT_LE(worst_ay, 1.0 + 1e-3) << "v² |kappa| / ay_max";
  EXPECT_LE(worst_ax, 1.0 + 1e-3) << "v v' / ax_max";
  EXPECT_LE(worst_brake, 1.0 + 1e-3) << "v v' / ax_min";
  EXPECT_LE(v_top, 1.0 + 1e-9) << "v / v_max";
}

TEST(SpeedProfile, CurvatureLimitedOnLineArcLine) {
  const std::vector<Segment> segments{Line(150.0), Arc(1.0 / 40.0, 100.0), Line(250.0)};
  const Path path = BuildSegmentPath({}, segments);
  const SpeedOptions o{.type = SpeedType::kCurvature,
                       .ay_max = 4.0,
                       .ax_max = 2.0,
                       .ax_min = -3.0,
                       .v_max = 25.0,
                       .smoothing = 10.0};
  const SpeedProfile p = BuildSpeedProfile(o, path);
  ExpectWithinLimits(path, p, o);
  // The lateral limit is reached mid-arc, v_max on the long straights.
  EXPECT_NEAR(p.Sample(200.0).v, std::sqrt(4.0 * 40.0), 1e-3 * std::sqrt(160.0));
  EXPECT_NEAR(p.Sample(5.0).v, 25.0, 1e-9);
  EXPECT_NEAR(p.Sample(495.0).v, 25.0, 1e-9);
  // Braking from 25 to 12.65 m/s at 3 m/s^2 takes (625 - 160)/6 = 77.5 m; the
  // erosion (smoothing + 2 cells = 11 m) and the kernel (10 m) move its start
  // at most 21 m earlier: at s = 150 - 77.5 - 21 = 51.5 m the car still runs v_max.
  EXPECT_NEAR(p.Sample(51.0).v, 25.0, 1e-9);
  for (double s = 60.0; s < 150.0; s += 1.0) EXPECT_LT(p.Sample(s + 1.0).v, p.Sample(s).v);
  ExpectSpeedConsistent(p, 0.0, 500.0, 0.37, 1e-7, 1e-6);
}

TEST(SpeedProfile, CurvatureLimitedIsPeriodicOnATrack) {
  const Path& track = testing::Track("Spa");
  const SpeedOptions o{.type = SpeedType::kCurvature,
                       .ay_max = 8.0,
                       .ax_max = 3.0,
                       .ax_min = -8.0,
                       .v_max = 80.0,
                       .smoothing = 10.0};
  const SpeedProfile p = BuildSpeedProfile(o, track);
  EXPECT_TRUE(p.periodic());
  ExpectWithinLimits(track, p, o);
  const double length = track.length();
  const SpeedSample a = p.Sample(length - 1e-7), b = p.Sample(1e-7);
  EXPECT_NEAR(a.v, b.v, 1e-6);
  EXPECT_NEAR(a.dv, b.dv, 1e-6);
  EXPECT_NEAR(a.ddv, b.ddv, 1e-6);
  ExpectSpeedConsistent(p, -30.0, 30.0, 0.11, 1e-7, 1e-6);
  ExpectSpeedConsistent(p, 0.0, length, 3.7, 1e-7, 1e-6);
  // Somewhere the lateral limit binds (within 2 %).
  double best = 0.0;
  for (double s = 0.0; s < length; s += 0.5) {
    best = std::max(best, p.Sample(s).v * p.Sample(s).v * std::abs(track.Sample(s).kappa));
  }
  EXPECT_GT(best, 0.98 * o.ay_max);
}

TEST(SpeedProfile, RejectsRampsOnClosedPaths) {
  const Path& track = testing::Track("Monza");
  EXPECT_THAT(ErrorOf([&] { (void)BuildSpeedProfile({.type = SpeedType::kRamp}, track); }),
              HasSubstr("type: expected a periodic speed profile on a closed path"));
  EXPECT_THAT(ErrorOf([&] { (void)BuildSpeedProfile({.type = SpeedType::kRampTime}, track); }),
              HasSubstr("got 'ramp_time'"));
}

TEST(SpeedProfile, TableConstructorValidates) {
  EXPECT_THAT(ErrorOf([] {
                (void)SpeedProfile({{0.0, 1.0, 0.0, 0.0}}, 0.0);
              }),
              HasSubstr("nodes: expected at least 2 nodes"));
  EXPECT_THAT(ErrorOf([] {
                (void)SpeedProfile({{0.0, 1.0, 0, 0}, {0.0, 2.0, 0, 0}}, 0.0);
              }),
              HasSubstr("nodes[1].s"));
  EXPECT_THAT(ErrorOf([] {
                (void)SpeedProfile({{0.0, -1.0, 0, 0}, {1.0, 2.0, 0, 0}}, 0.0);
              }),
              HasSubstr("nodes[0].v: expected a finite speed >= 0"));
  EXPECT_THAT(ErrorOf([] {
                (void)SpeedProfile({{0.0, 1.0, 0, 0}, {5.0, 2.0, 0, 0}}, 5.0);
              }),
              HasSubstr("a last node equal to the first"));
  const SpeedProfile ok({{0.0, 1.0, 0, 0}, {5.0, 1.0, 0, 0}}, 5.0);
  EXPECT_EQ(ok.Sample(std::nan("")).v, 1.0);
}

}  // namespace
}  // namespace fmpc::geometry
