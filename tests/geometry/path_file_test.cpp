// Path files (path_file.hpp) against hand-computed paths: a circle given as
// GPX latitude/longitude is a circle in the local east-north frame, x,y CSV
// files with and without a header, open and closed, and a lanelet chain's
// centre line; every error names the file and line.
#include "fmpc/geometry/path_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "geometry_test_util.hpp"

namespace fmpc::geometry {
namespace {

using testing::ErrorOf;
using ::testing::HasSubstr;
using testing::kPi;
using testing::WriteTempFile;

/// `v` with 12 decimals (micrometres in metres, 1e-12 degrees ≈ 0.1 µm).
std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.12f", v);
  return buf;
}

// ---------------------------------------------------------------- GPX

/// A point given in the east-north-up frame at (lat0, lon0) [rad], as WGS-84
/// latitude/longitude [deg]: ENU -> ECEF by the rotation, then ECEF ->
/// geodetic by fixed-point iteration on the latitude (Heiskanen & Moritz
/// 5-3); the test's own inverse, not the reader's forward map.
struct LatLon {
  double lat_deg, lon_deg;
};
LatLon FromEnu(double east, double north, double lat0, double lon0) {
  const double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2.0 - f);
  const double n0 = a / std::sqrt(1.0 - e2 * std::sin(lat0) * std::sin(lat0));
  const double x0 = n0 * std::cos(lat0) * std::cos(lon0);
  const double y0 = n0 * std::cos(lat0) * std::sin(lon0);
  const double z0 = n0 * (1.0 - e2) * std::sin(lat0);
  const double x = x0 - std::sin(lon0) * east - std::sin(lat0) * std::cos(lon0) * north;
  const double y = y0 + std::cos(lon0) * east - std::sin(lat0) * std::sin(lon0) * north;
  const double z = z0 + std::cos(lat0) * north;
  const double p = std::hypot(x, y);
  double lat = std::atan2(z, p * (1.0 - e2));
  for (int i = 0; i < 10; ++i) {
    const double n = a / std::sqrt(1.0 - e2 * std::sin(lat) * std::sin(lat));
    const double h = p / std::cos(lat) - n;
    lat = std::atan2(z, p * (1.0 - e2 * n / (n + h)));
  }
  return {lat * 180.0 / kPi, std::atan2(y, x) * 180.0 / kPi};
}

/// A GPX track of `n` points on the circle of `radius` [m] through the first
/// point (centre `radius` north of it), counter-clockwise, at (48.1°, 11.6°).
std::string CircleGpx(double radius, int n, bool repeat_first) {
  const double lat0 = 48.1 * kPi / 180.0, lon0 = 11.6 * kPi / 180.0;
  std::string gpx =
      "<?xml version=\"1.0\"?>\n<gpx version=\"1.1\" creator=\"test\">\n<trk><trkseg>\n";
  for (int i = 0; i <= n; ++i) {
    if (i == n && !repeat_first) break;
    const double t = 2.0 * kPi * (i % n) / n;
    const LatLon p = FromEnu(radius * std::sin(t), radius * (1.0 - std::cos(t)), lat0, lon0);
    gpx += "<trkpt lat=\"" + Num(p.lat_deg) + "\" lon=\"" + Num(p.lon_deg) +
           "\"><ele>520</ele></trkpt>\n";
  }
  return gpx + "</trkseg></trk>\n</gpx>\n";
}

TEST(Gpx, ACircleOfLatitudesAndLongitudesIsACircleInEnuWithin1cm) {
  const double radius = 1000.0;  // 2 km across: every point within 2 km of the origin
  for (const bool repeat : {false, true}) {
    const std::string file = WriteTempFile("circle.gpx", CircleGpx(radius, 720, repeat));
    const Path path = LoadPathFile(file, {.spacing = 1.0});
    EXPECT_TRUE(path.closed()) << "ends meet (repeat " << repeat << ")";
    EXPECT_NEAR(path.length(), 2.0 * kPi * radius, 0.01);
    double worst_r = 0.0, worst_kappa = 0.0;
    for (double s = 0.0; s < path.length(); s += 1.0) {
      const PathSample p = path.Sample(s);
      worst_r = std::max(worst_r, std::abs(std::hypot(p.x, p.y - radius) - radius));
      worst_kappa = std::max(worst_kappa, std::abs(p.kappa - 1.0 / radius));
    }
    EXPECT_LT(worst_r, 0.01) << "radius within 1 cm";
    EXPECT_LT(worst_kappa, 1e-6) << "curvature 1/R within 0.1 %";
    const PathSample start = path.Sample(0.0);
    EXPECT_NEAR(start.x, 0.0, 0.01);  // the first point is the origin, heading east
    EXPECT_NEAR(start.y, 0.0, 0.01);
  }
}

