// A scenario: everything one closed-loop (or open-loop) run is built from.
// Loaded from YAML by fmpc::io::LoadScenario; each section is the options
// struct of the component it configures (docs/scenario_keys.md lists the keys).
//
//   name, description
//   vehicle:    file (a vehicles/*.yaml name or path) + any VehicleParams key as an override
//   road:       RoadOptions (friction, patches, grade, bank)
//   path:       geometry::PathOptions       speed: geometry::SpeedOptions
//   reference:  ReferenceOptions (sideslip amendment)
//   initial:    InitialOptions
//   controller: control::ControllerOptions  allocation: control::AllocationOptions
//   sim:        SimOptions                  maneuver: vehicle::ManeuverOptions (open loop)
//   plant:      PlantOptions (plant/model mismatch)
//   disturbance: DisturbanceOptions (side wind)
#pragma once

#include <span>
#include <string>
#include <vector>

#include "fmpc/common/options.hpp"
#include "fmpc/control/allocation.hpp"
#include "fmpc/control/options.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/vehicle/maneuver.hpp"
#include "fmpc/vehicle/params.hpp"

namespace fmpc::sim {

/// Range of a road friction coefficient [-] (road.mu, a patch's mu).
inline constexpr FieldSpec kRoadMuSpec{
    .unit = "-", .doc = "tyre-road friction coefficient", .min = 0.05, .max = 2.0};

/// A stretch of road with its own friction: μ = mu for s_start <= s < s_end.
struct FrictionPatch {
  double s_start = 0.0;  ///< first station of the patch [m]
  double s_end = 0.0;    ///< station where the patch ends [m]
  double mu = 1.0;       ///< friction on the patch [-]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("s_start", self.s_start,
            {.unit = "m", .doc = "station where the patch starts", .min = 0.0, .required = true});
    v.Field("s_end", self.s_end,
            {.unit = "m", .doc = "station where the patch ends (> s_start)", .required = true});
    FieldSpec mu = kRoadMuSpec;
    mu.doc = "friction on the patch";
    mu.required = true;
    v.Field("mu", self.mu, mu);
  }
};

/// The road: friction (uniform, with patches by station) and slope.
struct RoadOptions {
  double mu = 1.0;                     ///< tyre-road friction coefficient off the patches [-]
  double grade = 0.0;                  ///< grade θ, + uphill along the path [rad]
  double bank = 0.0;                   ///< bank φ, + left side up [rad]
  std::vector<FrictionPatch> patches;  ///< friction patches by station, in order, disjoint

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mu", self.mu, kRoadMuSpec);
    v.Field("grade", self.grade,
            {.unit = "rad", .doc = "road grade, + uphill", .min = -0.5, .max = 0.5});
    v.Field("bank", self.bank,
            {.unit = "rad", .doc = "road bank, + left side up", .min = -0.5, .max = 0.5});
    v.List("patches", self.patches,
           {.doc = "friction patches {s_start, s_end, mu} by station, in order, not overlapping"});
  }
  /// Each patch s_start < s_end, and each starts at or after the previous end;
  /// throws InputError naming the key (patches.1.s_end).
  void Validate() const;
  /// The true friction at station s [m] (a patch's mu or mu). noexcept, no allocation.
  [[nodiscard]] double MuAt(double s) const noexcept;
};

/// How the simulated vehicle differs from the nominal vehicle that the
/// controller, the allocation and the MPC limits use (docs/vehicle.md §3.6
/// says which plant applies which).
struct PlantOptions {
  double mass_scale = 1.0;                 ///< plant mass / nominal mass [-]
  double yaw_inertia_scale = 1.0;          ///< plant I_z / nominal I_z [-]
  double cornering_stiffness_scale = 1.0;  ///< every tyre's lateral slip stiffness [-]
  double cg_shift = 0.0;                   ///< CG moved forward (l_f + d, l_r − d) [m]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mass_scale", self.mass_scale,
            {.unit = "-", .doc = "plant mass over the nominal mass", .min = 0.2, .max = 5.0});
    v.Field("yaw_inertia_scale", self.yaw_inertia_scale,
            {.unit = "-", .doc = "plant yaw inertia over the nominal", .min = 0.2, .max = 5.0});
    v.Field("cornering_stiffness_scale", self.cornering_stiffness_scale,
            {.unit = "-",
             .doc = "every tyre's cornering stiffness (peak slip by its inverse)",
             .min = 0.2,
             .max = 5.0});
    v.Field("cg_shift", self.cg_shift,
            {.unit = "m",
             .doc = "plant CG moved forward (wheelbase kept, load split follows)",
             .min = -2.0,
             .max = 2.0});
  }
};

