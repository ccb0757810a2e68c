// Options of the reference path and speed profile (the VisitFields contract
// of fmpc/common/options.hpp) and the factories that build them.
//
//   path:                     # PathOptions
//     type: segments          # segments | waypoints | track
//     psi0_deg: 0
//     segments:
//       - {type: line, length: 50}
//       - {type: clothoid, length: 20, kappa_start: 0, kappa_end: 0.02}
//       - {type: arc, radius: 50, angle_deg: 90}
//   speed:                    # SpeedOptions
//     type: ramp_time
//     v0: 10
//     v1: 20
//     accel: 1.0
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fmpc/common/options.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/path.hpp"
#include "fmpc/geometry/speed_profile.hpp"

namespace fmpc::geometry {

enum class SegmentType { kLine, kArc, kClothoid };
inline constexpr ChoiceName<SegmentType> kSegmentTypeNames[] = {
    {"line", SegmentType::kLine}, {"arc", SegmentType::kArc}, {"clothoid", SegmentType::kClothoid}};

/// One segment of a `segments` path. Fields that do not belong to the type
/// must stay 0 (Validate names them).
struct SegmentOptions {
  SegmentType type = SegmentType::kLine;
  double length = 0.0;       ///< [m] line, clothoid; arc (or angle_deg)
  double radius = 0.0;       ///< [m] arc radius, signed + left (or curvature)
  double curvature = 0.0;    ///< [1/m] arc curvature, signed + left (or radius)
  double angle_deg = 0.0;    ///< [deg] arc turning angle magnitude (or length)
  double kappa_start = 0.0;  ///< [1/m] clothoid start curvature
  double kappa_end = 0.0;    ///< [1/m] clothoid end curvature

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("type", self.type, std::span<const ChoiceName<SegmentType>>(kSegmentTypeNames),
             {.doc = "line | arc | clothoid", .required = true});
    v.Field("length", self.length,
            {.unit = "m",
             .doc = "arc length (arc: or angle_deg); a path has at most 2e6 nodes",
             .min = 0.0,
             .max = kMaxSegmentLength});
    v.Field(
        "radius", self.radius,
        {.unit = "m", .doc = "arc radius, signed, + turns left, |radius| >= 0.1 (or curvature)"});
    v.Field("curvature", self.curvature,
            {.unit = "1/m",
             .doc = "arc curvature, signed, + turns left (or radius)",
             .min = -kMaxSegmentCurvature,
             .max = kMaxSegmentCurvature});
    v.Field("angle_deg", self.angle_deg,
            {.unit = "deg",
             .doc = "arc turning angle magnitude (or length)",
             .min = 0.0,
             .max = 3600.0});
    v.Field("kappa_start", self.kappa_start,
            {.unit = "1/m",
             .doc = "clothoid start curvature, + left",
             .min = -kMaxSegmentCurvature,
             .max = kMaxSegmentCurvature});
    v.Field("kappa_end", self.kappa_end,
            {.unit = "1/m",
             .doc = "clothoid end curvature, + left",
             .min = -kMaxSegmentCurvature,
             .max = kMaxSegmentCurvature});
  }
  /// Throws InputError naming the field: a line/clothoid needs length > 0; an
  /// arc exactly one of radius/curvature (non-zero) and exactly one of
  /// length/angle_deg (> 0); fields of other types must be 0.
  void Validate() const;
  /// The segment this describes (call Validate() first).
  [[nodiscard]] Segment ToSegment() const;
};

enum class PathType { kSegments, kWaypoints, kTrack };
inline constexpr ChoiceName<PathType> kPathTypeNames[] = {{"segments", PathType::kSegments},
                                                          {"waypoints", PathType::kWaypoints},
                                                          {"track", PathType::kTrack}};

