// Path files (`path.file`): waypoint and track CSV, GPX tracks and
// CommonRoad-style lanelets, read into points and built into a Path through
// the waypoint smoothing spline (BuildWaypointPath). Formats and the choices
// made (header and open/closed detection, units, the GPX projection):
// docs/geometry.md §3.
#pragma once

#include <string>
#include <vector>

#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/path.hpp"

namespace fmpc::geometry {

/// The points of a path file in a local frame [m], in driving order.
struct PathPoints {
  std::vector<double> x, y;  ///< [m] east / x, north / y
  /// [m] distance from each point to the left / right boundary; both empty
  /// when the file gives no widths.
  std::vector<double> width_left, width_right;
  std::vector<int> line;  ///< the file's line of each point (CSV row, XML element)
  /// The ends meet: the last point repeated the first (then dropped), or the
  /// gap between them is at most kEndsMeetChords median chords and at most
  /// kEndsMeetFraction of the open polygon's length.
  bool ends_meet = false;
};

/// Ends closer than this many median point spacings meet (a recorded loop).
inline constexpr double kEndsMeetChords = 2.0;
/// ...and closer than this fraction of the open polygon's length.
inline constexpr double kEndsMeetFraction = 0.25;

/// Reads a CSV path file: comma-separated columns in metres; blank lines and
/// lines starting with '#' are skipped. The first other line is a header when
/// none of its fields is a number; a header names the columns (x or x_m, y or
/// y_m; optional width or width_m, the full corridor width centred on the
/// line; or w_tr_right_m and w_tr_left_m / width_right and width_left; other
/// names are ignored). Without a header the columns are x,y / x,y,width /
/// x,y,w_tr_right_m,w_tr_left_m (the TUMFTM race-track format) by their number.
/// Every row has the first row's number of fields. Throws InputError
/// "file:line: column: expected ..., got ..." (kMaxInputFileBytes, kMaxWaypoints).
[[nodiscard]] PathPoints ReadPathCsv(const std::string& file);

/// Largest distance of a GPX point from the first [m]: the tangent plane is
/// exact to d³ / (6 R²) ≈ 0.5 m there (a longer ride is split into files).
inline constexpr double kMaxGpxDistance = 50e3;

/// Reads a GPX 1.0/1.1 file: every `trk/trkseg/trkpt` (else every
/// `rte/rtept`) in document order, `lat` and `lon` in degrees on the WGS-84
/// ellipsoid (height 0, `ele` ignored), mapped to the local east-north plane
/// tangent to the ellipsoid at the first point (geodetic -> ECEF -> ENU, up
/// dropped): horizontal distances are exact to about d³ / (6 R²) (4 µm at
/// 1 km, 4 mm at 10 km from the first point); a point farther than
/// kMaxGpxDistance is refused. Throws InputError naming the file, line and
/// element.
[[nodiscard]] PathPoints ReadGpx(const std::string& file);

/// Reads a CommonRoad-style XML file: the chain of `lanelet` elements that
/// starts at the first lanelet and follows each one's first `successor ref`
/// (unreached lanelets are ignored; a chain that returns to its start is
/// closed). A lanelet's centre line is the mean of its `leftBound` and
/// `rightBound` points (`point/x`, `point/y` in metres; both bounds with as
/// many points); the widths are the distances to the bounds. A successor's
/// first point, when it repeats the last one, is dropped. Throws InputError
/// naming the file, line and element.
[[nodiscard]] PathPoints ReadLanelets(const std::string& file);

/// By extension (case-insensitive): .csv ReadPathCsv, .gpx ReadGpx, .xml
/// ReadLanelets; any other is an InputError.
[[nodiscard]] PathPoints ReadPathFile(const std::string& file);

/// Options of LoadPathFile.
struct PathFileOptions {
  bool closed = false;               ///< closed path; false: closed when the file's ends meet
  double smoothing = 0.0;            ///< [m] smoothing length ℓ of BuildWaypointPath
  double spacing = kDefaultSpacing;  ///< [m] node spacing of the path table
  double width_left = 0.0;           ///< [m] corridor when the file has no widths (0: unbounded)
  double width_right = 0.0;          ///< [m] corridor when the file has no widths (0: unbounded)
};

/// ReadPathFile, then the smoothing spline through the points (closed when
/// `options.closed` or the ends meet) with the file's corridor (each raw point
/// projected onto the smoothed line; the boundaries lie width_left /
/// width_right from the raw point), or the constant one of the options.
/// Throws InputError naming the file (and line) for the file's errors and
/// the spline's (e.g. a cusp); "width_left" when the file has widths and the
/// options set them too.
[[nodiscard]] Path LoadPathFile(const std::string& file, const PathFileOptions& options);

}  // namespace fmpc::geometry
