// The simulated vehicle as one part of the closed loop (DESIGN.md §8, §9):
// whatever turns the controller's global forces into motion. Two plants exist:
//
//   twin_track   the twin-track 4WIS-4WIA plant with tyres, behind the control
//                allocation (forces -> per-wheel steer and torque); without a
//                controller it is driven by the scenario's open-loop manoeuvre;
//   kinodynamic  the tracking model (3)-(7) itself, driven by the forces
//                directly (model-exact; see kinodynamic_plant.hpp).
//
// Per allocation period the runner calls, in this order:
//   m = plant.Measure(t);            the true pose and body velocities
//   plant.Command(u, open_loop, t);  the actuator commands for this period
//   plant.Log(row, u);               the plant's log columns
//   ok = plant.Advance(force_law, environment);   integrate one allocation period
// Measure, Command, Log and Advance are noexcept and allocation-free.
//
// The plant may differ from the controller's model (PlantVehicle below), and
// it integrates in the environment the runner hands to Advance (the true μ,
// side wind, grade and bank: disturbance.hpp).
//
// A new plant: a class implementing Plant, its case in MakePlant (both in
// src/sim/plants.cpp) and its name in kPlantKindNames (scenario.hpp).
#pragma once

#include <memory>

#include "fmpc/control/controller.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/model/types.hpp"
#include "fmpc/sim/disturbance.hpp"
#include "fmpc/sim/log.hpp"
#include "fmpc/sim/scenario.hpp"
#include "fmpc/vehicle/params.hpp"

namespace fmpc::sim {

/// The forces a plant applies while it integrates one allocation period: the
/// controller's Force() at every integrator stage (continuous flat
/// feedforward on the model-exact plant), or the period's force held.
struct ForceLaw {
  control::Controller* controller = nullptr;  ///< evaluated per stage when `continuous`
  model::Input held = model::Input::Zero();   ///< the period's force otherwise
  bool continuous = false;

  [[nodiscard]] model::Input operator()(const control::Measurement& m) const noexcept {
    return continuous ? controller->Force(m) : held;
  }
};

/// The loop's rates: plant step dt, allocation period T_a, MPC period T_s.
struct Rates {
  double allocation_period = 0.001;  ///< T_a [s]
  int plant_steps = 1;               ///< dt steps per allocation period
  int mpc_every = 50;                ///< allocation periods per MPC sample
  long steps = 0;                    ///< allocation periods in sim.duration
};

/// The rates of a scenario; throws InputError naming the key unless T_a is a
/// whole multiple of dt and T_s a whole multiple of T_a.
[[nodiscard]] Rates RatesOf(const Scenario& scenario);

class Plant {
 public:
  Plant() = default;
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;
  virtual ~Plant() = default;

  /// Puts the vehicle at the scenario's initial state relative to r0 = the
  /// reference at initial.s, with body speed vx0 [m/s].
  virtual void Reset(const InitialOptions& initial, const model::ReferencePoint& r0,
                     double vx0) = 0;
  /// The true pose and body velocities, stamped t [s].
  [[nodiscard]] virtual control::Measurement Measure(double t) const noexcept = 0;
  /// Decides the actuator commands of this period: from the global forces u
  /// [N, N, N m], or, when open_loop, from the manoeuvre at t [s].
  virtual void Command(const model::Input& u, bool open_loop, double t) noexcept = 0;
  /// The plant's columns of the row (accelerations, achieved forces, wheels)
  /// at the current state with commanded forces u.
  virtual void Log(LogRow& row, const model::Input& u) const noexcept = 0;
  /// Integrates one allocation period in `environment` (disturbance.hpp).
  /// False if the state became non-finite.
  virtual bool Advance(const ForceLaw& force, const Environment& environment) noexcept = 0;
};

/// The vehicle the plants simulate: the scenario's (nominal) vehicle with
/// plant.* applied: mass × mass_scale, I_z × yaw_inertia_scale, every tyre's
/// cornering stiffness × cornering_stiffness_scale (WithCorneringStiffnessScale),
/// l_f + cg_shift and l_r − cg_shift (wheelbase kept; the static loads follow).
/// A plant that differs also gets its slip floors raised where its faster
/// modes need it for RK4 at sim.dt (vehicle::WithStableSlipFloors).
/// The controller, the allocation and the MPC limits keep scenario.vehicle.
/// Throws InputError naming plant.cg_shift when the CG leaves the wheelbase.
[[nodiscard]] vehicle::VehicleParams PlantVehicle(const Scenario& scenario);

/// The plant sim.plant names, for `reference` (kept by reference: it must
/// outlive the plant). Both take PlantVehicle(scenario): the twin-track plant
/// all of it, the model-exact plant its mass and yaw inertia.
[[nodiscard]] std::unique_ptr<Plant> MakePlant(const Scenario& scenario,
                                               const model::Reference& reference,
                                               const Rates& rates);

}  // namespace fmpc::sim
