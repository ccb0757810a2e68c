#include "fmpc/control/common_cost.hpp"

#include <algorithm>
#include <cmath>

namespace fmpc::control {

CommonCostWeights CommonWeights(const ControllerOptions& options) noexcept {
  const LtvOptions& l = options.ltv;
  return {Eigen::Vector3d(l.q_e, l.q_psi, l.q_v), Eigen::Vector3d(l.r_fx, l.r_fy, l.r_mz),
          options.limits.slack_penalty};
}

double ClosedLoopStageCost(const CommonCostWeights& w, const model::State& x, const model::Input& u,
                           const model::Input& u_ref,
                           const std::array<double, 2>& limits) noexcept {
  const Eigen::Matrix<double, 5, 1>& xs = x;
  const Eigen::Matrix<double, 3, 1>& us = u;
  const double violation =
      std::max(0.0, std::abs(x.vy()) - limits[0]) + std::max(0.0, std::abs(x.gamma()) - limits[1]);
  return TrackingStageCost<double>(w, xs) + InputStageCost<double>(w, us, u_ref) +
         w.slack_penalty * violation;
}

}  // namespace fmpc::control
