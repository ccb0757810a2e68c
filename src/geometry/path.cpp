#include "fmpc/geometry/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "fmpc/common/error.hpp"
#include "hermite.hpp"
#include "tolerances.hpp"

namespace fmpc::geometry {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
/// Largest step of the projection's downhill walk [m]: short enough that a
/// walk cannot pass a distance minimum and the maximum beyond it in one step.
constexpr double kProjectMaxStep = 1.0;

/// The quintic Hermite jets of x(s) and y(s) on the node interval [a, b]
/// (length h) at u = s − s_a, from position, heading and curvature at the ends.
template <class Node>
std::pair<internal::Jet2, internal::Jet2> PositionJets(const Node& a, const Node& b, double h,
                                                       double u) noexcept {
  return {internal::Hermite5({a.p.x, a.cos_psi, -a.p.kappa * a.sin_psi},
                             {b.p.x, b.cos_psi, -b.p.kappa * b.sin_psi}, h, a.inv_h, u),
          internal::Hermite5({a.p.y, a.sin_psi, a.p.kappa * a.cos_psi},
                             {b.p.y, b.sin_psi, b.p.kappa * b.cos_psi}, h, a.inv_h, u)};
}
/// Smallest walk step [m]: below it the bracket is closed by Newton anyway.
constexpr double kProjectMinStep = 1e-3;
/// Fast-path Newton of the projection: iterations, and the step [m] below
/// which it has converged.
constexpr int kProjectFastIterations = 6;
constexpr double kProjectFastTolerance = 1e-10;
/// Newton iteration limits of the projection.
constexpr int kProjectMaxWalk = 100000;
constexpr int kProjectMaxNewton = 60;
constexpr double kProjectTolerance = 1e-13;  ///< relative step size at convergence

std::string NodeKey(std::size_t i) { return "nodes[" + std::to_string(i) + "]"; }

bool AllFinite(const PathSample& p) {
  return std::isfinite(p.s) && std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.psi) &&
         std::isfinite(p.kappa) && std::isfinite(p.dkappa) && std::isfinite(p.ddkappa);
}

}  // namespace

// ---------------------------------------------------------------- Corridor

Corridor Corridor::Constant(double width_left, double width_right) {
  const double left = width_left == 0.0 ? kInf : width_left;
  const double right = width_right == 0.0 ? kInf : width_right;
  if (!(width_left >= 0.0) || !std::isfinite(width_left)) {
    ThrowInputError({"", 0, "width_left"}, "a finite width >= 0", NumberText(width_left));
  }
  if (!(width_right >= 0.0) || !std::isfinite(width_right)) {
    ThrowInputError({"", 0, "width_right"}, "a finite width >= 0", NumberText(width_right));
  }
  Corridor c;
  if (left == kInf && right == kInf) return c;
  c.s_ = {0.0, 1.0};
  c.left_ = {left, left};
  c.right_ = {right, right};
  c.index_ = internal::IntervalIndex(c.s_);
  return c;
}

Corridor::Corridor(std::span<const double> s, std::span<const double> width_left,
                   std::span<const double> width_right, double period)
    : period_(period) {
  if (s.size() < 2) ThrowInputError({"", 0, "s"}, "at least 2 stations", std::to_string(s.size()));
  if (width_left.size() != s.size()) {
    ThrowInputError({"", 0, "width_left"}, std::to_string(s.size()) + " values",
                    std::to_string(width_left.size()));
  }
  if (width_right.size() != s.size()) {
    ThrowInputError({"", 0, "width_right"}, std::to_string(s.size()) + " values",
                    std::to_string(width_right.size()));
  }
  if (!(period >= 0.0) || !std::isfinite(period)) {
    ThrowInputError({"", 0, "period"}, "a finite period >= 0", NumberText(period));
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::string idx = "[" + std::to_string(i) + "]";
    if (!std::isfinite(s[i]) || (i > 0 && !(s[i] > s[i - 1]))) {
      ThrowInputError({"", 0, "s" + idx}, "finite, strictly increasing stations", NumberText(s[i]));
    }
    if (period > 0.0 && !(s[i] >= 0.0 && s[i] < period)) {
      ThrowInputError({"", 0, "s" + idx}, "a station in [0, period)", NumberText(s[i]));
    }
    if (!(width_left[i] >= 0.0) || !std::isfinite(width_left[i])) {
      ThrowInputError({"", 0, "width_left" + idx}, "a finite width >= 0",
                      NumberText(width_left[i]));
    }
    if (!(width_right[i] >= 0.0) || !std::isfinite(width_right[i])) {
      ThrowInputError({"", 0, "width_right" + idx}, "a finite width >= 0",
                      NumberText(width_right[i]));
    }
  }
  // Periodic: the table is closed by the last station one period earlier and
  // the first one a period later.
  const std::size_t n = s.size();
  const auto append = [&](double station, std::size_t i) {
    s_.push_back(station);
    left_.push_back(width_left[i]);
    right_.push_back(width_right[i]);
  };
  if (period > 0.0) append(s[n - 1] - period, n - 1);
  for (std::size_t i = 0; i < n; ++i) append(s[i], i);
  if (period > 0.0) append(s[0] + period, 0);
  index_ = internal::IntervalIndex(s_);
}

