// Shared by the path-file readers (path_csv.cpp, path_xml.cpp, path_file.cpp).
#pragma once

#include <string>

#include "fmpc/geometry/path_file.hpp"

namespace fmpc::geometry::internal {

/// Appends one point read at `line` of `file`; throws InputError there when
/// it is the (kMaxWaypoints + 1)-th point or repeats its predecessor
/// (< kCoincidentDistance). `what` names a point of the format ("row").
void AddPoint(PathPoints& points, const std::string& file, int line, const char* what, double x,
              double y);

/// After the last point: a last point repeating the first is dropped, and
/// PathPoints::ends_meet is set.
void FinishPoints(PathPoints& points);

}  // namespace fmpc::geometry::internal
