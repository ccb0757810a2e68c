#include "fmpc/control/common_cost.hpp"

#include <algorithm>
#include <cmath>

#include "fmpc/control/mpc.hpp"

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

double PlanCost(const ControllerOptions& options, const model::Reference& reference, double mu,
                const model::State& x0, const model::ReferencePoint& ref0, double vx,
                const Eigen::Matrix3Xd& forces) {
  const CommonCostWeights w = CommonWeights(options);
  const HorizonOptions& h = options.horizon;
  const int weighted =
      h.input_cost == InputCostHorizon::kPrediction ? h.prediction_steps : h.control_steps;
  const auto [vy_limit, yaw_limit] = SoftLimits(options.limits, mu, vx);
  Eigen::Matrix<double, 5, 1> x = x0;
  model::ReferencePoint ref = ref0;
  double cost = 0.0, vy_slack = 0.0, yaw_slack = 0.0;
  for (int i = 0; i < h.prediction_steps && i < forces.cols(); ++i) {
    const Eigen::Matrix<double, 3, 1> u = forces.col(i);
    if (i < weighted) {
      cost += InputStageCost<double>(w, u, model::ReferenceInput(ref, reference.params()));
    }
    const double s_next = ref.s + h.sample_time * (x(model::State::kV) + ref.v);
    x = model::Rk4StepOf<double>(x, u, ref, reference.params(), h.sample_time, kCommonRk4Substeps);
    ref = reference.At(s_next);
    cost += TrackingStageCost<double>(w, x);
    vy_slack = std::max(vy_slack, std::abs(x(model::State::kVy)) - vy_limit);
    yaw_slack = std::max(yaw_slack, std::abs(x(model::State::kGamma)) - yaw_limit);
  }
  const LimitOptions& limits = options.limits;
  return cost + w.slack_penalty * ((limits.lateral_velocity ? vy_slack : 0.0) +
                                   (limits.yaw_rate ? yaw_slack : 0.0));
}

}  // namespace fmpc::control
