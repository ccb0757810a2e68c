// Quintic smoothing spline of planar points and its arc-length resampling
// (private to geometry; docs/geometry.md §2.2).
#pragma once

#include <Eigen/Core>

#include <array>
#include <span>
#include <vector>

#include "fmpc/geometry/path.hpp"

namespace fmpc::geometry::internal {

/// A planar quintic B-spline curve P(t), t ∈ [t_begin, t_end] (periodic: the
/// curve repeats with period t_end − t_begin).
class QuinticCurve {
 public:
  static constexpr int kDegree = 5;

  /// Minimiser of Σ_i |P(t_i) − p_i|² + λ ∫ |P'''(t)|² dt with t_i the
  /// cumulative chord lengths of the points (periodic: including the closing
  /// chord, so the curve is a closed C⁴ loop). Preconditions (checked by the
  /// caller): >= 3 points, consecutive points distinct, λ > 0.
  /// Throws InputError (key "smoothing") if the system cannot be solved.
  static QuinticCurve FitSmoothing(std::span<const double> x, std::span<const double> y,
                                   bool periodic, double lambda);

  [[nodiscard]] double t_begin() const { return knots_[kDegree]; }
  [[nodiscard]] double t_end() const { return knots_[knots_.size() - 1 - kDegree]; }
  [[nodiscard]] bool periodic() const { return periodic_; }
  /// Knots of the parameter domain (the data parameters t_i; periodic: plus t_end).
  [[nodiscard]] std::vector<double> DomainKnots() const;

  /// P and its first `order` (<= 4) derivatives with respect to t at t.
  void Eval(double t, int order, std::array<Eigen::Vector2d, 5>& out) const;

 private:
  [[nodiscard]] int FindSpan(double t) const;
  [[nodiscard]] int ControlIndex(int k) const;

  std::vector<double> knots_;  ///< full knot vector (periodic: extended by kDegree each side)
  std::vector<Eigen::Vector2d> control_;
  int controls_ = 0;  ///< distinct control points (periodic: n, open: n + kDegree − 1)
  bool periodic_ = false;
};

/// Nodes of the curve resampled at equal arc-length steps of at most
/// `spacing` [m]: x, y, unwrapped ψ, κ, κ', κ'' from the spline derivatives.
/// Periodic: the last node closes the loop (same point, ψ + 2π·winding).
/// Throws InputError (key "smoothing") where the curve has a cusp.
std::vector<PathSample> ResampleByArcLength(const QuinticCurve& curve, double spacing);

}  // namespace fmpc::geometry::internal
