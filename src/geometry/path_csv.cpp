// CSV path files: x,y[,width] waypoints and TUMFTM race tracks
// (docs/geometry.md §3).
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/text.hpp"
#include "path_points.hpp"

namespace fmpc::geometry {
namespace {

enum class Column { kX, kY, kWidth, kRight, kLeft, kIgnored };

struct ColumnName {
  std::string_view name;
  Column column;
};
constexpr ColumnName kColumnNames[] = {{"x", Column::kX},
                                       {"x_m", Column::kX},
                                       {"y", Column::kY},
                                       {"y_m", Column::kY},
                                       {"width", Column::kWidth},
                                       {"width_m", Column::kWidth},
                                       {"w_tr_right_m", Column::kRight},
                                       {"width_right", Column::kRight},
                                       {"w_tr_left_m", Column::kLeft},
                                       {"width_left", Column::kLeft}};

std::string_view Trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

std::vector<std::string_view> Split(std::string_view content) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = content.find(',', start);
    fields.push_back(Trim(content.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

std::optional<double> Number(std::string_view f) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
  if (f.empty() || ec != std::errc() || end != f.data() + f.size()) return std::nullopt;
  return value;
}

/// The columns of a file: their meaning and the names messages use.
struct Layout {
  std::vector<Column> columns;
  std::vector<std::string> names;
  std::string expected;  ///< "N comma-separated numbers a,b,..."
};

Layout LayoutOf(std::vector<Column> columns, std::vector<std::string> names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ",") + n;
  std::string expected = std::to_string(names.size()) + " comma-separated numbers " + list;
  return {std::move(columns), std::move(names), std::move(expected)};
}

Layout HeaderLayout(const std::vector<std::string_view>& fields, const std::string& file,
                    int line) {
  std::vector<Column> columns;
  std::vector<std::string> names;
  for (const std::string_view f : fields) {
    std::string lower(f);
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    Column c = Column::kIgnored;
    for (const ColumnName& n : kColumnNames) {
      if (lower == n.name) c = n.column;
    }
    if (c != Column::kIgnored && std::count(columns.begin(), columns.end(), c) > 0) {
      ThrowInputError({file, line, ""}, "each column named once", "a second " + Quoted(f));
    }
    columns.push_back(c);
    names.push_back(EchoText(f));
  }
  const auto has = [&](Column c) { return std::count(columns.begin(), columns.end(), c) > 0; };
  if (!has(Column::kX) || !has(Column::kY)) {
    ThrowInputError({file, line, ""}, "a header naming columns x and y (or x_m, y_m)",
                    Quoted(std::string(fields.empty() ? "" : fields.front())) + "...");
  }
  if (has(Column::kRight) != has(Column::kLeft) || (has(Column::kWidth) && has(Column::kLeft))) {
    ThrowInputError({file, line, ""},
                    "widths as one 'width' column or both w_tr_right_m and w_tr_left_m",
                    "a header with " + std::string(has(Column::kWidth) ? "width and " : "") +
                        (has(Column::kRight) ? "only the right" : "only the left") + " width");
  }
  return LayoutOf(std::move(columns), std::move(names));
}

Layout CountLayout(std::size_t count, std::string_view content, const std::string& file, int line) {
  switch (count) {
    case 2:
      return LayoutOf({Column::kX, Column::kY}, {"x", "y"});
    case 3:
      return LayoutOf({Column::kX, Column::kY, Column::kWidth}, {"x", "y", "width"});
    case 4:
      return LayoutOf({Column::kX, Column::kY, Column::kRight, Column::kLeft},
                      {"x_m", "y_m", "w_tr_right_m", "w_tr_left_m"});
    default:
      ThrowInputError({file, line, ""},
                      "2, 3 or 4 comma-separated numbers (x,y / x,y,width / "
                      "x_m,y_m,w_tr_right_m,w_tr_left_m) or a header",
                      std::to_string(count) + " fields " + Quoted(content));
  }
}

/// One data row into `points` by `layout`.
void ReadRow(const std::vector<std::string_view>& fields, std::string_view content,
             const Layout& layout, const std::string& file, int line, PathPoints& points) {
  if (fields.size() != layout.columns.size()) {
    ThrowInputError({file, line, ""}, layout.expected,
                    std::to_string(fields.size()) + " fields " + Quoted(content));
  }
  double x = 0.0, y = 0.0, left = 0.0, right = 0.0;
  bool has_width = false;
  for (std::size_t c = 0; c < fields.size(); ++c) {
    if (layout.columns[c] == Column::kIgnored) continue;
    const std::optional<double> value = Number(fields[c]);
    const InputLocation at{file, line, layout.names[c]};
    if (!value) ThrowInputError(at, "a number", Quoted(fields[c]));
    if (!std::isfinite(*value)) ThrowInputError(at, "a finite number", Quoted(fields[c]));
    const bool width = layout.columns[c] != Column::kX && layout.columns[c] != Column::kY;
    if (width && *value < 0.0) ThrowInputError(at, "a track width >= 0", Quoted(fields[c]));
    has_width = has_width || width;
    switch (layout.columns[c]) {
      case Column::kX:
        x = *value;
        break;
      case Column::kY:
        y = *value;
        break;
      case Column::kWidth:
        left = right = 0.5 * *value;
        break;
      case Column::kRight:
        right = *value;
        break;
      case Column::kLeft:
        left = *value;
        break;
      case Column::kIgnored:
        break;
    }
  }
  internal::AddPoint(points, file, line, "row", x, y);
  if (has_width) {
    points.width_left.push_back(left);
    points.width_right.push_back(right);
  }
}

}  // namespace

PathPoints ReadPathCsv(const std::string& file) {
  std::istringstream in(ReadInputFile(file, "path CSV file"));
  PathPoints points;
  std::optional<Layout> layout;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    // A leading byte-order mark is allowed (spreadsheet exports write one).
    const std::string_view content = Trim(line == 1 ? WithoutBom(text) : std::string_view(text));
    if (content.empty() || content.front() == '#') continue;
    const std::vector<std::string_view> fields = Split(content);
    if (!layout) {
      const bool header = std::none_of(fields.begin(), fields.end(),
                                       [](std::string_view f) { return Number(f).has_value(); });
      layout = header ? HeaderLayout(fields, file, line)
                      : CountLayout(fields.size(), content, file, line);
      if (header) continue;
    }
    ReadRow(fields, content, *layout, file, line, points);
  }
  internal::FinishPoints(points);
  return points;
}

}  // namespace fmpc::geometry