struct PathOptions {
  PathType type = PathType::kSegments;
  double x0 = 0.0;        ///< [m] start x (segments)
  double y0 = 0.0;        ///< [m] start y (segments)
  double psi0_deg = 0.0;  ///< [deg] start heading, counter-clockwise from world x (segments)
  std::vector<SegmentOptions> segments{};  ///< segments, in driving order
  std::vector<double> x{};                 ///< [m] waypoint x (waypoints)
  std::vector<double> y{};                 ///< [m] waypoint y (waypoints)
  bool closed = false;     ///< segments/waypoints: closed loop (tracks are always closed)
  double smoothing = 0.0;  ///< [m] smoothing length ℓ (waypoints, track); track 0: default
  std::string file{};      ///< path file (track, waypoints; docs/geometry.md §3)
  double sample_spacing = kDefaultSpacing;  ///< [m] node spacing of the path table
  double projection_window = 5.0;           ///< [m] half-width of the local projection search
  double width_left = 0.0;   ///< [m] corridor to the left (unless the file has widths); 0: none
  double width_right = 0.0;  ///< [m] corridor to the right (unless the file has widths); 0: none

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("type", self.type, std::span<const ChoiceName<PathType>>(kPathTypeNames),
             {.doc = "segments | waypoints | track"});
    v.Field("x0", self.x0, {.unit = "m", .doc = "start x (segments)"});
    v.Field("y0", self.y0, {.unit = "m", .doc = "start y (segments)"});
    v.Field("psi0_deg", self.psi0_deg,
            {.unit = "deg",
             .doc = "start heading, counter-clockwise from x (segments)",
             .min = -360.0,
             .max = 360.0});
    v.List("segments", self.segments,
           {.doc = "line/arc/clothoid pieces in driving order (segments)"});
    v.Field("x", self.x,
            {.unit = "m", .doc = "waypoint x coordinates (waypoints); at most 1e5 points"});
    v.Field("y", self.y, {.unit = "m", .doc = "waypoint y coordinates (waypoints)"});
    v.Field("closed", self.closed,
            {.doc = "closed loop (segments, waypoints; tracks always are; a waypoint file also "
                    "when its ends meet)"});
    v.Field("smoothing", self.smoothing,
            {.unit = "m",
             .doc = "smoothing length of the waypoint/track spline; track 0: default",
             .min = 0.0,
             .max = 1000.0});
    v.Field("file", self.file,
            {.doc = "path file (track, waypoints) by extension: .csv (x,y[,width] or "
                    "x_m,y_m,w_tr_right_m,w_tr_left_m, header optional), .gpx (WGS-84 "
                    "lat/lon to local east-north), .xml (CommonRoad lanelet centre line); "
                    "at most 64 MiB and 1e5 points"});
    v.Field("sample_spacing", self.sample_spacing, kSpacingSpec);
    v.Field("projection_window", self.projection_window,
            {.unit = "m",
             .doc = "half-width of the local projection search",
             .min = 0.01,
             .max = 1000.0});
    v.Field("width_left", self.width_left,
            {.unit = "m",
             .doc = "corridor half-width to the left (unless the path file has widths); 0: none",
             .min = 0.0});
    v.Field("width_right", self.width_right,
            {.unit = "m",
             .doc = "corridor half-width to the right (unless the path file has widths); 0: none",
             .min = 0.0});
  }
  /// Cross-checks (InputError naming the field): the fields of the chosen
  /// type are present and consistent, fields of other types are left unset.
  void Validate() const;
};

/// Checks `options` (CheckOptions) and builds the path (LoadPathFile opens options.file
/// as given: closed for a track, smoothing 0 there meaning kDefaultTrackSmoothing).
/// Throws InputError.
[[nodiscard]] Path BuildPath(const PathOptions& options);

enum class SpeedType { kConstant, kRamp, kRampTime, kSine, kTable, kCurvature };
inline constexpr ChoiceName<SpeedType> kSpeedTypeNames[] = {
    {"constant", SpeedType::kConstant},  {"ramp", SpeedType::kRamp},
    {"ramp_time", SpeedType::kRampTime}, {"sine", SpeedType::kSine},
    {"table", SpeedType::kTable},        {"curvature", SpeedType::kCurvature}};

/// Unit of the table's stations: metres, or fractions of the path length
/// (a lap on a closed path: 0.5 is halfway round).
enum class StationUnit { kMetre, kLap };
inline constexpr ChoiceName<StationUnit> kStationUnitNames[] = {{"m", StationUnit::kMetre},
                                                                {"lap", StationUnit::kLap}};