/// External force and moment on the body (side wind), from `start` for
/// `duration` (0: to the end).
struct DisturbanceOptions {
  double side_force = 0.0;  ///< at the CG, body +y (left) [N]
  double yaw_moment = 0.0;  ///< + counter-clockwise [N m]
  double start = 0.0;       ///< time the wind starts [s]
  double duration = 0.0;    ///< how long it blows [s]; 0: to the end of the run

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("side_force", self.side_force,
            {.unit = "N", .doc = "side force at the CG, + left", .min = -1e5, .max = 1e5});
    v.Field("yaw_moment", self.yaw_moment,
            {.unit = "N m", .doc = "yaw moment, + counter-clockwise", .min = -1e5, .max = 1e5});
    v.Field("start", self.start,
            {.unit = "s", .doc = "time the side force and moment start", .min = 0.0});
    v.Field("duration", self.duration,
            {.unit = "s", .doc = "how long they act (0: to the end)", .min = 0.0});
  }
};

struct ReferenceOptions {
  bool sideslip_amendment = true;  ///< desired yaw includes ψ_pv of paper (9)
  /// C_y of (9), one tyre [N/rad]; 0: from the vehicle's tyre model (half the
  /// rear axle's cornering stiffness at static load).
  double cornering_stiffness = 0.0;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("sideslip_amendment", self.sideslip_amendment,
            {.doc = "desired yaw includes the steady-state sideslip psi_pv (paper eq. 9)"});
    v.Field("cornering_stiffness", self.cornering_stiffness,
            {.unit = "N/rad", .doc = "C_y of eq. 9 (0: from the tyre model)", .min = 0.0});
  }
};

/// Initial state, relative to the reference.
struct InitialOptions {
  double s = 0.0;              ///< station [m]
  double e = 0.0;              ///< lateral offset, + left [m]
  double heading_error = 0.0;  ///< ψ − ψ_p(s) [rad] (the CSV's heading_error also subtracts ψ_pv)
  double vx = -1.0;            ///< body longitudinal speed [m/s]; < 0: v_r(s)
  double vy = 0.0;             ///< [m/s]
  double yaw_rate = 0.0;       ///< [rad/s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("s", self.s, {.unit = "m", .doc = "initial station", .min = 0.0});
    v.Field("e", self.e,
            {.unit = "m", .doc = "initial lateral offset (+ left)", .min = -50.0, .max = 50.0});
    v.Field("heading_error", self.heading_error,
            {.unit = "rad",
             .doc = "initial yaw minus path heading (psi_pv not subtracted)",
             .min = -3.2,
             .max = 3.2});
    v.Field("vx", self.vx,
            {.unit = "m/s",
             .doc = "initial speed (negative: the reference speed)",
             .min = -1.0,
             .max = 100.0});
    v.Field("vy", self.vy,
            {.unit = "m/s", .doc = "initial lateral velocity", .min = -20.0, .max = 20.0});
    v.Field("yaw_rate", self.yaw_rate,
            {.unit = "rad/s", .doc = "initial yaw rate", .min = -5.0, .max = 5.0});
  }
};

enum class PlantKind {
  kTwinTrack,    ///< the twin-track 4WIS-4WIA plant with tyres and the allocation
  kKinodynamic,  ///< model (3)-(7) itself, driven by the global forces (model-exact)
};
inline constexpr ChoiceName<PlantKind> kPlantKindNames[] = {
    {"twin_track", PlantKind::kTwinTrack}, {"kinodynamic", PlantKind::kKinodynamic}};

/// Gaussian measurement noise (standard deviations; 0 = none), seeded.
struct NoiseOptions {
  double position = 0.0;  ///< on X and Y [m]
  double heading = 0.0;   ///< on ψ [rad]
  double velocity = 0.0;  ///< on v_x and v_y [m/s]
  double yaw_rate = 0.0;  ///< on γ [rad/s]
  int seed = 1;           ///< random seed (the same seed gives the same run)

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("position", self.position,
            {.unit = "m", .doc = "std of X, Y noise", .min = 0.0, .max = 10.0});
    v.Field("heading", self.heading,
            {.unit = "rad", .doc = "std of yaw noise", .min = 0.0, .max = 1.0});
    v.Field("velocity", self.velocity,
            {.unit = "m/s", .doc = "std of v_x, v_y noise", .min = 0.0, .max = 10.0});
    v.Field("yaw_rate", self.yaw_rate,
            {.unit = "rad/s", .doc = "std of yaw-rate noise", .min = 0.0, .max = 1.0});
    v.Field("seed", self.seed, {.doc = "random seed", .min = 0, .max = 2147483647});
  }
  [[nodiscard]] bool enabled() const noexcept {
    return position > 0 || heading > 0 || velocity > 0 || yaw_rate > 0;
  }
};

