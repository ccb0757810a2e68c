// Cross-field checks of the geometry options (the ranges are the listings',
// checked by CheckOptions) and the BuildPath factory.
#include "fmpc/geometry/options.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/path_file.hpp"

namespace fmpc::geometry {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

void RequirePositive(const std::string& key, double value, const char* what) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    ThrowInputError({"", 0, key}, std::string("a finite ") + what + " > 0", NumberText(value));
  }
}

/// A field that does not belong to the chosen type must keep its default 0.
void RequireUnset(const std::string& key, double value, const char* type_name) {
  if (value != 0.0) {
    ThrowInputError({"", 0, key}, std::string("0 (not used by type '") + type_name + "')",
                    NumberText(value));
  }
}

const char* Name(SegmentType t) {
  return ChoiceToName(t, std::span<const ChoiceName<SegmentType>>(kSegmentTypeNames));
}
const char* Name(PathType t) {
  return ChoiceToName(t, std::span<const ChoiceName<PathType>>(kPathTypeNames));
}

}  // namespace

// ---------------------------------------------------------- SegmentOptions

namespace {

/// SegmentOptions::Validate with keys prefixed by `at` (e.g. "segments.2.").
void ValidateSegment(const SegmentOptions& o, const std::string& at) {
  const char* name = Name(o.type);
  switch (o.type) {
    case SegmentType::kLine:
      RequirePositive(at + "length", o.length, "length [m]");
      RequireUnset(at + "radius", o.radius, name);
      RequireUnset(at + "curvature", o.curvature, name);
      RequireUnset(at + "angle_deg", o.angle_deg, name);
      RequireUnset(at + "kappa_start", o.kappa_start, name);
      RequireUnset(at + "kappa_end", o.kappa_end, name);
      return;
    case SegmentType::kArc:
      if ((o.radius != 0.0) == (o.curvature != 0.0)) {
        ThrowInputError({"", 0, at + (o.radius != 0.0 ? "curvature" : "radius")},
                        "exactly one of radius and curvature (non-zero) for an arc",
                        o.radius != 0.0 ? "both" : "neither");
      }
      if ((o.length > 0.0) == (o.angle_deg > 0.0)) {
        ThrowInputError({"", 0, at + (o.length > 0.0 ? "angle_deg" : "length")},
                        "exactly one of length and angle_deg (> 0) for an arc",
                        o.length > 0.0 ? "both" : "neither");
      }
      if (o.radius != 0.0 && !(std::abs(o.radius) >= 1.0 / kMaxSegmentCurvature)) {
        ThrowInputError(
            {"", 0, at + "radius"},
            "an arc radius with |radius| >= " + NumberText(1.0 / kMaxSegmentCurvature) + " m",
            NumberText(o.radius));
      }
      RequireUnset(at + "kappa_start", o.kappa_start, name);
      RequireUnset(at + "kappa_end", o.kappa_end, name);
      return;
    case SegmentType::kClothoid:
      RequirePositive(at + "length", o.length, "length [m]");
      RequireUnset(at + "radius", o.radius, name);
      RequireUnset(at + "curvature", o.curvature, name);
      RequireUnset(at + "angle_deg", o.angle_deg, name);
      return;
  }
}

}  // namespace

void SegmentOptions::Validate() const { ValidateSegment(*this, ""); }

Segment SegmentOptions::ToSegment() const {
  switch (type) {
    case SegmentType::kLine:
      return Line(length);
    case SegmentType::kArc: {
      const double kappa = curvature != 0.0 ? curvature : 1.0 / radius;
      return length > 0.0 ? Arc(kappa, length) : ArcByAngle(kappa, angle_deg * kDegToRad);
    }
    case SegmentType::kClothoid:
      return Clothoid(length, kappa_start, kappa_end);
  }
  return Line(length);
}

// ------------------------------------------------------------- PathOptions

