// The four shipped race tracks: they load, close without a seam, have
// plausible curvature, stay near the raw points, and their corridor matches
// the road edges rebuilt from the raw rows; malformed CSV files are rejected
// with file:line messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "fmpc/geometry/builders.hpp"
#include "geometry_test_util.hpp"

namespace fmpc::geometry {
namespace {

using testing::ErrorOf;
using ::testing::HasSubstr;
using testing::kPi;

struct RawTrack {
  std::vector<double> x, y, right, left;
  double length = 0.0;  ///< closed polygon length [m]
};

/// The CSV read independently of the library (the format is simple).
RawTrack ReadRaw(const std::string& name) {
  RawTrack t;
  std::ifstream in(fmpc::testing::SourceFile("tracks/" + name + ".csv"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    double v[4];
    char comma;
    std::istringstream row(line);
    row >> v[0] >> comma >> v[1] >> comma >> v[2] >> comma >> v[3];
    t.x.push_back(v[0]);
    t.y.push_back(v[1]);
    t.right.push_back(v[2]);
    t.left.push_back(v[3]);
  }
  for (std::size_t i = 0; i < t.x.size(); ++i) {
    const std::size_t j = (i + 1) % t.x.size();
    t.length += std::hypot(t.x[j] - t.x[i], t.y[j] - t.y[i]);
  }
  return t;
}

class ShippedTrack : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedTrack, LoadsClosedSmoothAndNearTheRawPoints) {
  const std::string name = GetParam();
  const Path& track = testing::Track(name);
  const RawTrack raw = ReadRaw(name);
  ASSERT_GT(raw.x.size(), 900u);
  EXPECT_TRUE(track.closed());
  EXPECT_EQ(std::abs(track.winding()), 1);
  EXPECT_NEAR(track.length(), raw.length, 0.002 * raw.length);

  double kappa_max = 0.0, dkappa_max = 0.0, ddkappa_max = 0.0;
  for (double s = 0.0; s < track.length(); s += 0.1) {
    const PathSample p = track.Sample(s);
    kappa_max = std::max(kappa_max, std::abs(p.kappa));
    dkappa_max = std::max(dkappa_max, std::abs(p.dkappa));
    ddkappa_max = std::max(ddkappa_max, std::abs(p.ddkappa));
  }
  EXPECT_LT(kappa_max, 0.2);  // tightest hairpins of these tracks: R > 10 m
  EXPECT_GT(kappa_max, 0.03);
  EXPECT_LT(dkappa_max, 0.02);

