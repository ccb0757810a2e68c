// Path files: the points' common checks, the reader by extension, and the
// path and corridor built from them (docs/geometry.md §3).
#include "fmpc/geometry/path_file.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "path_points.hpp"
#include "tolerances.hpp"

namespace fmpc::geometry {
namespace internal {

void AddPoint(PathPoints& points, const std::string& file, int line, const char* what, double x,
              double y) {
  if (points.x.size() == kMaxWaypoints) {
    ThrowInputError({file, line, ""},
                    "at most " + std::to_string(kMaxWaypoints) + " points in a path file", "more");
  }
  if (!points.x.empty() &&
      std::hypot(x - points.x.back(), y - points.y.back()) < kCoincidentDistance) {
    ThrowInputError({file, line, ""}, std::string("a point distinct from the previous ") + what,
                    "a repeated point (" + NumberText(x) + ", " + NumberText(y) + ")");
  }
  points.x.push_back(x);
  points.y.push_back(y);
  points.line.push_back(line);
}

void FinishPoints(PathPoints& points) {
  std::size_t n = points.x.size();
  if (n < 3) return;
  const auto chord = [&](std::size_t i, std::size_t j) {
    return std::hypot(points.x[j] - points.x[i], points.y[j] - points.y[i]);
  };
  if (chord(n - 1, 0) < kCoincidentDistance) {  // the first point repeated: a closed loop
    for (auto* v : {&points.x, &points.y, &points.width_left, &points.width_right}) {
      if (!v->empty()) v->pop_back();
    }
    points.line.pop_back();
    points.ends_meet = true;
    return;
  }
  std::vector<double> chords(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) chords[i] = chord(i, i + 1);
  const double length = std::accumulate(chords.begin(), chords.end(), 0.0);
  std::nth_element(chords.begin(), chords.begin() + (n - 1) / 2, chords.end());
  const double median = chords[(n - 1) / 2];
  const double gap = chord(n - 1, 0);
  points.ends_meet = gap <= kEndsMeetChords * median && gap <= kEndsMeetFraction * length;
}

}  // namespace internal

PathPoints ReadPathFile(const std::string& file) {
  std::string ext = std::filesystem::path(file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".csv") return ReadPathCsv(file);
  if (ext == ".gpx") return ReadGpx(file);
  if (ext == ".xml") return ReadLanelets(file);
  ThrowInputError({file, 0, ""}, "a path file named .csv, .gpx or .xml (lanelets)",
                  ext.empty() ? "no extension" : Quoted(ext));
}

namespace {

/// The corridor of the file's widths: each raw point projected onto the
/// smoothed line (walking along it); its boundaries lie w_left to the left
/// and w_right to the right of the raw point, i.e. at offsets e + w_left and
/// e − w_right of the path.
Corridor FileCorridor(const Path& centre, const PathPoints& p) {
  const std::size_t n = p.x.size();
  std::vector<double> s(n), left(n), right(n);
  double guess = centre.ProjectGlobal(p.x[0], p.y[0]).s;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) guess += std::hypot(p.x[i] - p.x[i - 1], p.y[i] - p.y[i - 1]);
    const Projection proj = centre.Project(p.x[i], p.y[i], guess, 0.5 * centre.length());
    guess = proj.s;
    s[i] = proj.s;
    left[i] = std::max(0.0, p.width_left[i] + proj.e);
    right[i] = std::max(0.0, p.width_right[i] - proj.e);
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return s[a] < s[b]; });
  std::vector<double> ss, ll, rr;
  for (std::size_t k : order) {
    if (!ss.empty() && !(s[k] > ss.back())) continue;  // two points at one station: keep one
    ss.push_back(s[k]);
    ll.push_back(left[k]);
    rr.push_back(right[k]);
  }
  if (ss.size() < 2) return Corridor::Constant(ll.front(), rr.front());
  return Corridor(ss, ll, rr, centre.closed() ? centre.length() : 0.0);
}

}  // namespace

Path LoadPathFile(const std::string& file, const PathFileOptions& options) {
  const PathPoints points = ReadPathFile(file);
  const bool closed = options.closed || points.ends_meet;
  const std::size_t min_points = closed ? 3 : 2;
  if (points.x.size() < min_points) {
    ThrowInputError(
        {file, 0, ""},
        "at least " + std::to_string(min_points) + " points" + (closed ? " of a closed path" : ""),
        std::to_string(points.x.size()) + " points");
  }
  const bool file_widths = !points.width_left.empty();
  if (file_widths && (options.width_left != 0.0 || options.width_right != 0.0)) {
    ThrowInputError(
        {"", 0, options.width_left != 0.0 ? "width_left" : "width_right"},
        "0 (the corridor comes from the widths in " + file + ")",
        NumberText(options.width_left != 0.0 ? options.width_left : options.width_right));
  }
  Path centre = [&] {
    try {
      return BuildWaypointPath(points.x, points.y, closed, options.smoothing, options.spacing);
    } catch (const InputError& e) {  // e.g. a cusp of the smoothed line: name the file
      throw InputError(file + ": " + e.what());
    }
  }();
  centre.set_corridor(file_widths ? FileCorridor(centre, points)
                                  : Corridor::Constant(options.width_left, options.width_right));
  return centre;
}

Path LoadTrackCsv(const std::string& file, const TrackOptions& options) {
  const double smoothing = options.smoothing > 0.0 ? options.smoothing : kDefaultTrackSmoothing;
  return LoadPathFile(file, {.closed = true, .smoothing = smoothing, .spacing = options.spacing});
}

}  // namespace fmpc::geometry
