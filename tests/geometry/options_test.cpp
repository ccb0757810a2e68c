// Options structs: each field named once with doc and unit, Validate names
// the bad field, the factories build what the options describe.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "fmpc/geometry/options.hpp"
#include "geometry_test_util.hpp"

namespace fmpc::geometry {
namespace {

using testing::ErrorOf;
using ::testing::HasSubstr;
using testing::kPi;

/// Records every key a VisitFields names, with its spec (a read-only visitor).
struct Recorder {
  std::vector<std::string> keys;
  std::vector<std::string> numeric_without_unit;
  std::vector<std::string> without_doc;
  void Note(const char* key, const FieldSpec& spec, bool numeric) {
    keys.emplace_back(key);
    if (std::string(spec.doc).empty()) without_doc.emplace_back(key);
    if (numeric && std::string(spec.unit).empty()) numeric_without_unit.emplace_back(key);
  }
  void Field(const char* key, const double&, const FieldSpec& spec) { Note(key, spec, true); }
  void Field(const char* key, const int&, const FieldSpec& spec) { Note(key, spec, true); }
  void Field(const char* key, const bool&, const FieldSpec& spec) { Note(key, spec, false); }
  void Field(const char* key, const std::string&, const FieldSpec& spec) { Note(key, spec, false); }
  void Field(const char* key, const std::vector<double>&, const FieldSpec& spec) {
    Note(key, spec, true);
  }
  template <class E>
  void Choice(const char* key, const E& value, std::span<const ChoiceName<E>> names,
              const FieldSpec& spec) {
    Note(key, spec, false);
    EXPECT_STRNE(ChoiceToName(value, names), "?") << key;
  }
  template <class T>
  void Section(const char* key, const T&) {
    keys.emplace_back(key);
  }
  template <class T>
  void List(const char* key, const std::vector<T>&, const FieldSpec& spec) {
    Note(key, spec, false);
  }
};

template <class T>
void ExpectWellListed(const T& options, std::size_t expected_fields) {
  Recorder r;
  fmpc::VisitFields(options, r);
  EXPECT_EQ(r.keys.size(), expected_fields);
  EXPECT_EQ(std::set<std::string>(r.keys.begin(), r.keys.end()).size(), r.keys.size())
      << "a key is named twice";
  EXPECT_THAT(r.without_doc, ::testing::IsEmpty());
  EXPECT_THAT(r.numeric_without_unit, ::testing::IsEmpty());
}

TEST(GeometryOptions, EachFieldNamedOnceWithDocAndUnit) {
  ExpectWellListed(SegmentOptions{}, 7);
  ExpectWellListed(PathOptions{}, 14);
  ExpectWellListed(SpeedOptions{}, 20);
}

TEST(GeometryOptions, BuildsSegmentPaths) {
  PathOptions o;
  o.x0 = 1.0;
  o.y0 = 2.0;
  o.psi0_deg = 90.0;
  o.segments = {
      {.type = SegmentType::kLine, .length = 20.0},
      {.type = SegmentType::kArc, .radius = -25.0, .angle_deg = 90.0},
      {.type = SegmentType::kClothoid, .length = 10.0, .kappa_start = -0.04, .kappa_end = 0.0},
      {.type = SegmentType::kArc, .length = 5.0, .curvature = 0.1}};
  o.width_left = 3.0;
  o.width_right = 2.5;
  const Path path = BuildPath(o);
  EXPECT_NEAR(path.length(), 20.0 + 25.0 * kPi / 2 + 10.0 + 5.0, 1e-12);
  EXPECT_NEAR(path.Sample(0.0).psi, kPi / 2, 1e-15);
  EXPECT_NEAR(path.Sample(20.0).x, 1.0, 1e-12);
  EXPECT_NEAR(path.Sample(20.0).y, 22.0, 1e-12);
  EXPECT_NEAR(path.Sample(30.0).kappa, -0.04, 1e-12);  // radius −25: turns right
  EXPECT_NEAR(path.Sample(20.0 + 25.0 * kPi / 2).psi, 0.0, 1e-12);
  EXPECT_NEAR(path.Sample(path.length() - 1.0).kappa, 0.1, 1e-12);
  EXPECT_EQ(path.corridor().width_left(7.0), 3.0);
  EXPECT_EQ(path.corridor().width_right(70.0), 2.5);
  o.width_left = 0.0;  // 0: unbounded on that side
  const Path one_sided = BuildPath(o);
  for (const double s : {-1.0, 0.0, 0.3, 7.0, 70.0}) {
    EXPECT_EQ(one_sided.corridor().width_left(s), INFINITY) << s;
    EXPECT_EQ(one_sided.corridor().width_right(s), 2.5) << s;
  }
  o.width_right = 0.0;
  EXPECT_FALSE(BuildPath(o).corridor().bounded());
}

TEST(GeometryOptions, BuildsWaypointAndTrackPaths) {
  PathOptions w;
  w.type = PathType::kWaypoints;
  w.closed = true;
  for (int i = 0; i < 40; ++i) {
    w.x.push_back(20.0 * std::cos(2 * kPi * i / 40));
    w.y.push_back(20.0 * std::sin(2 * kPi * i / 40));
  }
  const Path circle = BuildPath(w);
  EXPECT_TRUE(circle.closed());
  EXPECT_NEAR(circle.Sample(3.0).kappa, 0.05, 1e-4);

  PathOptions t;
  t.type = PathType::kTrack;
  t.file = fmpc::testing::SourceFile("tracks/Monza.csv");
  t.sample_spacing = 0.25;
  const Path monza = BuildPath(t);
  EXPECT_TRUE(monza.closed());
  EXPECT_NEAR(monza.length(), testing::Track("Monza").length(), 1e-6);
  EXPECT_TRUE(monza.corridor().bounded());
  EXPECT_GT(monza.corridor().width_left(100.0), 3.0);
}

// Validate() does the cross-field checks; CheckOptions (the one checker) the
// listing's ranges, then Validate().
TEST(GeometryOptions, ValidateNamesTheField) {
  const auto segment_error = [](SegmentOptions s) { return ErrorOf([&] { s.Validate(); }); };
  const auto segment_check = [](SegmentOptions s) { return ErrorOf([&] { CheckOptions(s); }); };
  EXPECT_THAT(segment_error({.type = SegmentType::kLine}),
              HasSubstr("length: expected a finite length [m] > 0, got 0"));
  EXPECT_THAT(segment_error({.type = SegmentType::kLine, .length = 3, .radius = 5}),
              HasSubstr("radius: expected 0 (not used by type 'line'), got 5"));
  EXPECT_THAT(segment_error({.type = SegmentType::kArc, .length = 3}),
              HasSubstr("radius: expected exactly one of radius and curvature"));
  EXPECT_THAT(segment_error({.type = SegmentType::kArc, .length = 3, .radius = 5, .curvature = 1}),
              HasSubstr("curvature: expected exactly one of radius and curvature"));
  EXPECT_THAT(segment_error({.type = SegmentType::kArc, .length = 3, .radius = 5, .angle_deg = 9}),
              HasSubstr("angle_deg: expected exactly one of length and angle_deg"));
  EXPECT_THAT(segment_error({.type = SegmentType::kArc, .radius = 5}),
              HasSubstr("length: expected exactly one of length and angle_deg"));
  EXPECT_THAT(segment_error({.type = SegmentType::kClothoid, .length = 3, .curvature = 1}),
              HasSubstr("curvature: expected 0 (not used by type 'clothoid')"));
  EXPECT_THAT(segment_check({.type = SegmentType::kClothoid, .length = std::nan("")}),
              HasSubstr("length: expected a number in [0, 1e+05] [m], got nan"));
  EXPECT_THAT(segment_check({.type = SegmentType::kArc, .radius = 5, .angle_deg = -9}),
              HasSubstr("angle_deg: expected a number in [0, 3600] [deg], got -9"));

  const auto path_error = [](const PathOptions& p) { return ErrorOf([&] { p.Validate(); }); };
  const auto path_check = [](const PathOptions& p) { return ErrorOf([&] { CheckOptions(p); }); };
  PathOptions p;
  EXPECT_THAT(path_error(p), HasSubstr("segments: expected at least one segment"));
  p.segments = {{.type = SegmentType::kLine, .length = 5}, {.type = SegmentType::kArc}};
  EXPECT_THAT(path_error(p), HasSubstr("segments.1.radius: expected exactly one of"));
  p.segments.pop_back();
  p.x = {1.0, 2.0};
  EXPECT_THAT(path_error(p), HasSubstr("x: expected no waypoints for type 'segments', got 2"));
  p.x.clear();
  p.smoothing = 3.0;
  EXPECT_THAT(path_error(p), HasSubstr("smoothing: expected 0 (not used by type 'segments')"));
  p.smoothing = 0.0;
  p.sample_spacing = 50.0;
  EXPECT_THAT(path_check(p), HasSubstr("sample_spacing: expected a number in [0.001, 10] [m]"));
  p.sample_spacing = 0.1;
  p.projection_window = 0.0;
  EXPECT_THAT(path_check(p), HasSubstr("projection_window"));
  p.projection_window = 5.0;
  p.width_left = -1.0;
  EXPECT_THAT(path_check(p), HasSubstr("width_left"));
  p.width_left = 0.0;
  p.segments.push_back({.type = SegmentType::kArc, .length = 3});
  EXPECT_THAT(path_check(p), HasSubstr("segments.1: radius: expected exactly one of"));

  PathOptions w{.type = PathType::kWaypoints};
  w.x = {0, 1, 2};
  w.y = {0, 1};
  EXPECT_THAT(path_error(w), HasSubstr("y: expected 3 values (as many as x), got 2"));
  w.y = {0, 1, 0};
  w.psi0_deg = 10.0;
  EXPECT_THAT(path_error(w), HasSubstr("psi0_deg: expected 0 (not used by type 'waypoints')"));
  w.psi0_deg = 0.0;
  w.closed = true;
  w.x.pop_back();
  w.y.pop_back();
  EXPECT_THAT(path_error(w), HasSubstr("x: expected at least 3 waypoints for a closed path"));

  PathOptions t{.type = PathType::kTrack};
  EXPECT_THAT(path_error(t), HasSubstr("file: expected a path file for type 'track'"));
  // A waypoint file replaces x and y; segments take no file.
  PathOptions wf{.type = PathType::kWaypoints, .x = {0, 1}, .y = {0, 1}, .file = "w.csv"};
  EXPECT_THAT(path_error(wf), HasSubstr("x: expected no waypoints besides a file for type"));
  EXPECT_THAT(path_error({.file = "w.csv"}),
              HasSubstr("file: expected no file for type 'segments'"));
  EXPECT_THAT(
      ErrorOf([] { (void)BuildPath({.type = PathType::kTrack, .file = "/no/such/track.csv"}); }),
      HasSubstr("/no/such/track.csv: expected a readable path CSV file"));

  const auto speed_error = [](const SpeedOptions& s) { return ErrorOf([&] { s.Validate(); }); };
  const auto speed_check = [](const SpeedOptions& s) { return ErrorOf([&] { CheckOptions(s); }); };
  EXPECT_THAT(speed_error({.type = SpeedType::kRamp, .s0 = 10.0, .s1 = 10.0}),
              HasSubstr("s1: expected a ramp end station > s0 = 10 m, got 10"));
  EXPECT_THAT(speed_error({.type = SpeedType::kRampTime, .v0 = 5, .v1 = 10, .accel = -1}),
              HasSubstr("accel: expected an acceleration > 0"));
  EXPECT_THAT(speed_error({.type = SpeedType::kRampTime, .v0 = 0.0}), HasSubstr("v0"));
  EXPECT_THAT(speed_error({.type = SpeedType::kSine, .v0 = 5, .amplitude = 6}),
              HasSubstr("amplitude: expected an amplitude in [0, v0 = 5] m/s"));
  EXPECT_THAT(speed_error({.type = SpeedType::kTable, .table_s = {0, 1}, .table_v = {1}}),
              HasSubstr("table_v: expected 2 speeds (as many as table_s), got 1"));
  EXPECT_THAT(speed_error({.type = SpeedType::kTable, .table_s = {0, 2, 1}, .table_v = {1, 1, 1}}),
              HasSubstr("table_s[2]: expected finite, strictly increasing stations"));
  EXPECT_THAT(speed_check({.type = SpeedType::kCurvature, .ax_min = 0.5}),
              HasSubstr("ax_min: expected a number in [-100, -0.01] [m/s^2], got 0.5"));
  EXPECT_THAT(speed_check({.type = SpeedType::kCurvature, .ay_max = 0.0}), HasSubstr("ay_max"));
  EXPECT_THAT(speed_check({.v0 = -1.0}),
              HasSubstr("v0: expected a number in [0, 200] [m/s], got -1"));
  EXPECT_THAT(speed_check({.sample_spacing = 0.0}), HasSubstr("sample_spacing"));
  EXPECT_THAT(speed_check({.type = SpeedType::kRamp, .s0 = 10.0, .s1 = 10.0}),
              HasSubstr("s1: expected a ramp end station > s0"));
  EXPECT_EQ(speed_error(SpeedOptions{}), "no error");
  EXPECT_EQ(speed_check(SpeedOptions{}), "no error");
  // Curvature bounded (issue 15 item 9): a tiny radius names radius, not a node.
  SegmentOptions tiny{.type = SegmentType::kArc, .length = 3, .radius = 1e-9};
  EXPECT_THAT(ErrorOf([&] { tiny.Validate(); }),
              HasSubstr("radius: expected an arc radius with |radius| >= 0.1 m, got 1e-09"));
}

}  // namespace
}  // namespace fmpc::geometry