double Corridor::Interpolate(const std::vector<double>& w, double s) const noexcept {
  if (!std::isfinite(s)) s = 0.0;
  if (period_ > 0.0) s -= period_ * std::floor(s / period_);
  if (s <= s_.front()) return w.front();
  if (s >= s_.back()) return w.back();
  const std::size_t i = index_.Find(s);
  if (w[i] == w[i + 1]) return w[i];  // constant piece; an unbounded (+inf) side stays +inf
  const double t = (s - s_[i]) / (s_[i + 1] - s_[i]);
  return w[i] + t * (w[i + 1] - w[i]);
}

double Corridor::width_left(double s) const noexcept {
  return bounded() ? Interpolate(left_, s) : kInf;
}

double Corridor::width_right(double s) const noexcept {
  return bounded() ? Interpolate(right_, s) : kInf;
}

// -------------------------------------------------------------------- Path

Path::Path(std::vector<PathSample> nodes, bool closed, Corridor corridor)
    : closed_(closed), corridor_(std::move(corridor)) {
  if (nodes.size() < 2) {
    ThrowInputError({"", 0, "nodes"}, "at least 2 nodes", std::to_string(nodes.size()));
  }
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const PathSample& p = nodes[i];
    if (!AllFinite(p)) ThrowInputError({"", 0, NodeKey(i)}, "finite values", "a NaN or inf");
    if (i == 0 && p.s != 0.0) ThrowInputError({"", 0, NodeKey(i) + ".s"}, "0", NumberText(p.s));
    if (i > 0 && !(p.s >= nodes[i - 1].s)) {
      ThrowInputError({"", 0, NodeKey(i) + ".s"}, "a nondecreasing station", NumberText(p.s));
    }
    if (i > 1 && !(p.s > nodes[i - 2].s)) {
      ThrowInputError({"", 0, NodeKey(i) + ".s"}, "at most two nodes per station", NumberText(p.s));
    }
    if (i > 0 && std::abs(p.psi - nodes[i - 1].psi) > std::numbers::pi) {
      ThrowInputError({"", 0, NodeKey(i) + ".psi"}, "a continuous (unwrapped) heading",
                      NumberText(p.psi));
    }
  }
  length_ = nodes.back().s;
  if (!(length_ > 0.0)) ThrowInputError({"", 0, "nodes"}, "a positive length", NumberText(length_));
  if (closed_) {
    const internal::Closure closure = internal::MeasureClosure(nodes.front(), nodes.back());
    if (!closure.position_closes()) {
      ThrowInputError({"", 0, "closed"}, "a last node at the first (closed path)",
                      "a gap of " + NumberText(closure.gap) + " m");
    }
    if (!closure.heading_closes()) {
      ThrowInputError({"", 0, "closed"}, "a last heading = first + 2π·k (closed path)",
                      "a mismatch of " + NumberText(closure.mismatch) + " rad");
    }
    winding_ = closure.winding;
  }
  nodes_.reserve(nodes.size());
  std::vector<double> knots;
  knots.reserve(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const PathSample& p = nodes[i];
    const double h = i + 1 < nodes.size() ? nodes[i + 1].s - p.s : 0.0;
    nodes_.push_back({p, std::cos(p.psi), std::sin(p.psi), h > 0.0 ? 1.0 / h : 0.0});
    knots.push_back(p.s);
  }
  inv_length_ = 1.0 / length_;
  index_ = internal::IntervalIndex(std::move(knots));
}