void PathOptions::Validate() const {
  const char* name = Name(type);
  const auto no_list = [&](const char* key, std::size_t size, const char* what) {
    if (size != 0) {
      ThrowInputError({"", 0, key}, std::string("no ") + what + " for type '" + name + "'",
                      std::to_string(size));
    }
  };
  if (type != PathType::kSegments) {
    no_list("segments", segments.size(), "segments");
    RequireUnset("x0", x0, name);
    RequireUnset("y0", y0, name);
    RequireUnset("psi0_deg", psi0_deg, name);
  }
  if (type != PathType::kWaypoints || !file.empty()) {
    const char* what = file.empty() ? "waypoints" : "waypoints besides a file";
    no_list("x", x.size(), what);
    no_list("y", y.size(), what);
  }
  if (type == PathType::kSegments && !file.empty()) {
    ThrowInputError({"", 0, "file"}, std::string("no file for type '") + name + "'", Quoted(file));
  }
  switch (type) {
    case PathType::kSegments:
      if (segments.empty()) {
        ThrowInputError({"", 0, "segments"}, "at least one segment for type 'segments'", "none");
      }
      for (std::size_t i = 0; i < segments.size(); ++i) {
        ValidateSegment(segments[i], "segments." + std::to_string(i) + ".");
      }
      RequireUnset("smoothing", smoothing, name);
      return;
    case PathType::kWaypoints: {
      if (!file.empty()) return;  // the file's points (LoadPathFile checks them)
      if (y.size() != x.size()) {
        ThrowInputError({"", 0, "y"}, std::to_string(x.size()) + " values (as many as x)",
                        std::to_string(y.size()));
      }
      const std::size_t min_points = closed ? 3 : 2;
      if (x.size() < min_points) {
        ThrowInputError({"", 0, "x"},
                        "at least " + std::to_string(min_points) + " waypoints" +
                            (closed ? " for a closed path" : ""),
                        std::to_string(x.size()));
      }
      return;
    }
    case PathType::kTrack:
      if (file.empty()) ThrowInputError({"", 0, "file"}, "a path file for type 'track'", "none");
      return;
  }
}

Path BuildPath(const PathOptions& options) {
  CheckOptions(options);
  Path path = [&] {
    switch (options.type) {
      case PathType::kSegments: {
        std::vector<Segment> segments;
        for (const SegmentOptions& s : options.segments) segments.push_back(s.ToSegment());
        return BuildSegmentPath({options.x0, options.y0, options.psi0_deg * kDegToRad}, segments,
                                options.closed, options.sample_spacing);
      }
      case PathType::kWaypoints:
        if (!options.file.empty()) break;
        return BuildWaypointPath(options.x, options.y, options.closed, options.smoothing,
                                 options.sample_spacing);
      case PathType::kTrack:
        break;
    }
    // A path file: a track is closed and smoothed by default.
    const bool track = options.type == PathType::kTrack;
    const double smoothing =
        track && options.smoothing == 0.0 ? kDefaultTrackSmoothing : options.smoothing;
    return LoadPathFile(options.file, {.closed = track || options.closed,
                                       .smoothing = smoothing,
                                       .spacing = options.sample_spacing,
                                       .width_left = options.width_left,
                                       .width_right = options.width_right});
  }();
  if (options.file.empty()) {
    path.set_corridor(Corridor::Constant(options.width_left, options.width_right));
  }
  return path;
}

// ------------------------------------------------------------ SpeedOptions

void SpeedOptions::Validate() const {
  switch (type) {
    case SpeedType::kConstant:
      return;
    case SpeedType::kRamp:
      if (!(s1 > s0)) {
        ThrowInputError({"", 0, "s1"}, "a ramp end station > s0 = " + NumberText(s0) + " m",
                        NumberText(s1));
      }
      return;
    case SpeedType::kRampTime:
      RequirePositive("v0", v0, "start speed [m/s] (v(s) = sqrt(v0² + 2 a s))");
      RequirePositive("v1", v1, "end speed [m/s]");
      if (v1 != v0 && !(accel * (v1 - v0) > 0.0)) {
        ThrowInputError({"", 0, "accel"},
                        std::string("an acceleration ") + (v1 > v0 ? "> 0" : "< 0") +
                            " (from v0 = " + NumberText(v0) + " to v1 = " + NumberText(v1) + ")",
                        NumberText(accel));
      }
      return;
    case SpeedType::kSine:
      if (!(amplitude >= 0.0 && amplitude <= v0)) {
        ThrowInputError({"", 0, "amplitude"},
                        "an amplitude in [0, v0 = " + NumberText(v0) + "] m/s (v stays >= 0)",
                        NumberText(amplitude));
      }
      return;
    case SpeedType::kTable:
      if (table_s.size() < 2) {
        ThrowInputError({"", 0, "table_s"}, "at least 2 stations", std::to_string(table_s.size()));
      }
      if (table_v.size() != table_s.size()) {
        ThrowInputError({"", 0, "table_v"},
                        std::to_string(table_s.size()) + " speeds (as many as table_s)",
                        std::to_string(table_v.size()));
      }
      for (std::size_t i = 0; i < table_s.size(); ++i) {
        const std::string idx = "[" + std::to_string(i) + "]";
        if (!std::isfinite(table_s[i]) || (i > 0 && !(table_s[i] > table_s[i - 1]))) {
          ThrowInputError({"", 0, "table_s" + idx}, "finite, strictly increasing stations",
                          NumberText(table_s[i]));
        }
      }
      return;
    case SpeedType::kCurvature:
      return;
  }
}

}  // namespace fmpc::geometry
