// The kinds of speed profile (docs/geometry.md §5). Each produces the node
// table (s, v, v', v'') of a SpeedProfile from its closed form or algorithm.
#include <Eigen/SparseLU>

#include <algorithm>
#include <cmath>
#include <complex>
#include <deque>
#include <numbers>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/options.hpp"
#include "spacing.hpp"

namespace fmpc::geometry {
namespace {

/// Curvature samples per speed-table cell when taking max |κ| over the cell.
constexpr int kCellSubsamples = 8;
/// A closed-path sine gets at least this many nodes per wavelength.
constexpr double kSineNodesPerWavelength = 32.0;

// ---- quintic smoothstep S(u) = 10u³ − 15u⁴ + 6u⁵ on [0, 1] (0 before, 1 after)
double Smoothstep(double u) {
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return 1.0;
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}
double SmoothstepSlope(double u) {  // S'(u)
  if (u <= 0.0 || u >= 1.0) return 0.0;
  return 30.0 * u * u * (1.0 - u) * (1.0 - u);
}
double SmoothstepIntegral(double u) {  // ∫_0^u S
  if (u <= 0.0) return 0.0;
  if (u >= 1.0) return u - 0.5;
  return u * u * u * u * (2.5 + u * (-3.0 + u));
}

/// Node stations covering [a, b]: every breakpoint, and even steps of at most
/// `spacing` between consecutive breakpoints (sorted, duplicates dropped).
/// Throws InputError (sample_spacing) for more than kMaxPathNodes stations.
std::vector<double> Stations(std::vector<double> breaks, double spacing) {
  std::sort(breaks.begin(), breaks.end());
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
  internal::CheckNodeCount(breaks.back() - breaks.front(), spacing, "sample_spacing",
                           "a speed table");
  std::vector<double> s{breaks.front()};
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const std::size_t n = internal::IntervalCount(breaks[i + 1] - breaks[i], spacing);
    for (std::size_t k = 1; k <= n; ++k) {
      s.push_back(k == n ? breaks[i + 1]
                         : breaks[i] + (breaks[i + 1] - breaks[i]) * static_cast<double>(k) / n);
    }
  }
  return s;
}

/// Node from the energy per mass E = v²/2 and its derivatives: v = √(2E),
/// v' = E'/v, v'' = (E'' − v'²)/v.
SpeedNode FromEnergy(double s, double e, double de, double dde) {
  const double v = std::sqrt(2.0 * e);
  const double dv = de / v;
  return {s, v, dv, (dde - dv * dv) / v};
}

[[noreturn]] void RejectOnClosed(SpeedType type) {
  ThrowInputError({"", 0, "type"},
                  "a periodic speed profile on a closed path (constant, sine, table, curvature)",
                  std::string("'") +
                      ChoiceToName(type, std::span<const ChoiceName<SpeedType>>(kSpeedTypeNames)) +
                      "'");
}

SpeedProfile RampTime(const SpeedOptions& o) {
  if (o.v1 == o.v0) return SpeedProfile({{0.0, o.v0, 0.0, 0.0}, {1.0, o.v0, 0.0, 0.0}}, 0.0);
  // E(s) = v0²/2 + a·(R(s; s_a) − R(s; s_b)), R = ∫ smoothstep of width `blend`
  // centred on the corners s_a (ramp start) and s_b (ramp end).
  const double s_a = o.v0 * o.t0;
  const double s_b = s_a + (o.v1 * o.v1 - o.v0 * o.v0) / (2.0 * o.accel);
  const double b = o.blend;
  const auto u = [&](double s, double c) { return (s - c) / b + 0.5; };
  std::vector<SpeedNode> nodes;
  for (const double s :
       Stations({s_a - 0.5 * b, s_a + 0.5 * b, s_b - 0.5 * b, s_b + 0.5 * b}, o.sample_spacing)) {
    const double e = 0.5 * o.v0 * o.v0 +
                     o.accel * b * (SmoothstepIntegral(u(s, s_a)) - SmoothstepIntegral(u(s, s_b)));
    const double de = o.accel * (Smoothstep(u(s, s_a)) - Smoothstep(u(s, s_b)));
    const double dde = o.accel * (SmoothstepSlope(u(s, s_a)) - SmoothstepSlope(u(s, s_b))) / b;
    nodes.push_back(FromEnergy(s, e, de, dde));
  }
  return SpeedProfile(std::move(nodes), 0.0);
}

SpeedProfile Sine(const SpeedOptions& o, const Path& path) {
  double wavelength = o.wavelength;
  double spacing = o.sample_spacing;
  if (path.closed()) {  // a whole number of periods per lap
    wavelength = path.length() / std::max(1.0, std::round(path.length() / o.wavelength));
    spacing = std::min(spacing, wavelength / kSineNodesPerWavelength);
  }
  const double k = 2.0 * std::numbers::pi / wavelength;
  const double phase = o.phase_deg * std::numbers::pi / 180.0;
  std::vector<SpeedNode> nodes;
  for (const double s : Stations({0.0, path.length()}, spacing)) {
    const double arg = k * s + phase;
    nodes.push_back({s, o.v0 + o.amplitude * std::sin(arg), o.amplitude * k * std::cos(arg),
                     -o.amplitude * k * k * std::sin(arg)});
  }
  return SpeedProfile(std::move(nodes), path.closed() ? path.length() : 0.0);
}

/// C² cubic spline through the table: node slopes m_i from
/// h_i m_{i−1} + 2(h_{i−1} + h_i) m_i + h_{i−1} m_{i+1} = 3(h_i δ_{i−1} + h_{i−1} δ_i);
/// open: m = 0 at both ends; closed: periodic with the lap.
/// `options` with its table stations in metres (table_s_unit: lap → × length).
SpeedOptions InMetres(const SpeedOptions& options, double length) {
  SpeedOptions o = options;
  if (o.table_s_unit != StationUnit::kLap) return o;
  for (std::size_t i = 0; i < o.table_s.size(); ++i) {
    if (!(o.table_s[i] >= 0.0 && o.table_s[i] <= 1.0)) {
      ThrowInputError({"", 0, "table_s[" + std::to_string(i) + "]"},
                      "a fraction of the path length in [0, 1] (table_s_unit: lap)",
                      NumberText(o.table_s[i]));
    }
    // The last station at 1 is exactly the length (the lap's end).
    o.table_s[i] = o.table_s[i] == 1.0 ? length : o.table_s[i] * length;
  }
  return o;
}

SpeedProfile Table(const SpeedOptions& options, const Path& path) {
  const bool periodic = path.closed();
  const double period = path.length();
  const SpeedOptions o = InMetres(options, period);
  // Closed: a last station at L (to 1e-9 L, e.g. L as printed in full) is the
  // lap's start again. With a station at 0 too, its speed must be the same
  // and it is dropped; else it becomes the station at 0.
  std::vector<double> s_lap, v_lap;
  const std::size_t last = o.table_s.size() - 1;  // CheckOptions: at least 2 stations
  const bool at_lap_end =
      periodic && o.table_s[last] >= period && o.table_s[last] <= period + 1e-9 * period;
  if (at_lap_end) {
    if (o.table_s[0] == 0.0) {
      if (o.table_v[last] != o.table_v[0]) {
        ThrowInputError({"", 0, "table_v[" + std::to_string(last) + "]"},
                        "the speed at s = 0 (table_v[0] = " + NumberText(o.table_v[0]) +
                            " m/s): table_s[" + std::to_string(last) + "] is the lap length",
                        NumberText(o.table_v[last]));
      }
      s_lap.assign(o.table_s.begin(), o.table_s.end() - 1);
      v_lap.assign(o.table_v.begin(), o.table_v.end() - 1);
    } else {
      s_lap.push_back(0.0);
      v_lap.push_back(o.table_v[last]);
      s_lap.insert(s_lap.end(), o.table_s.begin(), o.table_s.end() - 1);
      v_lap.insert(v_lap.end(), o.table_v.begin(), o.table_v.end() - 1);
    }
  }
  const std::vector<double>& s = at_lap_end ? s_lap : o.table_s;
  const std::vector<double>& v = at_lap_end ? v_lap : o.table_v;
  const int n = static_cast<int>(s.size());
  if (periodic) {
    for (int i = 0; i < n; ++i) {
      if (!(s[i] >= 0.0 && s[i] < period)) {
        const int index = at_lap_end && o.table_s[0] != 0.0 ? i - 1 : i;  // as written
        ThrowInputError({"", 0, "table_s[" + std::to_string(index) + "]"},
                        "a station in [0, " + NumberText(period) + "] (closed path; L is 0 again)",
                        NumberText(s[i]));
      }
    }
    if (n < 3) {
      ThrowInputError({"", 0, "table_s"}, "at least 3 points on a closed path", std::to_string(n));
    }
  }
  const auto h = [&](int i) {  // interval i → i+1 (periodic: the last wraps)
    return i + 1 < n ? s[i + 1] - s[i] : s[0] + period - s[n - 1];
  };
  const auto delta = [&](int i) { return (v[(i + 1) % n] - v[i]) / h(i); };
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    if (!periodic && (i == 0 || i == n - 1)) {
      entries.emplace_back(i, i, 1.0);  // clamped end: m = 0
      continue;
    }
    const int prev = (i + n - 1) % n, next = (i + 1) % n;
    const double hp = h(prev), hi = h(i);
    entries.emplace_back(i, prev, hi);
    entries.emplace_back(i, i, 2.0 * (hp + hi));
    entries.emplace_back(i, next, hp);
    rhs[i] = 3.0 * (hi * delta(prev) + hp * delta(i));
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(a);
  const Eigen::VectorXd m = lu.solve(rhs);
  if (lu.info() != Eigen::Success || !m.allFinite()) {
    ThrowInputError({"", 0, "table_s"}, "a solvable spline table", "a singular one");
  }
  // Cubic Hermite on interval i at offset u: value, slope, curvature.
  const auto cubic = [&](int i, double u) {
    const double hi = h(i), d = delta(i), ma = m[i], mb = m[(i + 1) % n];
    const double c2 = (3.0 * d - 2.0 * ma - mb) / hi;
    const double c3 = (ma + mb - 2.0 * d) / (hi * hi);
    return SpeedNode{0.0, v[i] + u * (ma + u * (c2 + u * c3)), ma + u * (2.0 * c2 + 3.0 * u * c3),
                     2.0 * c2 + 6.0 * c3 * u};
  };
  std::vector<SpeedNode> nodes;
  if (periodic && s[0] > 0.0) {  // the wrap interval supplies the node at s = 0
    SpeedNode at0 = cubic(n - 1, period - s[n - 1]);
    at0.s = 0.0;
    nodes.push_back(at0);
  }
  for (int i = 0; i < n; ++i) {
    SpeedNode node = (!periodic && i == n - 1) ? cubic(n - 2, h(n - 2)) : cubic(i, 0.0);
    node.s = s[i];
    nodes.push_back(node);
  }
  if (periodic) {
    SpeedNode end = nodes.front();
    end.s = period;
    nodes.push_back(end);
  }
  return SpeedProfile(std::move(nodes), periodic ? period : 0.0);
}

/// min of x[wrap(k + j)] over |j| <= reach, for every k: a monotone queue of
/// candidate indices over the window as it slides, O(size + reach) in all
/// (not O(size · reach): the cost stays linear in 1 / sample_spacing).
template <class Wrap>
std::vector<double> SlidingMinimum(const std::vector<double>& x, int reach, const Wrap& wrap) {
  const int size = static_cast<int>(x.size());
  std::vector<double> out(x.size());
  std::deque<int> window;  // positions p (x[wrap(p)] increasing), p in [k − reach, k + reach]
  int next = -reach;       // next position to enter the window
  for (int k = 0; k < size; ++k) {
    for (; next <= k + reach; ++next) {
      while (!window.empty() && x[wrap(window.back())] >= x[wrap(next)]) window.pop_back();
      window.push_back(next);
    }
    while (window.front() < k - reach) window.pop_front();
    out[k] = x[wrap(window.front())];
  }
  return out;
}

/// Σ_j w_j x[wrap(k + j)] / Σ_j w_j over |j| <= m with the Hann weights
/// w_j = 1 + cos(a j), a = π / (m + 1), for every k, in O(size + m): the sums
/// B_k = Σ x[k + j] and C_k = Σ x[k + j] e^{iaj} slide by one cell as
/// B_{k+1} = B_k − x[k − m] + x[k + m + 1] and
/// C_{k+1} = e^{−ia} (C_k − x[k − m] e^{−iam} + x[k + m + 1] e^{ia(m+1)}),
/// restarted from the direct sums every 2m + 1 cells (no drift of the rounding).
template <class Wrap>
std::vector<double> HannSmoothed(const std::vector<double>& x, int m, const Wrap& wrap) {
  using Complex = std::complex<double>;
  const double a = std::numbers::pi / (m + 1.0);
  double total = 0.0;
  for (int j = -m; j <= m; ++j) total += 1.0 + std::cos(a * j);
  const Complex back = std::polar(1.0, -a), leave = std::polar(1.0, -a * m),
                enter = std::polar(1.0, a * (m + 1.0));
  const int size = static_cast<int>(x.size());
  std::vector<double> out(x.size());
  double box = 0.0;
  Complex wave;
  for (int k = 0; k < size; ++k) {
    if (k % (2 * m + 1) == 0) {
      box = 0.0;
      wave = 0.0;
      for (int j = -m; j <= m; ++j) {
        box += x[wrap(k + j)];
        wave += x[wrap(k + j)] * std::polar(1.0, a * j);
      }
    } else {
      const double gone = x[wrap(k - 1 - m)], come = x[wrap(k + m)];
      box += come - gone;
      wave = back * (wave - gone * leave + come * enter);
    }
    out[k] = (box + wave.real()) / total;
  }
  return out;
}

/// Largest E = v²/2 under E ≤ min(v_max²/2, ay_max/(2|κ|)) and
/// ax_min ≤ dE/ds ≤ ax_max, then smoothed without leaving those limits:
///   1. cells of width Δ around the nodes s_k; E_lim,k from max |κ| in the cell;
///   2. erosion: Ê_k = min of E_lim over ±(m + 2) cells (m = smoothing/Δ);
///   3. forward–backward pass on Ê (periodic: from the global minimum, one lap);
///   4. discrete Hann kernel of half-width m (convex weights: keeps the slope
///      bounds and, thanks to 2., the level bound);
///   5. the result c_k are control points of a uniform cubic B-spline E(s):
///      C², every value a convex combination of 4 control points, every slope
///      one of control-point differences / Δ, so both limits hold for all s.
SpeedProfile Curvature(const SpeedOptions& o, const Path& path) {
  const bool periodic = path.closed();
  const double length = path.length();
  internal::CheckNodeCount(length, o.sample_spacing, "sample_spacing", "a speed table");
  const int n = static_cast<int>(internal::IntervalCount(length, o.sample_spacing));
  const double ds = length / n;
  const int cells = periodic ? n : n + 1;  // periodic: node n is node 0
  const auto wrap = [&](int k) {
    return periodic ? ((k % cells) + cells) % cells : std::clamp(k, 0, cells - 1);
  };
  const double e_cap = 0.5 * o.v_max * o.v_max;
  std::vector<double> limit(cells);
  for (int k = 0; k < cells; ++k) {
    double kappa_max = 0.0;
    for (int j = 0; j <= kCellSubsamples; ++j) {
      const double s = (k - 0.5 + static_cast<double>(j) / kCellSubsamples) * ds;
      if (!periodic && (s < 0.0 || s > length)) continue;
      kappa_max = std::max(kappa_max, std::abs(path.Sample(s).kappa));
    }
    limit[k] = kappa_max > 0.0 ? std::min(e_cap, o.ay_max / (2.0 * kappa_max)) : e_cap;
  }
  const int m = static_cast<int>(std::lround(o.smoothing / ds));
  std::vector<double> e = SlidingMinimum(limit, m + 2, wrap);
  const double up = o.ax_max * ds, down = -o.ax_min * ds;  // largest rise/fall per cell
  if (periodic) {  // from the global minimum (where E = Ê), once around each way
    const int start = static_cast<int>(std::min_element(e.begin(), e.end()) - e.begin());
    for (int j = 1; j < cells; ++j) {  // forward: accelerate at most ax_max
      e[wrap(start + j)] = std::min(e[wrap(start + j)], e[wrap(start + j - 1)] + up);
    }
    for (int j = 1; j < cells; ++j) {  // backward: brake at most |ax_min|
      e[wrap(start - j)] = std::min(e[wrap(start - j)], e[wrap(start - j + 1)] + down);
    }
  } else {
    for (int k = 1; k < cells; ++k) e[k] = std::min(e[k], e[k - 1] + up);
    for (int k = cells - 2; k >= 0; --k) e[k] = std::min(e[k], e[k + 1] + down);
  }
  const std::vector<double> c = HannSmoothed(e, m, wrap);
  std::vector<SpeedNode> nodes;
  for (int k = 0; k <= n; ++k) {
    const double cm = c[wrap(k - 1)], c0 = c[wrap(k)], cp = c[wrap(k + 1)];
    nodes.push_back(FromEnergy(k == n ? length : k * ds, (cm + 4.0 * c0 + cp) / 6.0,
                               (cp - cm) / (2.0 * ds), (cm - 2.0 * c0 + cp) / (ds * ds)));
  }
  return SpeedProfile(std::move(nodes), periodic ? length : 0.0);
}

}  // namespace

SpeedProfile BuildSpeedProfile(const SpeedOptions& options, const Path& path) {
  CheckOptions(options);
  const double length = path.length();
  switch (options.type) {
    case SpeedType::kConstant:
      return SpeedProfile({{0.0, options.v0, 0.0, 0.0}, {length, options.v0, 0.0, 0.0}},
                          path.closed() ? length : 0.0);
    case SpeedType::kRamp:
      if (path.closed()) RejectOnClosed(options.type);
      // The quintic Hermite with zero slope and curvature at both ends is the smoothstep.
      return SpeedProfile({{options.s0, options.v0, 0.0, 0.0}, {options.s1, options.v1, 0.0, 0.0}},
                          0.0);
    case SpeedType::kRampTime:
      if (path.closed()) RejectOnClosed(options.type);
      return RampTime(options);
    case SpeedType::kSine:
      return Sine(options, path);
    case SpeedType::kTable:
      return Table(options, path);
    case SpeedType::kCurvature:
      return Curvature(options, path);
  }
  return SpeedProfile({{0.0, options.v0, 0.0, 0.0}, {length, options.v0, 0.0, 0.0}}, 0.0);
}

}  // namespace fmpc::geometry