double Path::Wrap(double s) const noexcept {
  if (!closed_) return s;
  double w = s - length_ * std::floor(s * inv_length_);
  if (w >= length_) w -= length_;  // s just below a multiple of L
  if (w < 0.0) w = 0.0;
  return w;
}

double Path::Clean(double s) const noexcept {
  if (std::isnan(s)) return 0.0;
  if (std::isinf(s)) return closed_ ? 0.0 : (s > 0.0 ? length_ : 0.0);
  return s;
}

PathSample Path::Sample(double s) const noexcept {
  s = Clean(s);
  double q = s;
  double psi_offset = 0.0;
  if (closed_) {
    const double laps = std::floor(s * inv_length_);
    q = s - laps * length_;
    double lap_count = laps;
    if (q >= length_) {
      q -= length_;
      lap_count += 1.0;
    }
    if (q < 0.0) q = 0.0;
    psi_offset = lap_count * kTwoPi * winding_;
  } else if (s < 0.0 || s > length_) {  // straight extension along the end tangent
    const Node& end = s < 0.0 ? nodes_.front() : nodes_.back();
    const double d = s - end.p.s;
    return {s, end.p.x + d * end.cos_psi, end.p.y + d * end.sin_psi, end.p.psi, 0.0, 0.0, 0.0};
  }
  const std::size_t i = index_.Find(q);
  const Node& a = nodes_[i];
  const Node& b = nodes_[i + 1];
  const double h = b.p.s - a.p.s;
  const double u = q - a.p.s;
  const internal::Jet3 psi =
      internal::Hermite7({a.p.psi, a.p.kappa, a.p.dkappa, a.p.ddkappa},
                         {b.p.psi, b.p.kappa, b.p.dkappa, b.p.ddkappa}, h, a.inv_h, u);
  const auto [x, y] = PositionJets(a, b, h, u);
  return {s, x.f, y.f, psi.f + psi_offset, psi.d1, psi.d2, psi.d3};
}

Path::PointJet Path::EvalPoint(double s) const noexcept {
  const double q = closed_ ? Wrap(s) : s;
  if (!closed_ && (q < 0.0 || q > length_)) {
    const Node& end = q < 0.0 ? nodes_.front() : nodes_.back();
    const double d = q - end.p.s;
    return {
        end.p.x + d * end.cos_psi, end.p.y + d * end.sin_psi, end.cos_psi, end.sin_psi, 0.0, 0.0};
  }
  const std::size_t i = index_.Find(q);
  const Node& a = nodes_[i];
  const Node& b = nodes_[i + 1];
  const double h = b.p.s - a.p.s;
  const double u = q - a.p.s;
  const auto [x, y] = PositionJets(a, b, h, u);
  return {x.f, y.f, x.d1, y.d1, x.d2, y.d2};
}

