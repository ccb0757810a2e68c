// XML path files: GPX tracks (WGS-84 latitude/longitude to a local ENU
// frame) and CommonRoad-style lanelet centre lines (docs/geometry.md §3).
#include <tinyxml2.h>

#include <charconv>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <string>
#include <string_view>

#include "fmpc/common/error.hpp"
#include "fmpc/common/text.hpp"
#include "path_points.hpp"

namespace fmpc::geometry {
namespace {

using tinyxml2::XMLElement;

/// WGS-84 semi-major axis [m] and flattening.
constexpr double kWgs84A = 6378137.0;
constexpr double kWgs84F = 1.0 / 298.257223563;
constexpr double kDegToRad = std::numbers::pi / 180.0;
/// A successor lanelet's first centre point closer than this to its
/// predecessor's last [m] is the same point (bounds shared up to rounding).
constexpr double kLaneletJoinDistance = 0.01;

/// Parses `file` (at most kMaxInputFileBytes) into `doc`; throws naming the
/// line tinyxml2 reports.
void Parse(tinyxml2::XMLDocument& doc, const std::string& file, std::string_view what) {
  const std::string text = ReadInputFile(file, what);
  if (doc.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS) {
    ThrowInputError({file, doc.ErrorLineNum(), ""}, "well-formed XML",
                    Quoted(doc.ErrorName() != nullptr ? doc.ErrorName() : "an error"));
  }
}

std::string ElementName(const XMLElement& e) { return EchoText(e.Name()); }

double Number(const std::string& file, const XMLElement& e, std::string_view text,
              const std::string& key) {
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  const std::size_t last = text.find_last_not_of(" \t\r\n");
  const std::string_view t =
      first == std::string_view::npos ? std::string_view{} : text.substr(first, last - first + 1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
  if (t.empty() || ec != std::errc() || end != t.data() + t.size() || !std::isfinite(value)) {
    ThrowInputError({file, e.GetLineNum(), key}, "a finite number", Quoted(t));
  }
  return value;
}

double Attribute(const std::string& file, const XMLElement& e, const char* name) {
  const char* text = e.Attribute(name);
  const std::string key = ElementName(e) + "." + name;
  if (text == nullptr) ThrowInputError({file, e.GetLineNum(), key}, "an attribute", "none");
  return Number(file, e, text, key);
}

const XMLElement& Child(const std::string& file, const XMLElement& e, const char* name) {
  const XMLElement* child = e.FirstChildElement(name);
  if (child == nullptr) {
    ThrowInputError({file, e.GetLineNum(), ElementName(e)}, std::string("a <") + name + "> element",
                    "none");
  }
  return *child;
}

/// Geodetic (WGS-84, height 0) to ECEF [m].
struct Ecef {
  double x, y, z;
};
Ecef ToEcef(double lat, double lon) {
  const double e2 = kWgs84F * (2.0 - kWgs84F);
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = kWgs84A / std::sqrt(1.0 - e2 * s * s);
  return {n * c * std::cos(lon), n * c * std::sin(lon), n * (1.0 - e2) * s};
}

/// Adds a `trkpt`/`rtept` element, projected to the plane tangent at `origin`.
void AddGpxPoint(PathPoints& points, const std::string& file, const XMLElement& e,
                 double origin[2]) {
  const double lat = Attribute(file, e, "lat"), lon = Attribute(file, e, "lon");
  if (!(std::abs(lat) <= 90.0)) {
    ThrowInputError({file, e.GetLineNum(), ElementName(e) + ".lat"},
                    "a latitude in [-90, 90] degrees", NumberText(lat));
  }
  if (!(std::abs(lon) <= 180.0)) {
    ThrowInputError({file, e.GetLineNum(), ElementName(e) + ".lon"},
                    "a longitude in [-180, 180] degrees", NumberText(lon));
  }
  if (points.x.empty()) origin[0] = lat * kDegToRad, origin[1] = lon * kDegToRad;
  const Ecef p = ToEcef(lat * kDegToRad, lon * kDegToRad);
  const Ecef o = ToEcef(origin[0], origin[1]);
  const double dx = p.x - o.x, dy = p.y - o.y, dz = p.z - o.z;
  const double sl = std::sin(origin[0]), cl = std::cos(origin[0]);
  const double so = std::sin(origin[1]), co = std::cos(origin[1]);
  const double east = -so * dx + co * dy;
  const double north = -sl * co * dx - sl * so * dy + cl * dz;
  if (!(std::hypot(east, north) <= kMaxGpxDistance)) {
    ThrowInputError({file, e.GetLineNum(), ElementName(e)},
                    "a point within " + NumberText(kMaxGpxDistance / 1000.0) +
                        " km of the first (the local east-north frame's range)",
                    NumberText(std::round(std::hypot(east, north)) / 1000.0) + " km away");
  }
  internal::AddPoint(points, file, e.GetLineNum(), "track point", east, north);
}

}  // namespace

PathPoints ReadGpx(const std::string& file) {
  tinyxml2::XMLDocument doc;
  Parse(doc, file, "GPX file");
  const XMLElement* root = doc.RootElement();
  if (root == nullptr || std::string_view(root->Name()) != "gpx") {
    ThrowInputError({file, root != nullptr ? root->GetLineNum() : 1, ""}, "a <gpx> root element",
                    root != nullptr ? "<" + ElementName(*root) + ">" : "none");
  }
  PathPoints points;
  double origin[2] = {0.0, 0.0};
  for (const XMLElement* trk = root->FirstChildElement("trk"); trk != nullptr;
       trk = trk->NextSiblingElement("trk")) {
    for (const XMLElement* seg = trk->FirstChildElement("trkseg"); seg != nullptr;
         seg = seg->NextSiblingElement("trkseg")) {
      for (const XMLElement* pt = seg->FirstChildElement("trkpt"); pt != nullptr;
           pt = pt->NextSiblingElement("trkpt")) {
        AddGpxPoint(points, file, *pt, origin);
      }
    }
  }
  if (points.x.empty()) {  // no track: a route
    for (const XMLElement* rte = root->FirstChildElement("rte"); rte != nullptr;
         rte = rte->NextSiblingElement("rte")) {
      for (const XMLElement* pt = rte->FirstChildElement("rtept"); pt != nullptr;
           pt = pt->NextSiblingElement("rtept")) {
        AddGpxPoint(points, file, *pt, origin);
      }
    }
  }
  internal::FinishPoints(points);
  return points;
}

namespace {

struct Point {
  double x, y;
  int line;
};

std::vector<Point> Bound(const std::string& file, const XMLElement& lanelet, const char* name) {
  std::vector<Point> bound;
  const XMLElement& b = Child(file, lanelet, name);
  for (const XMLElement* p = b.FirstChildElement("point"); p != nullptr;
       p = p->NextSiblingElement("point")) {
    if (bound.size() == kMaxWaypoints) {
      ThrowInputError({file, p->GetLineNum(), ""},
                      "at most " + std::to_string(kMaxWaypoints) + " points in a bound", "more");
    }
    const XMLElement& x = Child(file, *p, "x");
    const XMLElement& y = Child(file, *p, "y");
    bound.push_back({Number(file, x, x.GetText() != nullptr ? x.GetText() : "", "point.x"),
                     Number(file, y, y.GetText() != nullptr ? y.GetText() : "", "point.y"),
                     p->GetLineNum()});
  }
  if (bound.size() < 2) {
    ThrowInputError({file, b.GetLineNum(), name}, "at least 2 <point> elements",
                    std::to_string(bound.size()));
  }
  return bound;
}

/// Appends the centre line of one lanelet and its widths.
void AddLanelet(PathPoints& points, const std::string& file, const XMLElement& lanelet) {
  const std::vector<Point> left = Bound(file, lanelet, "leftBound");
  const std::vector<Point> right = Bound(file, lanelet, "rightBound");
  if (left.size() != right.size()) {
    ThrowInputError({file, lanelet.FirstChildElement("rightBound")->GetLineNum(), "rightBound"},
                    std::to_string(left.size()) + " points (as many as leftBound)",
                    std::to_string(right.size()));
  }
  for (std::size_t i = 0; i < left.size(); ++i) {
    const double x = 0.5 * (left[i].x + right[i].x), y = 0.5 * (left[i].y + right[i].y);
    if (i == 0 && !points.x.empty() &&
        std::hypot(x - points.x.back(), y - points.y.back()) < kLaneletJoinDistance) {
      continue;  // the predecessor's last point
    }
    internal::AddPoint(points, file, left[i].line, "point", x, y);
    const double half = 0.5 * std::hypot(left[i].x - right[i].x, left[i].y - right[i].y);
    points.width_left.push_back(half);
    points.width_right.push_back(half);
  }
}

}  // namespace

PathPoints ReadLanelets(const std::string& file) {
  tinyxml2::XMLDocument doc;
  Parse(doc, file, "lanelet XML file");
  const XMLElement* root = doc.RootElement();
  const XMLElement* first = root != nullptr ? root->FirstChildElement("lanelet") : nullptr;
  if (first == nullptr) {
    ThrowInputError({file, root != nullptr ? root->GetLineNum() : 1, ""},
                    "<lanelet> elements under the root element", "none");
  }
  std::map<std::string, const XMLElement*> by_id;
  for (const XMLElement* l = first; l != nullptr; l = l->NextSiblingElement("lanelet")) {
    const char* id = l->Attribute("id");
    if (id != nullptr) by_id.emplace(id, l);
  }
  PathPoints points;
  std::set<const XMLElement*> visited;
  for (const XMLElement* l = first; l != nullptr;) {
    visited.insert(l);
    AddLanelet(points, file, *l);
    const XMLElement* next = nullptr;
    for (const XMLElement* s = l->FirstChildElement("successor"); s != nullptr && next == nullptr;
         s = s->NextSiblingElement("successor")) {
      const char* ref = s->Attribute("ref");
      const auto it = ref != nullptr ? by_id.find(ref) : by_id.end();
      if (it == by_id.end()) continue;
      if (it->second == first) {
        points.ends_meet = true;  // the chain returns to its start
      } else if (visited.count(it->second) > 0) {
        ThrowInputError({file, s->GetLineNum(), "successor.ref"},
                        "a chain that returns to its first lanelet or ends",
                        "a return to lanelet " + Quoted(ref));
      } else {
        next = it->second;
      }
    }
    l = next;
  }
  const bool loop = points.ends_meet;
  internal::FinishPoints(points);
  points.ends_meet = points.ends_meet || loop;
  return points;
}

}  // namespace fmpc::geometry