TEST(Gpx, AnOpenTrackAndARoute) {
  // 1 km due north along a meridian: an open straight line of 1 km.
  const double lat0 = -33.9 * kPi / 180.0, lon0 = 151.2 * kPi / 180.0;
  std::string track = "<gpx><trk><trkseg>", route = "<gpx><rte>";
  for (int i = 0; i <= 10; ++i) {
    const LatLon p = FromEnu(0.0, 100.0 * i, lat0, lon0);
    track += "<trkpt lat=\"" + Num(p.lat_deg) + "\" lon=\"" + Num(p.lon_deg) + "\"/>";
    route += "<rtept lat=\"" + Num(p.lat_deg) + "\" lon=\"" + Num(p.lon_deg) + "\"/>";
  }
  for (const std::string& text : {track + "</trkseg></trk></gpx>", route + "</rte></gpx>"}) {
    const Path path = LoadPathFile(WriteTempFile("line.gpx", text), {});
    EXPECT_FALSE(path.closed());
    EXPECT_NEAR(path.length(), 1000.0, 0.01);
    EXPECT_NEAR(path.Sample(500.0).psi, kPi / 2, 1e-6);  // north
    EXPECT_NEAR(path.Sample(500.0).x, 0.0, 0.01);
  }
}

// ---------------------------------------------------------------- CSV

TEST(PathCsv, OpenXyWithAndWithoutHeaderIsTheStraightLine) {
  for (const std::string header : {"", "x,y\n", "# a comment\nX , Y\n", "y,x\n"}) {
    const bool swapped = header == "y,x\n";
    const std::string file = WriteTempFile("line.csv", header + "0,0\n10,0\n20,0\n30,0\n");
    const Path path = LoadPathFile(file, {.width_left = 2.0, .width_right = 3.0});
    EXPECT_FALSE(path.closed()) << header;
    EXPECT_NEAR(path.length(), 30.0, 1e-9) << header;
    EXPECT_NEAR(path.Sample(15.0).psi, swapped ? kPi / 2 : 0.0, 1e-9) << header;
    EXPECT_NEAR(path.Sample(15.0).kappa, 0.0, 1e-9) << header;
    EXPECT_DOUBLE_EQ(path.corridor().width_left(10.0), 2.0);
    EXPECT_DOUBLE_EQ(path.corridor().width_right(10.0), 3.0);
  }
}

TEST(PathCsv, ClosedXyAndWidthColumns) {
  const double radius = 50.0;
  std::string no_header, with_width = "x_m,width,y_m,comment\n";
  for (int i = 0; i < 72; ++i) {
    const double t = 2.0 * kPi * i / 72;
    const double x = radius * std::cos(t), y = radius * std::sin(t);
    no_header += Num(x) + "," + Num(y) + "\n";
    with_width += Num(x) + ",8," + Num(y) + ",text\n";
  }
  for (const std::string& text :
       {no_header, with_width, no_header + Num(radius) + "," + Num(0.0) + "\n"}) {
    const Path path = LoadPathFile(WriteTempFile("circle.csv", text), {});
    EXPECT_TRUE(path.closed());
    double worst = 0.0;
    for (double s = 0.0; s < path.length(); s += 0.5) {
      const PathSample p = path.Sample(s);
      worst = std::max(worst, std::abs(std::hypot(p.x, p.y) - radius));
      EXPECT_NEAR(p.kappa, 1.0 / radius, 1e-5);
    }
    EXPECT_LT(worst, 1e-3);
  }
  const Path wide = LoadPathFile(WriteTempFile("wide.csv", with_width), {});
  EXPECT_NEAR(wide.corridor().width_left(30.0), 4.0, 1e-3) << "width is the full width, centred";
  EXPECT_NEAR(wide.corridor().width_right(30.0), 4.0, 1e-3);
  EXPECT_THAT(ErrorOf([&] {
                (void)LoadPathFile(WriteTempFile("wide.csv", with_width), {.width_left = 1.0});
              }),
              HasSubstr("width_left: expected 0 (the corridor comes from the widths in"));
}