struct SimOptions {
  double duration = 10.0;            ///< simulated time [s] (open paths also end at their end)
  double dt = 0.001;                 ///< plant integration step [s]
  double allocation_period = 0.001;  ///< allocation (and continuous flat map) period [s]
  double log_period = 0.01;          ///< log row period, a multiple of allocation_period [s]
  PlantKind plant = PlantKind::kTwinTrack;
  bool computation_delay = false;  ///< the MPC uses the measurement of one sample earlier
  double max_lateral_error = 5.0;  ///< |e| beyond this ends the run as diverged [m]
  double laps = 0.0;               ///< closed paths: end after this many laps (0: at duration)
  NoiseOptions noise;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("duration", self.duration,
            {.unit = "s", .doc = "simulated time", .min = 0.001, .max = 3600.0});
    v.Field("dt", self.dt,
            {.unit = "s", .doc = "plant integration step", .min = 1e-5, .max = 0.01});
    v.Field("allocation_period", self.allocation_period,
            {.unit = "s", .doc = "allocation period (a multiple of dt)", .min = 1e-5, .max = 0.1});
    v.Field("log_period", self.log_period,
            {.unit = "s",
             .doc = "log row period (a multiple of allocation_period; metrics use every step)",
             .min = 1e-5,
             .max = 10.0});
    v.Choice("plant", self.plant, std::span(kPlantKindNames),
             {.doc = "twin_track (tyres, allocation) or kinodynamic (model-exact)"});
    v.Field("computation_delay", self.computation_delay,
            {.doc = "MPC computes from the measurement one sample old"});
    v.Field("max_lateral_error", self.max_lateral_error,
            {.unit = "m", .doc = "|e| that ends the run as diverged", .min = 0.01});
    v.Field("laps", self.laps,
            {.unit = "-",
             .doc = "closed paths: laps after which the run ends (0: duration only)",
             .min = 0.0,
             .max = 1000.0});
    v.Section("noise", self.noise);
  }
  void Validate() const;
};

struct Scenario {
  std::string name;
  std::string description;
  std::string vehicle_file = "c_class";  ///< as written; resolved by io
  vehicle::VehicleParams vehicle;        ///< loaded from vehicle_file, then overridden
  RoadOptions road;
  geometry::PathOptions path;
  geometry::SpeedOptions speed;
  ReferenceOptions reference;
  InitialOptions initial;
  control::ControllerOptions controller;
  control::AllocationOptions allocation;
  SimOptions sim;
  PlantOptions plant;
  DisturbanceOptions disturbance;
  vehicle::ManeuverOptions maneuver;

  /// Every section but `vehicle` (which io reads from its file first).
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("name", self.name, {.doc = "scenario name"});
    v.Field("description", self.description, {.doc = "one-line description"});
    v.Section("road", self.road);
    v.Section("path", self.path);
    v.Section("speed", self.speed);
    v.Section("reference", self.reference);
    v.Section("initial", self.initial);
    v.Section("controller", self.controller);
    v.Section("allocation", self.allocation);
    v.Section("sim", self.sim);
    v.Section("plant", self.plant);
    v.Section("disturbance", self.disturbance);
    v.Section("maneuver", self.maneuver);
  }
  /// Cross-section checks (MPC sample a multiple of the allocation period,
  /// allocation period a multiple of dt); throws InputError naming the key.
  void Validate() const;
};

/// The friction the controller, its MPC limits and the allocation assume:
/// controller.mu_estimate, or road.mu when that is 0. (The tyres see the true
/// road: RoadOptions::MuAt.)
[[nodiscard]] inline double EstimatedMu(const Scenario& scenario) noexcept {
  return scenario.controller.mu_estimate > 0.0 ? scenario.controller.mu_estimate : scenario.road.mu;
}

}  // namespace fmpc::sim