Projection Path::Project(double x, double y, double s_guess, double window) const noexcept {
  s_guess = Clean(s_guess);
  if (!std::isfinite(x) || !std::isfinite(y)) {
    const double s = Wrap(s_guess);
    return {s, 0.0, Sample(s)};
  }
  if (!(window >= 0.0)) window = 0.0;
  if (closed_) window = std::min(window, 0.5 * length_);
  const double lo = s_guess - window;
  const double hi = s_guess + window;
  // f(s) = ½|P(s) − q|²,  f'(s) = (P − q)·P',  f''(s) = P'·P' + (P − q)·P''.
  struct Slope {
    PointJet p;
    double f1, f2;  // f', f''
  };
  const auto slope = [&](double s) {
    const PointJet p = EvalPoint(s);
    const double dx = p.x - x, dy = p.y - y;
    return Slope{p, dx * p.dx + dy * p.dy, p.dx * p.dx + p.dy * p.dy + dx * p.ddx + dy * p.ddy};
  };
  // The result at station s: e = (q − P)·n, n = (−t_y, t_x) the left normal of
  // the unit tangent t = P'/|P'| (at the foot point de/ds = 0).
  const auto result = [&](const PointJet& p, double s) {
    const double e = ((y - p.y) * p.dx - (x - p.x) * p.dy) / std::hypot(p.dx, p.dy);
    const double s_out = Wrap(s);
    return Projection{s_out, e, Sample(s_out)};
  };
  // Fast path: plain Newton from the guess. Accepted only if every step is
  // short (<= kProjectMaxStep), f'' > 0 (a minimum, not a maximum), inside the
  // window, and it converges within kProjectFastIterations; otherwise the
  // robust downhill walk below decides. From a guess a few cm off (the 1 kHz
  // case) it converges in 2-3 steps.
  {
    double t = s_guess;
    for (int k = 0; k < kProjectFastIterations; ++k) {
      const Slope g = slope(t);
      if (!(g.f2 > 0.0)) break;
      const double step = -g.f1 / g.f2;
      if (!(std::abs(step) <= kProjectMaxStep) || t + step < lo || t + step > hi) break;
      if (std::abs(step) <= kProjectFastTolerance) return result(g.p, t + step);  // e at t
      t += step;
    }
  }
  double s = s_guess;
  Slope g = slope(s);
  double a = s, b = s;  // bracket of the minimum: f'(a) <= 0 <= f'(b)
  bool bracketed = g.f1 == 0.0;
  const double direction = g.f1 < 0.0 ? 1.0 : -1.0;  // downhill
  const double limit = direction > 0.0 ? hi : lo;
  for (int k = 0; k < kProjectMaxWalk && !bracketed && s != limit; ++k) {
    // Past the Newton estimate of the minimum (f'' floored: far from the curve's
    // centre of curvature f'' ~ 1), so the next probe usually brackets it.
    const double newton = std::abs(g.f1) / std::max(g.f2, 0.25);
    const double step = std::clamp(1.5 * newton, kProjectMinStep, kProjectMaxStep);
    const double next = direction > 0.0 ? std::min(s + step, hi) : std::max(s - step, lo);
    const Slope g_next = slope(next);
    if (direction * g_next.f1 >= 0.0) {
      a = direction > 0.0 ? s : next;
      b = direction > 0.0 ? next : s;
      bracketed = true;
    }
    s = next;
    g = g_next;
  }
  if (bracketed && a < b) {  // safeguarded Newton inside [a, b]
    for (int k = 0; k < kProjectMaxNewton; ++k) {
      const Slope h = slope(s);
      if (h.f1 < 0.0) a = s;
      if (h.f1 > 0.0) b = s;
      if (h.f1 == 0.0) break;
      double next = s - h.f1 / h.f2;
      if (!(h.f2 > 0.0) || !(next > a && next < b)) next = 0.5 * (a + b);
      const bool done = std::abs(next - s) <= kProjectTolerance * std::max(1.0, std::abs(s));
      s = next;
      if (done || b - a <= kProjectTolerance * std::max(1.0, std::abs(s))) break;
    }
  }
  return result(EvalPoint(s), s);
}

Projection Path::ProjectGlobal(double x, double y) const noexcept {
  if (!std::isfinite(x) || !std::isfinite(y)) return {0.0, 0.0, Sample(0.0)};
  std::size_t best = 0;
  double best_d2 = kInf;
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const double d2 =
        (nodes_[i].p.x - x) * (nodes_[i].p.x - x) + (nodes_[i].p.y - y) * (nodes_[i].p.y - y);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
    }
  }
  // The foot point lies within the distance to the best node (plus a node gap).
  const std::size_t next = std::min(best + 1, nodes_.size() - 1);
  const std::size_t prev = best > 0 ? best - 1 : 0;
  const double gap = nodes_[next].p.s - nodes_[prev].p.s;
  return Project(x, y, nodes_[best].p.s, std::sqrt(best_d2) + gap);
}

}  // namespace fmpc::geometry