TEST(PathCsv, AnOpenUTurnStaysOpen) {
  // Ends 20 m apart, chords of 10 m: the ends do not meet.
  const std::string file = WriteTempFile("u.csv", "0,0\n10,0\n20,0\n20,10\n20,20\n10,20\n0,20\n");
  EXPECT_FALSE(LoadPathFile(file, {}).closed());
  EXPECT_TRUE(LoadPathFile(file, {.closed = true}).closed());
}

// ---------------------------------------------------------------- lanelets

/// A lanelet whose bounds are arcs of radius 52 (left) and 48 (right) about
/// the origin from angle a0 to a1 [rad], `n` points each: centre radius 50.
std::string ArcLanelet(const char* id, const char* successor, double a0, double a1, int n) {
  std::string left = "<leftBound>", right = "<rightBound>";
  for (int i = 0; i < n; ++i) {
    const double a = a0 + (a1 - a0) * i / (n - 1);
    left +=
        "<point><x>" + Num(52 * std::cos(a)) + "</x><y>" + Num(52 * std::sin(a)) + "</y></point>\n";
    right +=
        "<point><x>" + Num(48 * std::cos(a)) + "</x><y>" + Num(48 * std::sin(a)) + "</y></point>\n";
  }
  std::string l = std::string("<lanelet id=\"") + id + "\">\n" + left + "</leftBound>\n" + right +
                  "</rightBound>\n";
  if (successor != nullptr) l += std::string("<successor ref=\"") + successor + "\"/>\n";
  return l + "</lanelet>\n";
}

TEST(Lanelets, APairGivesTheCentreLine) {
  // Listed in file order 1, 2; lanelet 9 is not on the chain.
  const std::string text = "<?xml version=\"1.0\"?>\n<commonRoad>\n" +
                           ArcLanelet("1", "2", 0.0, kPi / 2, 16) +
                           ArcLanelet("9", nullptr, 3.0, 3.5, 3) +
                           ArcLanelet("2", nullptr, kPi / 2, kPi, 16) + "</commonRoad>\n";
  const Path path = LoadPathFile(WriteTempFile("pair.xml", text), {});
  EXPECT_FALSE(path.closed());
  EXPECT_NEAR(path.length(), kPi * 50.0, 0.01);
  for (double s = 0.0; s <= path.length(); s += 1.0) {
    const PathSample p = path.Sample(s);
    EXPECT_NEAR(std::hypot(p.x, p.y), 50.0, 2e-3) << s;
    EXPECT_NEAR(path.corridor().width_left(s), 2.0, 2e-3) << s;
    EXPECT_NEAR(path.corridor().width_right(s), 2.0, 2e-3) << s;
  }
  EXPECT_NEAR(path.Sample(0.5 * path.length()).kappa, 1.0 / 50.0, 1e-4);
}

TEST(Lanelets, AChainBackToItsStartIsClosed) {
  const std::string text = "<commonRoad>" + ArcLanelet("a", "b", 0.0, kPi, 24) +
                           ArcLanelet("b", "a", kPi, 2 * kPi, 24) + "</commonRoad>";
  const Path path = LoadPathFile(WriteTempFile("ring.xml", text), {});
  EXPECT_TRUE(path.closed());
  EXPECT_NEAR(path.length(), 2.0 * kPi * 50.0, 0.01);
}

// ---------------------------------------------------------------- errors

