// Private helpers shared by the model sources: the heading relative to the
// path tangent and the tangential speed, computed once per call.
#pragma once

#include <cmath>

#include "fmpc/model/tracking_model.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::model::internal {

/// θ = ψ̃ + ψ_pv as sin/cos, and V = ṽ + v_r.
struct PathFrame {
  double sin_theta;
  double cos_theta;
  double speed;  ///< V [m/s]
};

inline PathFrame MakePathFrame(double psi_tilde, double v_tilde,
                               const ReferencePoint& ref) noexcept {
  const double theta = psi_tilde + ref.psi_pv;
  return {std::sin(theta), std::cos(theta), v_tilde + ref.v};
}

/// cos θ with |cos θ| floored at kMinAbsCosHeading (sign kept).
inline double FlooredCos(double cos_theta) noexcept {
  return std::abs(cos_theta) >= kMinAbsCosHeading ? cos_theta
                                                  : std::copysign(kMinAbsCosHeading, cos_theta);
}

/// ė consistent with (V, v_y): (v_y + V sin θ) / cos θ.
inline double ConsistentEdot(const PathFrame& f, double vy) noexcept {
  return (vy + f.speed * f.sin_theta) / FlooredCos(f.cos_theta);
}

}  // namespace fmpc::model::internal
