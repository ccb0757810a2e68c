// Race-track CSV files (TUMFTM racetrack-database format; docs/geometry.md §3).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numeric>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/text.hpp"
#include "fmpc/geometry/builders.hpp"
#include "tolerances.hpp"

namespace fmpc::geometry {
namespace {

constexpr const char* kColumns[4] = {"x_m", "y_m", "w_tr_right_m", "w_tr_left_m"};

std::string_view Trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

struct Row {
  double x, y, right, left;
  int line;
};

std::vector<Row> ReadRows(const std::string& file) {
  std::istringstream in(ReadInputFile(file, "track CSV file"));
  std::vector<Row> rows;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    // A leading byte-order mark is allowed (spreadsheet exports write one).
    const std::string_view content = Trim(line == 1 ? WithoutBom(text) : std::string_view(text));
    if (content.empty() || content.front() == '#') continue;
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = content.find(',', start);
      fields.push_back(Trim(content.substr(
          start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (fields.size() != 4) {
      ThrowInputError({file, line, ""},
                      "4 comma-separated numbers x_m,y_m,w_tr_right_m,w_tr_left_m",
                      std::to_string(fields.size()) + " fields " + Quoted(content));
    }
    double value[4];
    for (int c = 0; c < 4; ++c) {
      const std::string_view f = fields[c];
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), value[c]);
      if (f.empty() || ec != std::errc() || end != f.data() + f.size()) {
        ThrowInputError({file, line, kColumns[c]}, "a number", Quoted(f));
      }
      if (!std::isfinite(value[c])) {
        ThrowInputError({file, line, kColumns[c]}, "a finite number", Quoted(f));
      }
      if (c >= 2 && value[c] < 0.0) {
        ThrowInputError({file, line, kColumns[c]}, "a track width >= 0", Quoted(f));
      }
    }
    if (rows.size() == kMaxWaypoints) {
      ThrowInputError({file, line, ""},
                      "at most " + std::to_string(kMaxWaypoints) + " points (rows) in a track file",
                      "more");
    }
    const Row row{value[0], value[1], value[2], value[3], line};
    if (!rows.empty() &&
        std::hypot(row.x - rows.back().x, row.y - rows.back().y) < internal::kCoincidentDistance) {
      ThrowInputError({file, line, ""}, "a point distinct from the previous row",
                      "a repeated point (" + NumberText(row.x) + ", " + NumberText(row.y) + ")");
    }
    rows.push_back(row);
  }
  if (rows.size() < 3) {
    ThrowInputError({file, 0, ""}, "at least 3 points of a closed track",
                    std::to_string(rows.size()) + " points");
  }
  const Row& first = rows.front();
  const Row& last = rows.back();
  if (std::hypot(last.x - first.x, last.y - first.y) < internal::kCoincidentDistance) {
    ThrowInputError({file, last.line, ""},
                    "a last point distinct from the first (the track closes by itself)",
                    "the first point repeated");
  }
  return rows;
}

}  // namespace

Path LoadTrackCsv(const std::string& file, const TrackOptions& options) {
  const std::vector<Row> rows = ReadRows(file);
  const std::size_t n = rows.size();
  std::vector<double> x(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = rows[i].x;
    y[i] = rows[i].y;
  }
  const double smoothing = options.smoothing > 0.0 ? options.smoothing : kDefaultTrackSmoothing;
  Path centre = [&] {
    try {
      return BuildWaypointPath(x, y, true, smoothing, options.spacing);
    } catch (const InputError& e) {  // e.g. a cusp of the smoothed line: name the file
      throw InputError(file + ": " + e.what());
    }
  }();

  // Corridor: each raw point projected onto the smoothed line (walking along
  // the track); its boundaries lie w_left to the left and w_right to the right
  // of the raw point, i.e. at offsets e + w_left and e − w_right of the path.
  std::vector<double> s(n), left(n), right(n);
  double guess = centre.ProjectGlobal(x[0], y[0]).s;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) guess += std::hypot(x[i] - x[i - 1], y[i] - y[i - 1]);
    const Projection p = centre.Project(x[i], y[i], guess, 0.5 * centre.length());
    guess = p.s;
    s[i] = p.s;
    left[i] = std::max(0.0, rows[i].left + p.e);
    right[i] = std::max(0.0, rows[i].right - p.e);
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
  centre.set_corridor(Corridor(ss, ll, rr, centre.length()));
  return centre;
}

}  // namespace fmpc::geometry