TEST(PathFile, ErrorsNameTheFileAndLine) {
  struct Case {
    const char* name;
    std::string text;
    std::string message;
  };
  const std::string gpx = "<gpx>\n<trk>\n<trkseg>\n<trkpt lat=\"1\" lon=\"2\"/>\n";
  const std::string two =
      "<leftBound><point><x>0</x><y>2</y></point><point><x>9</x><y>2</y>"
      "</point></leftBound>\n";
  const std::vector<Case> cases{
      {"text.csv", "x,y\n0,0\n1,abc\n", ":3: y: expected a number, got 'abc'"},
      {"fields.csv", "0,0\n1,1,1\n", ":2: expected 2 comma-separated numbers x,y, got 3 fields"},
      {"five.csv", "0,0,1,1,1\n", ":1: expected 2, 3 or 4 comma-separated numbers"},
      {"header.csv", "lat,lon\n1,2\n", ":1: expected a header naming columns x and y"},
      {"half.csv", "x,y,w_tr_left_m\n1,2,3\n", ":1: expected widths as one 'width' column"},
      {"twice.csv", "x,y,X\n1,2,3\n", ":1: expected each column named once, got a second 'X'"},
      {"width.csv", "0,0,1\n1,0,-1\n", ":2: width: expected a track width >= 0"},
      {"repeat.csv", "0,0\n1,1\n1,1\n", ":3: expected a point distinct from the previous row"},
      {"one.csv", "x,y\n1,1\n", ": expected at least 2 points, got 1 points"},
      {"xml.gpx", gpx + "</trkseg>\n", ":2: expected well-formed XML"},
      {"lat.gpx", gpx + "<trkpt lat=\"91\" lon=\"2\"/>\n</trkseg></trk></gpx>",
       ":5: trkpt.lat: expected a latitude in [-90, 90] degrees, got 91"},
      {"lon.gpx", gpx + "<trkpt lat=\"1\" lon=\"east\"/>\n</trkseg></trk></gpx>",
       ":5: trkpt.lon: expected a finite number, got 'east'"},
      {"nolon.gpx", gpx + "<trkpt lat=\"1\"/>\n</trkseg></trk></gpx>",
       ":5: trkpt.lon: expected an attribute, got none"},
      // 1° of latitude (111 km) from the first point: beyond kMaxGpxDistance
      {"far.gpx", gpx + "<trkpt lat=\"2\" lon=\"2\"/>\n</trkseg></trk></gpx>",
       ":5: trkpt: expected a point within 50 km of the first (the local east-north frame's "
       "range), got 110."},
      {"root.gpx", "<kml/>", ":1: expected a <gpx> root element, got <kml>"},
      {"empty.gpx", "<gpx>\n</gpx>", ": expected at least 2 points, got 0 points"},
      {"none.xml", "<commonRoad>\n</commonRoad>", ":1: expected <lanelet> elements"},
      {"count.xml",
       "<commonRoad>\n<lanelet id=\"1\">\n" + two +
           "<rightBound><point><x>0</x><y>-2</y></point></rightBound>\n</lanelet></commonRoad>",
       ":4: rightBound: expected at least 2 <point> elements, got 1"},
      {"bound.xml", "<commonRoad>\n<lanelet id=\"1\">\n" + two + "</lanelet></commonRoad>",
       ":2: lanelet: expected a <rightBound> element, got none"},
      {"x.xml",
       "<commonRoad>\n<lanelet id=\"1\">\n" + two +
           "<rightBound><point><x>0</x><y>-2</y></point>\n<point><x>q</x><y>-2</y></point>"
           "</rightBound>\n</lanelet></commonRoad>",
       ":5: point.x: expected a finite number, got 'q'"},
      {"loop.xml",
       "<commonRoad>\n" + ArcLanelet("1", "2", 0.0, 1.0, 3) + ArcLanelet("2", "3", 1.0, 2.0, 3) +
           ArcLanelet("3", "2", 2.0, 3.0, 3) + "</commonRoad>",
       // 11 lines a lanelet from line 2: the third one's successor is on line 33
       ":33: successor.ref: expected a chain that returns to its first lanelet or ends"},
      {"path.kml", "", ": expected a path file named .csv, .gpx or .xml (lanelets), got '.kml'"},
  };
  for (const Case& c : cases) {
    const std::string file = WriteTempFile(c.name, c.text);
    const std::string message = ErrorOf([&] { (void)LoadPathFile(file, {}); });
    EXPECT_THAT(message, HasSubstr(file + c.message)) << c.name;
  }
}

}  // namespace
}  // namespace fmpc::geometry
