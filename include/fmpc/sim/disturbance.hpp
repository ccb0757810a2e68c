// What the world does to the plant besides the actuators: the environment at
// one instant and station, evaluated by the runner every allocation period,
// handed to Plant::Advance and logged (DESIGN.md §12 lists the keys):
//
//   mu           road.mu, or the patch of road.patches under the CG's station
//   side_force   disturbance.side_force while start <= t < start + duration
//   yaw_moment   disturbance.yaw_moment, same window (duration 0: to the end)
//   grade, bank  road.grade, road.bank (uniform)
//   road_heading the path heading ψ_p at the CG's station (slope direction)
//
// The plants read the Environment fields they model (docs/vehicle.md §3.6):
// the twin-track plant all of them; the model-exact plant has no tyres and
// ignores μ. A new disturbance is its options (scenario.hpp), its field in
// vehicle::Environment and its term in Disturbances::At, here.
//
// The plant's μ is the true road; the controller, the MPC limits and the
// allocation use EstimatedMu(scenario) (scenario.hpp).
#pragma once

#include <vector>

#include "fmpc/sim/scenario.hpp"
#include "fmpc/vehicle/environment.hpp"

namespace fmpc::sim {

/// The plant's surroundings at one instant (the vehicle layer's type).
using Environment = vehicle::Environment;

class Disturbances {
 public:
  /// Copies what it needs from the scenario (allocates; options checked by
  /// the caller).
  explicit Disturbances(const Scenario& scenario);

  /// The environment at time t [s] with the CG at station s [m] on a path of
  /// heading road_heading [rad] there. noexcept, no allocation.
  [[nodiscard]] Environment At(double t, double s, double road_heading = 0.0) const noexcept;

 private:
  RoadOptions road_;
  DisturbanceOptions wind_;
};

}  // namespace fmpc::sim
