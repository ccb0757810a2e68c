#include "fmpc/geometry/speed_profile.hpp"

#include <cmath>
#include <string>
#include <utility>

#include "fmpc/common/error.hpp"
#include "hermite.hpp"

namespace fmpc::geometry {
namespace {

/// A periodic table's last node must repeat the first to this tolerance.
constexpr double kPeriodicTolerance = 1e-9;

std::string NodeKey(std::size_t i, const char* field) {
  return "nodes[" + std::to_string(i) + "]." + field;
}

}  // namespace

SpeedProfile::SpeedProfile(std::vector<SpeedNode> nodes, double period)
    : nodes_(std::move(nodes)), period_(period) {
  if (nodes_.size() < 2) {
    ThrowInputError({"", 0, "nodes"}, "at least 2 nodes", std::to_string(nodes_.size()));
  }
  if (!(period >= 0.0) || !std::isfinite(period)) {
    ThrowInputError({"", 0, "period"}, "a finite period >= 0", NumberText(period));
  }
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const SpeedNode& n = nodes_[i];
    if (!std::isfinite(n.s) || (i > 0 && !(n.s > nodes_[i - 1].s))) {
      ThrowInputError({"", 0, NodeKey(i, "s")}, "finite, strictly increasing stations",
                      NumberText(n.s));
    }
    if (!(n.v >= 0.0) || !std::isfinite(n.v)) {
      ThrowInputError({"", 0, NodeKey(i, "v")}, "a finite speed >= 0", NumberText(n.v));
    }
    if (!std::isfinite(n.dv))
      ThrowInputError({"", 0, NodeKey(i, "dv")}, "a finite number", NumberText(n.dv));
    if (!std::isfinite(n.ddv))
      ThrowInputError({"", 0, NodeKey(i, "ddv")}, "a finite number", NumberText(n.ddv));
  }
  if (period_ > 0.0) {
    const SpeedNode& a = nodes_.front();
    const SpeedNode& b = nodes_.back();
    if (a.s != 0.0 || std::abs(b.s - period_) > kPeriodicTolerance * period_) {
      ThrowInputError({"", 0, "nodes"}, "stations spanning [0, period] (periodic)",
                      "[" + NumberText(a.s) + ", " + NumberText(b.s) + "]");
    }
    const double scale = 1.0 + std::abs(a.v);
    if (std::abs(b.v - a.v) > kPeriodicTolerance * scale ||
        std::abs(b.dv - a.dv) > kPeriodicTolerance * scale ||
        std::abs(b.ddv - a.ddv) > kPeriodicTolerance * scale) {
      ThrowInputError({"", 0, "nodes"}, "a last node equal to the first (periodic)",
                      "v = " + NumberText(b.v) + " vs " + NumberText(a.v));
    }
    nodes_.back() = {period_, a.v, a.dv, a.ddv};
  }
  std::vector<double> knots;
  knots.reserve(nodes_.size());
  for (const SpeedNode& n : nodes_) knots.push_back(n.s);
  index_ = internal::IntervalIndex(std::move(knots));
}

SpeedSample SpeedProfile::Sample(double s) const noexcept {
  if (!std::isfinite(s)) s = 0.0;
  if (period_ > 0.0) {
    s -= period_ * std::floor(s / period_);
    if (s >= period_ || s < 0.0) s = 0.0;
  } else if (s < nodes_.front().s) {
    return {nodes_.front().v, 0.0, 0.0};
  } else if (s > nodes_.back().s) {
    return {nodes_.back().v, 0.0, 0.0};
  }
  const std::size_t i = index_.Find(s);
  const SpeedNode& a = nodes_[i];
  const SpeedNode& b = nodes_[i + 1];
  const internal::Jet2 v = internal::Hermite5({a.v, a.dv, a.ddv}, {b.v, b.dv, b.ddv}, b.s - a.s,
                                              1.0 / (b.s - a.s), s - a.s);
  return {v.f, v.d1, v.d2};
}

}  // namespace fmpc::geometry
