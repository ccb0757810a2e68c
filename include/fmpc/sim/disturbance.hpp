// What the world does to the plant besides the actuators: the environment at
// one instant and station, evaluated by the runner every allocation period
// and handed to Plant::Advance (DESIGN.md §12 lists the disturbance keys the
// robust-controller work adds).
//
// Today the environment is the road friction μ, uniform (road.mu). A new
// disturbance (a μ patch by station, side wind from a start time, grade,
// bank) is its options and its term in Disturbances::At, here; the plants read
// the Environment fields they model (the model-exact plant has no tyres and
// ignores μ).
//
// The plant's μ is the true road; the controller, the MPC limits and the
// allocation use the scenario's road.mu as their estimate.
#pragma once

#include "fmpc/sim/scenario.hpp"

namespace fmpc::sim {

/// The plant's surroundings at one instant.
struct Environment {
  double mu = 1.0;  ///< tyre-road friction under the vehicle [-]
};

class Disturbances {
 public:
  explicit Disturbances(const Scenario& scenario) noexcept : mu_(scenario.road.mu) {}

  /// The environment at time t [s] with the vehicle at station s [m].
  [[nodiscard]] Environment At(double /*t*/, double /*s*/) const noexcept { return {mu_}; }

 private:
  double mu_;
};

}  // namespace fmpc::sim