  // Lateral deviation of the smoothed line from the raw points.
  double sum_e2 = 0.0, e_max = 0.0, s = track.ProjectGlobal(raw.x[0], raw.y[0]).s;
  for (std::size_t i = 0; i < raw.x.size(); ++i) {
    const Projection p = track.Project(raw.x[i], raw.y[i], s, 10.0);
    sum_e2 += p.e * p.e;
    e_max = std::max(e_max, std::abs(p.e));
    s = p.s + 5.0;
  }
  const double e_rms = std::sqrt(sum_e2 / raw.x.size());
  EXPECT_LT(e_rms, 0.3);
  EXPECT_LT(e_max, 2.0);
  std::printf(
      "[ track    ] %-11s L = %.1f m, max|kappa| = %.4f 1/m, max|kappa'| = %.5f 1/m^2, "
      "max|kappa''| = %.6f 1/m^3, lateral deviation rms = %.3f m, max = %.3f m\n",
      name.c_str(), track.length(), kappa_max, dkappa_max, ddkappa_max, e_rms, e_max);
}

/// Distance from (px, py) to the corridor boundary curve
/// B(s) = P(s) + side · width(s) · n(s) (side +1: left, −1: right; n the left
/// unit normal), as the distance to the polyline through B at stations
/// s0 − 3 m ... s0 + 3 m every 5 cm (chord error < 1e-3 m here).
double DistanceToBoundary(const Path& track, double px, double py, double s0, double side) {
  constexpr double kReach = 3.0, kStep = 0.05;
  const auto boundary = [&](double s) {
    const PathSample q = track.Sample(s);
    const double w = side > 0 ? track.corridor().width_left(s) : track.corridor().width_right(s);
    return std::pair{q.x - side * w * std::sin(q.psi), q.y + side * w * std::cos(q.psi)};
  };
  double best = INFINITY;
  auto [ax, ay] = boundary(s0 - kReach);
  for (double s = s0 - kReach + kStep; s <= s0 + kReach; s += kStep) {
    const auto [bx, by] = boundary(s);
    const double vx = bx - ax, vy = by - ay;
    const double u = std::clamp(((px - ax) * vx + (py - ay) * vy) / (vx * vx + vy * vy), 0.0, 1.0);
    best = std::min(best, std::hypot(ax + u * vx - px, ay + u * vy - py));
    ax = bx;
    ay = by;
  }
  return best;
}

TEST_P(ShippedTrack, CorridorMatchesTheRawBoundaries) {
  // The file's road edges rebuilt from the raw rows alone: point ± width along
  // the raw normal (normal of the bisector of the two adjacent chords). The
  // library builds its corridor along the SMOOTHED line's normal instead,
  // which differs from the raw one by up to 7.5° (Spa's La Source hairpin):
  // a boundary point then moves up to ~1 m along the boundary, which shows as
  // a gap where the boundary bends or the width changes. Measured distance
  // of the raw boundary points from the corridor's boundary curves: rms
  // 2.0–6.9 mm, 99 % within 13 mm, max 0.044 (Monza) to 0.26 m (Spa).
  // A sign error in e gives rms >= 0.09 m; ignoring e >= 0.045 m; swapped
  // sides >= 0.27 m.
  const std::string name = GetParam();
  const Path& track = testing::Track(name);
  const RawTrack raw = ReadRaw(name);
  const std::size_t n = raw.x.size();
  std::vector<double> gaps;
  double s = track.ProjectGlobal(raw.x[0], raw.y[0]).s;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t next = (i + 1) % n, prev = (i + n - 1) % n;
    const double ax = raw.x[next] - raw.x[i], ay = raw.y[next] - raw.y[i];
    const double bx = raw.x[i] - raw.x[prev], by = raw.y[i] - raw.y[prev];
    double tx = ax / std::hypot(ax, ay) + bx / std::hypot(bx, by);
    double ty = ay / std::hypot(ax, ay) + by / std::hypot(bx, by);
    const double norm = std::hypot(tx, ty);
    tx /= norm;
    ty /= norm;
    s = track.Project(raw.x[i], raw.y[i], s, 10.0).s;
    gaps.push_back(DistanceToBoundary(track, raw.x[i] - raw.left[i] * ty,
                                      raw.y[i] + raw.left[i] * tx, s, +1.0));
    gaps.push_back(DistanceToBoundary(track, raw.x[i] + raw.right[i] * ty,
                                      raw.y[i] - raw.right[i] * tx, s, -1.0));
  }
  double sum2 = 0.0;
  for (const double g : gaps) sum2 += g * g;
  const double rms = std::sqrt(sum2 / gaps.size());
  std::sort(gaps.begin(), gaps.end());
  const double p99 = gaps[gaps.size() * 99 / 100];
  EXPECT_LT(rms, 0.01) << name;
  EXPECT_LT(p99, 0.02) << name;
  EXPECT_LT(gaps.back(), 0.3) << name;
  std::printf("[ corridor ] %-11s raw boundary vs corridor: rms %.4f m, p99 %.4f m, max %.4f m\n",
              name.c_str(), rms, p99, gaps.back());
}

TEST_P(ShippedTrack, HasNoSeam) {
  const Path& track = testing::Track(GetParam());
  const double length = track.length();
  for (const double eps : {1e-9, 1e-3}) {
    const PathSample a = track.Sample(length - eps);
    const PathSample b = track.Sample(eps);
    EXPECT_NEAR(a.x, b.x, 2 * eps + 1e-9);
    EXPECT_NEAR(a.y, b.y, 2 * eps + 1e-9);
    EXPECT_NEAR(std::remainder(a.psi - b.psi, 2 * kPi), 0.0, 1e-3 * eps + 1e-9);
    EXPECT_NEAR(a.kappa, b.kappa, 1e-4 * eps + 1e-9);
    EXPECT_NEAR(a.dkappa, b.dkappa, 1e-2 * eps + 1e-9);
    EXPECT_NEAR(a.ddkappa, b.ddkappa, 1e-1 * eps + 1e-8);
  }
  // Unwrapped heading continues into the next lap.
  EXPECT_NEAR(track.Sample(length + 1e-9).psi - track.Sample(length - 1e-9).psi, 0.0, 1e-8);
  EXPECT_NEAR(track.corridor().width_left(length - 1e-9), track.corridor().width_left(1e-9), 1e-6);
  testing::ExpectSelfConsistent(track, -30.0, 30.0, 0.0731);
}

TEST_P(ShippedTrack, DerivativesMatchFiniteDifferences) {
  const Path& track = testing::Track(GetParam());
  testing::ExpectSelfConsistent(track, 0.0, track.length(), 2.913);
}

INSTANTIATE_TEST_SUITE_P(Tracks, ShippedTrack,
                         ::testing::Values("Hockenheim", "Monza", "Silverstone", "Spa"));

TEST(TrackCsv, LoadsAFileAsGiven) {
  // A circle of radius 40 m with 4 m/5 m widths, as a track file.
  std::string text = "# x_m,y_m,w_tr_right_m,w_tr_left_m\n";
  for (int i = 0; i < 50; ++i) {
    const double a = 2 * kPi * i / 50;
    text += std::to_string(40 * std::cos(a)) + "," + std::to_string(40 * std::sin(a)) +
            ", 4.0 ,5.0\r\n";
  }
  const Path path = LoadTrackCsv(testing::WriteTempFile("circle.csv", text), {1.0, 0.2});
  EXPECT_TRUE(path.closed());
  EXPECT_NEAR(path.length(), 2 * kPi * 40, 0.05);
  EXPECT_NEAR(path.Sample(10.0).kappa, 1.0 / 40, 1e-4);
  EXPECT_NEAR(path.corridor().width_right(33.0), 4.0, 1e-3);
  EXPECT_NEAR(path.corridor().width_left(33.0), 5.0, 1e-3);
}

TEST(TrackCsv, RejectsMalformedFiles) {
  const std::string header = "# x_m,y_m,w_tr_right_m,w_tr_left_m\n";
  const std::string good = "0,0,5,5\n5,0,5,5\n5,5,5,5\n";
  struct Case {
    const char* name;
    std::string text;
    std::string message;
  };
  const std::vector<Case> cases{
      {"columns.csv", header + "0,0,5,5\n1,0,5\n", ":3: expected 4 comma-separated numbers"},
      {"text.csv", header + "0,0,5,5\n1,abc,5,5\n", ":3: y_m: expected a number, got 'abc'"},
      {"trailing.csv", header + "0,0,5,5\n1,2x,5,5\n", ":3: y_m: expected a number, got '2x'"},
      {"nan.csv", header + "0,0,5,5\nnan,1,5,5\n", ":3: x_m: expected a finite number, got 'nan'"},
      {"inf.csv", header + "0,0,5,inf\n", ":2: w_tr_left_m: expected a finite number"},
      {"width.csv", header + "0,0,-1,5\n", ":2: w_tr_right_m: expected a track width >= 0"},
      {"empty.csv", "", ": expected at least 3 points of a closed path, got 0 points"},
      {"header_only.csv", header, "got 0 points"},
      {"one.csv", header + "1,1,5,5\n", "got 1 points"},
      {"repeated.csv", header + good + "5,5,5,5\n",
       ":5: expected a point distinct from the previous row"},
      {"empty_field.csv", header + "0,,5,5\n", ":2: y_m: expected a number, got ''"},
  };
  for (const Case& c : cases) {
    const std::string file = testing::WriteTempFile(c.name, c.text);
    const std::string message = ErrorOf([&] { (void)LoadTrackCsv(file); });
    EXPECT_THAT(message, HasSubstr(file)) << c.name;
    EXPECT_THAT(message, HasSubstr(c.message)) << c.name;
  }
  EXPECT_THAT(ErrorOf([] { (void)LoadTrackCsv("/nonexistent/track.csv"); }),
              HasSubstr("/nonexistent/track.csv: expected a readable path CSV file"));
}

// A last row repeating the first closes the loop (path_file.hpp): it is
// dropped, and the track is the one without it.
TEST(TrackCsv, ALastRowRepeatingTheFirstIsDropped) {
  const std::string rows = "0,0,5,5\n50,0,5,5\n50,50,5,5\n0,50,5,5\n";
  const Path plain = LoadTrackCsv(testing::WriteTempFile("plain.csv", rows));
  const Path repeated = LoadTrackCsv(testing::WriteTempFile("closing.csv", rows + "0,0,5,5\n"));
  EXPECT_DOUBLE_EQ(repeated.length(), plain.length());
  EXPECT_DOUBLE_EQ(repeated.Sample(30.0).kappa, plain.Sample(30.0).kappa);
}

// Issue 15 item 9: a cusp of the smoothed line named no file.
TEST(TrackCsv, ErrorsOfTheSmoothedLineNameTheFile) {
  const std::string file =
      testing::WriteTempFile("cusp.csv", "0,0,5,5\n100,0,5,5\n0,1,5,5\n100,2,5,5\n");
  EXPECT_THAT(ErrorOf([&] { (void)LoadTrackCsv(file, {.smoothing = 0.1}); }),
              HasSubstr(file + ": smoothing: expected a smoothed curve without cusps"));
}

// Issue 15 item 8: a leading byte-order mark is accepted; a field's bytes are
// echoed escaped and cut, never raw.
TEST(TrackCsv, AcceptsABomAndEchoesFieldsSafely) {
  const std::string rows = "0,0,5,5\n5,0,5,5\n5,5,5,5\n0,5,5,5\n";
  const Path with_bom =
      LoadTrackCsv(testing::WriteTempFile("bom.csv", "\xEF\xBB\xBF" + rows), {1.0, 0.2});
  const Path without = LoadTrackCsv(testing::WriteTempFile("plain.csv", rows), {1.0, 0.2});
  EXPECT_EQ(with_bom.length(), without.length());
  const std::string esc = ErrorOf(
      [] { (void)LoadTrackCsv(testing::WriteTempFile("esc.csv", "0,0,5,5\n1,\x1b[2J,5,5\n")); });
  EXPECT_THAT(esc, HasSubstr(":2: y_m: expected a number, got '\\x1b[2J'"));
  EXPECT_EQ(esc.find('\x1b'), std::string::npos);
  const std::string cut = ErrorOf([] {
    (void)LoadTrackCsv(testing::WriteTempFile("long.csv", "0,0,5,5," + std::string(1 << 20, 'x')));
  });
  EXPECT_THAT(cut, HasSubstr("got 5 fields '0,0,5,5,xxx"));
  EXPECT_THAT(cut, HasSubstr("\xE2\x80\xA6'"));
  EXPECT_LT(cut.size(), 400u);
}

}  // namespace
}  // namespace fmpc::geometry
