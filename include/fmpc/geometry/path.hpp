// A planar reference path parametrised by arc length s ∈ [0, L], stored as a
// table of nodes at fine spacing and queried by Hermite interpolation
// (docs/geometry.md §1).
//
// Between two nodes a, b (h = s_b − s_a) the path is
//   ψ(s): septic Hermite of (ψ, κ, κ', κ'') at both nodes  → κ = ψ', κ' = ψ'',
//         κ'' = ψ''' hold exactly for the interpolant (κ'' continuous when the
//         node data are; a node pair at the same s keeps a jump a jump);
//   x(s), y(s): quintic Hermite of (x, cos ψ, −κ sin ψ) and (y, sin ψ, κ cos ψ),
//         so dx/ds = cos ψ, dy/ds = sin ψ hold at nodes exactly and between
//         nodes to interpolation accuracy (|dx/ds − cos ψ| ≲ (κh)⁵/1000, below
//         1e-9 for h = 0.1 m, |κ| ≤ 1 1/m).
// Frames: world x, y [m]; heading ψ [rad] counter-clockwise from world x;
// curvature κ [1/m] positive turning left. Heading is continuous (unwrapped)
// along s. On a closed path ψ(s + L) = ψ(s) + 2π·winding(). Open paths extend
// beyond [0, L] along the end tangent as straight lines (κ = κ' = κ'' = 0), so
// a prediction horizon may look past the end.
//
// Sample, Project and the corridor queries are noexcept, allocate nothing and
// return finite numbers for finite input (non-finite s is treated as 0, or as
// the nearer end for ±inf on an open path).
#pragma once

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "fmpc/geometry/interval_index.hpp"

namespace fmpc::geometry {

/// The path at one station.
struct PathSample {
  double s = 0.0;        ///< station [m] (as queried, not wrapped)
  double x = 0.0;        ///< position, world frame [m]
  double y = 0.0;        ///< position, world frame [m]
  double psi = 0.0;      ///< heading ψ_p [rad], unwrapped
  double kappa = 0.0;    ///< curvature κ = dψ/ds [1/m], + left
  double dkappa = 0.0;   ///< κ' = dκ/ds [1/m²]
  double ddkappa = 0.0;  ///< κ'' = d²κ/ds² [1/m³]
};

/// Closest point of the path to a query point.
struct Projection {
  double s = 0.0;  ///< station [m]; closed paths: in [0, L); open: may be < 0 or > L
  double e = 0.0;  ///< signed lateral offset [m], positive LEFT of the path (ISO 8855)
  PathSample at;   ///< the path at s (closed: sampled at the wrapped s, so ψ is the first lap's)
};

/// Road corridor: distances from the path to its left and right boundary as
/// functions of s, piecewise linear between stations, periodic on a closed
/// track. Default-constructed: unbounded (both widths +inf).
class Corridor {
 public:
  Corridor() = default;

  /// Constant half-widths [m]; 0 on a side means unbounded on that side.
  /// Throws InputError for a negative or non-finite width.
  static Corridor Constant(double width_left, double width_right);

  /// Widths at stations s (strictly increasing, >= 2 values, same sizes,
  /// widths >= 0 and finite). period > 0: periodic with that period (stations
  /// in [0, period)); period == 0: constant beyond the first/last station.
  /// Throws InputError naming the bad value.
  Corridor(std::span<const double> s, std::span<const double> width_left,
           std::span<const double> width_right, double period);

  [[nodiscard]] bool bounded() const noexcept { return !s_.empty(); }
  /// Distance from the path to the left boundary at station s [m] (+inf if unbounded).
  [[nodiscard]] double width_left(double s) const noexcept;
  /// Distance from the path to the right boundary at station s [m] (+inf if unbounded).
  [[nodiscard]] double width_right(double s) const noexcept;

 private:
  [[nodiscard]] double Interpolate(const std::vector<double>& w, double s) const noexcept;

  std::vector<double> s_, left_, right_;  ///< empty: unbounded
  double period_ = 0.0;
  internal::IntervalIndex index_;
};

class Path {
 public:
  /// A path from its node table (what the builders in builders.hpp produce):
  /// nodes[0].s == 0, s nondecreasing with nodes[i].s < nodes[i+2].s (at most
  /// two nodes share a station: the two sides of a curvature jump), all values
  /// finite, heading continuous (|Δψ| <= π between neighbours). Closed: the
  /// last node is the first one again, one lap later: same x, y (1e-6 m),
  /// ψ_last − ψ_first = 2π·winding (1e-6 rad). Throws InputError naming the node.
  Path(std::vector<PathSample> nodes, bool closed, Corridor corridor = Corridor());

  /// The path at station s [m] (closed: any real s, wrapped; open: straight
  /// extension beyond the ends).
  [[nodiscard]] PathSample Sample(double s) const noexcept;

  [[nodiscard]] double length() const noexcept { return length_; }  ///< L [m]
  [[nodiscard]] bool closed() const noexcept { return closed_; }
  /// Closed: turns per lap, (ψ(L) − ψ(0)) / 2π (±1 for a simple loop); open: 0.
  [[nodiscard]] int winding() const noexcept { return winding_; }
  /// Closed: s wrapped into [0, L); open: s unchanged.
  [[nodiscard]] double Wrap(double s) const noexcept;

  /// Closest point to (x, y) [m, world] searched locally around s_guess [m]:
  /// Newton from s_guess (steps <= 1 m, f'' > 0, 2–3 steps from a guess a
  /// few cm off); if that does not converge cleanly, a walk downhill in
  /// distance (steps <= 1 m) to the nearest local minimum, then a bracketed
  /// Newton. Never further than `window` [m] from s_guess (closed paths wrap;
  /// the window is capped at L/2). So a hairpin whose legs are closer than the
  /// window does not jump legs, and the result is continuous across the seam.
  /// Exact for the interpolated curve (to ~1e-10 m); if no minimum lies inside
  /// the window the window end is returned (e then is the signed distance
  /// along the normal there, not the distance to the path). Worst-case cost:
  /// about `window` / 1 m point evaluations (the walk).
  [[nodiscard]] Projection Project(double x, double y, double s_guess,
                                   double window) const noexcept;

  /// Global closest point (scan of all nodes, then the local search): for the
  /// first call, or to recover after losing track. O(number of nodes).
  [[nodiscard]] Projection ProjectGlobal(double x, double y) const noexcept;

  [[nodiscard]] const Corridor& corridor() const noexcept { return corridor_; }
  /// Attaches a road corridor (a build step; the geometry is unchanged).
  void set_corridor(Corridor corridor) noexcept { corridor_ = std::move(corridor); }

  /// The node table (builders' resampled spline / segment nodes).
  [[nodiscard]] std::size_t node_count() const noexcept { return nodes_.size(); }
  [[nodiscard]] PathSample node(std::size_t i) const noexcept { return nodes_[i].p; }

 private:
  struct Node {
    PathSample p;
    double cos_psi, sin_psi;  ///< of p.psi, cached for the position Hermite
    double inv_h;             ///< 1 / (distance to the next node); 0 for the last
  };
  struct PointJet {  ///< position and its first two s-derivatives
    double x, y, dx, dy, ddx, ddy;
  };
  [[nodiscard]] PointJet EvalPoint(double s) const noexcept;
  [[nodiscard]] double Clean(double s) const noexcept;

  std::vector<Node> nodes_;
  internal::IntervalIndex index_;
  bool closed_ = false;
  double length_ = 0.0;
  double inv_length_ = 0.0;
  int winding_ = 0;
  Corridor corridor_;
};

}  // namespace fmpc::geometry
