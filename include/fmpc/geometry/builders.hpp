// Builders of Path (path.hpp): from segments of linear curvature (line, arc,
// clothoid), from waypoints (quintic smoothing spline), and from race-track
// CSV files. All of them validate their input and throw fmpc::InputError
// naming the field (or file:line), what was expected and what was found.
// Maths and choices: docs/geometry.md §2–3.
#pragma once

#include <cstddef>
#include <span>
#include <string>

#include "fmpc/common/options.hpp"
#include "fmpc/geometry/path.hpp"

namespace fmpc::geometry {

/// Default node spacing of the path table [m].
inline constexpr double kDefaultSpacing = 0.1;

/// The accepted node spacings of the path table, [0.001, 10] m: the one
/// listing of that range (PathOptions::sample_spacing lists it, the builders
/// check their `spacing` against it).
/// Most nodes of a path table (≈ 130 MB): a path whose length / spacing asks
/// for more is refused before its table is allocated.
inline constexpr double kMaxPathNodes = 2e6;

/// Most waypoints of a waypoint path or rows of a track file: the smoothing
/// spline's fit needs about 2 KB per point (200 MB here; a million points
/// exhausted 2 GB), so more are refused before fitting (the shipped tracks
/// have about 1 000 rows, a 1 MiB YAML file at most ~100 000 numbers).
inline constexpr std::size_t kMaxWaypoints = 100000;

/// Largest length of one segment [m] (path.segments.N.length).
inline constexpr double kMaxSegmentLength = 1e5;

/// Largest |curvature| of a segment [1/m] (radius >= 0.1 m): path.segments.N
/// curvature, kappa_start, kappa_end, and 1 / radius.
inline constexpr double kMaxSegmentCurvature = 10.0;

inline constexpr FieldSpec kSpacingSpec{
    .unit = "m", .doc = "node spacing of the path table", .min = 0.001, .max = 10.0};

/// Start pose of a segment path: position [m] and heading [rad], world frame.
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double psi = 0.0;
};

/// One piece of linear curvature: κ(σ) = κ_start + (κ_end − κ_start) σ / length,
/// σ ∈ [0, length]. Lines (κ ≡ 0) and arcs (κ constant) are special cases.
struct Segment {
  double length = 0.0;       ///< arc length [m], > 0
  double kappa_start = 0.0;  ///< curvature at the start [1/m], + left
  double kappa_end = 0.0;    ///< curvature at the end [1/m], + left
};

/// Straight line of `length` [m].
[[nodiscard]] constexpr Segment Line(double length) { return {length, 0.0, 0.0}; }
/// Circular arc of signed curvature [1/m] (+ left; = 1/radius) and `length` [m].
[[nodiscard]] constexpr Segment Arc(double curvature, double length) {
  return {length, curvature, curvature};
}
/// Circular arc of signed curvature [1/m] turning through |angle| [rad].
[[nodiscard]] Segment ArcByAngle(double curvature, double angle);
/// Clothoid (Euler spiral): curvature linear from kappa_start to kappa_end [1/m].
[[nodiscard]] constexpr Segment Clothoid(double length, double kappa_start, double kappa_end) {
  return {length, kappa_start, kappa_end};
}

/// Path of consecutive segments from `start`. Nodes every <= `spacing` [m]
/// (each segment split evenly), plus a node on each side of every joint.
/// Heading and curvature are exact (closed forms); positions are closed forms
/// for lines and arcs and 8-point Gauss–Legendre per node interval for
/// clothoids (end-point error < 1e-9 m). closed: the last segment must end at
/// the start (1e-6 m, heading mod 2π within 1e-6 rad); the seam is then a
/// joint like any other.
/// Throws InputError: no segments, length <= 0, non-finite values, spacing
/// outside kSpacingSpec, a closed path that does not close, or more than
/// kMaxPathNodes nodes (key: the length of the segment where the total
/// length / spacing exceeds it).
[[nodiscard]] Path BuildSegmentPath(const Pose2& start, std::span<const Segment> segments,
                                    bool closed = false, double spacing = kDefaultSpacing);

/// Smoothing spline through waypoints (x[i], y[i]) [m]:
///   min Σ_i |P(t_i) − p_i|² + λ ∫ |P'''(t)|² dt,  λ = ℓ⁶ / Δ̄,
/// over curves P(t) in the chord-length parameter t (Δ̄: mean chord), solved
/// exactly as a quintic B-spline with knots at the t_i (C⁴: κ, κ', κ''
/// continuous); periodic when closed (the closing chord last → first is part
/// of the curve). ℓ = `smoothing` [m] is the smoothing length: a wiggle of
/// wavelength Λ is scaled by 1 / (1 + (2πℓ/Λ)⁶). ℓ below 0.1 Δ̄ is raised to
/// 0.1 Δ̄ (an almost interpolating spline). The curve is then resampled by arc
/// length at `spacing` [m]. Two open waypoints give a straight line.
/// Throws InputError: sizes differ, < 2 points (closed: < 3), NaN/inf,
/// coincident consecutive points (< 1e-6 m apart; closed: also last/first),
/// a cusp in the smoothed curve, spacing outside kSpacingSpec, more than
/// kMaxWaypoints points (key x), or more than kMaxPathNodes nodes (the
/// polygon's length / spacing before fitting, the smoothed line's after).
[[nodiscard]] Path BuildWaypointPath(std::span<const double> x, std::span<const double> y,
                                     bool closed, double smoothing,
                                     double spacing = kDefaultSpacing);

/// Options of LoadTrackCsv.
struct TrackOptions {
  double smoothing = 0.0;            ///< smoothing length ℓ [m]; 0: kDefaultTrackSmoothing
  double spacing = kDefaultSpacing;  ///< node spacing of the path table [m]
};

/// Smoothing length used for race tracks when TrackOptions::smoothing is 0 [m]
/// (chosen in docs/geometry.md §3 from the four shipped tracks).
inline constexpr double kDefaultTrackSmoothing = 6.0;

/// Loads a closed race track: file format of the TUMFTM racetrack database
/// (header line starting with '#', e.g. `# x_m,y_m,w_tr_right_m,w_tr_left_m`,
/// then rows `x,y,w_right,w_left` [m]; closed, the last row a few metres before
/// the first; '#' lines and blank lines are skipped). Returns the periodic
/// smoothing spline through the points (BuildWaypointPath, closed) with the
/// corridor from the widths (interpolated linearly in s between the stations
/// of the points projected onto the smoothed line). `file` is opened as given.
/// Throws InputError "file:line: expected ..., got ..." for an unreadable
/// file, one that is not a regular file or is larger than kMaxInputFileBytes
/// (64 MiB), a row without 4 comma-separated fields, a non-number, NaN/inf, a
/// negative width, fewer than 3 or more than kMaxWaypoints points (the line of
/// the first row too many), or a point repeating its predecessor.
[[nodiscard]] Path LoadTrackCsv(const std::string& file, const TrackOptions& options = {});

}  // namespace fmpc::geometry