/// Reference speed v_r(s). Per type:
///   constant   v = v0
///   ramp       v0 → v1 over s ∈ [s0, s1], quintic smoothstep (C², v'' = 0 at both ends)
///   ramp_time  v(t) = v0 until t0, then v0 + accel·(t − t0) until v1, as a function
///              of s: v² = v0² + 2·accel·(s − v0·t0); corners blended over `blend` [m]
///              (C³ in v²/2, so the end speed stays exactly v1)
///   sine       v = v0 + amplitude·sin(2π s / wavelength + phase)
///   table      C² cubic spline through (table_s, table_v): v' = 0 at both ends (open),
///              periodic on a closed path, stations in [0, L] (a last station at L,
///              to 1e-9 L, is s = 0 again: same speed as a station at 0, or it is one);
///              with table_s_unit = lap the stations are fractions of L in [0, 1]
///   curvature  largest v with v ≤ v_max, v²|κ| ≤ ay_max, ax_min ≤ v v' ≤ ax_max
///              (forward–backward pass in v²/2), smoothed over ±smoothing [m]
///              without leaving those limits
/// Closed paths: the profile is periodic with the lap; ramps are rejected;
/// a sine's wavelength is rounded so a whole number of periods fits a lap.
struct SpeedOptions {
  SpeedType type = SpeedType::kConstant;
  double v0 = 10.0;               ///< [m/s] constant speed; ramp start speed; sine mean
  double v1 = 10.0;               ///< [m/s] ramp end speed
  double s0 = 0.0;                ///< [m] ramp start station
  double s1 = 100.0;              ///< [m] ramp end station
  double accel = 1.0;             ///< [m/s²] ramp_time acceleration (< 0: deceleration)
  double t0 = 0.0;                ///< [s] ramp_time start time
  double blend = 5.0;             ///< [m] ramp_time corner blend length
  double amplitude = 0.0;         ///< [m/s] sine amplitude
  double wavelength = 100.0;      ///< [m] sine wavelength
  double phase_deg = 0.0;         ///< [deg] sine phase
  std::vector<double> table_s{};  ///< [m] table stations, strictly increasing
  StationUnit table_s_unit = StationUnit::kMetre;  ///< metres, or fractions of the path length
  std::vector<double> table_v{};                   ///< [m/s] table speeds
  double ay_max = 6.0;          ///< [m/s²] curvature: lateral acceleration limit
  double ax_max = 3.0;          ///< [m/s²] curvature: acceleration limit
  double ax_min = -6.0;         ///< [m/s²] curvature: braking limit (negative)
  double v_max = 30.0;          ///< [m/s] curvature: speed cap
  double smoothing = 10.0;      ///< [m] curvature: smoothing half-width
  double sample_spacing = 0.5;  ///< [m] node spacing of the speed table

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("type", self.type, std::span<const ChoiceName<SpeedType>>(kSpeedTypeNames),
             {.doc = "constant | ramp | ramp_time | sine | table | curvature"});
    v.Field("v0", self.v0,
            {.unit = "m/s",
             .doc = "constant speed; ramp start speed; sine mean",
             .min = 0.0,
             .max = 200.0});
    v.Field("v1", self.v1, {.unit = "m/s", .doc = "ramp end speed", .min = 0.0, .max = 200.0});
    v.Field("s0", self.s0, {.unit = "m", .doc = "ramp start station"});
    v.Field("s1", self.s1, {.unit = "m", .doc = "ramp end station"});
    v.Field("accel", self.accel,
            {.unit = "m/s^2",
             .doc = "ramp_time acceleration (negative: deceleration)",
             .min = -50.0,
             .max = 50.0});
    v.Field("t0", self.t0, {.unit = "s", .doc = "ramp_time start time", .min = 0.0});
    v.Field("blend", self.blend,
            {.unit = "m", .doc = "ramp_time corner blend length", .min = 0.01, .max = 1e4});
    v.Field("amplitude", self.amplitude, {.unit = "m/s", .doc = "sine amplitude", .min = 0.0});
    v.Field("wavelength", self.wavelength,
            {.unit = "m", .doc = "sine wavelength", .min = 0.1, .max = 1e6});
    v.Field("phase_deg", self.phase_deg,
            {.unit = "deg", .doc = "sine phase", .min = -360.0, .max = 360.0});
    v.Field("table_s", self.table_s, {.unit = "m", .doc = "table stations, strictly increasing"});
    v.Choice("table_s_unit", self.table_s_unit,
             std::span<const ChoiceName<StationUnit>>(kStationUnitNames),
             {.doc = "unit of table_s: m | lap (fractions of the path length, in [0, 1])"});
    v.Field("table_v", self.table_v, {.unit = "m/s", .doc = "table speeds", .min = 0.0});
    v.Field("ay_max", self.ay_max,
            {.unit = "m/s^2",
             .doc = "curvature: lateral acceleration limit",
             .min = 0.01,
             .max = 100.0});
    v.Field("ax_max", self.ax_max,
            {.unit = "m/s^2",
             .doc = "curvature: longitudinal acceleration limit",
             .min = 0.01,
             .max = 100.0});
    v.Field("ax_min", self.ax_min,
            {.unit = "m/s^2",
             .doc = "curvature: braking limit (negative)",
             .min = -100.0,
             .max = -0.01});
    v.Field("v_max", self.v_max,
            {.unit = "m/s", .doc = "curvature: speed cap", .min = 0.1, .max = 200.0});
    v.Field("smoothing", self.smoothing,
            {.unit = "m", .doc = "curvature: smoothing half-width", .min = 0.0, .max = 1e4});
    v.Field("sample_spacing", self.sample_spacing,
            {.unit = "m",
             .doc = "node spacing of the speed table; a table has at most 2e6 nodes",
             .min = 0.01,
             .max = 100.0});
  }
  /// Cross-checks of the chosen type (InputError naming the field): ramp
  /// s1 > s0; ramp_time v0, v1 > 0 and accel toward v1; sine amplitude <= v0;
  /// table sizes and increasing stations.
  void Validate() const;
};

/// Checks `options` (CheckOptions) and builds the profile over `path` (periodic with
/// the lap on a closed path). Throws InputError.
[[nodiscard]] SpeedProfile BuildSpeedProfile(const SpeedOptions& options, const Path& path);

}  // namespace fmpc::geometry
