// The multi-rate closed loop (DESIGN.md §9): plant every dt (1 ms), the
// allocation and the continuous flat map every allocation period (1 ms), the
// MPC every T_s. Full state feedback from the plant, optionally with seeded
// measurement noise and a one-sample computation delay.
//
//   ScenarioRunner runner(scenario);          // builds path, profile, reference
//   RunOutput out = runner.Run(ControllerKind::kFmpc);
//
// One LogRow per allocation step. A run ends when the duration is reached or
// an open path's end is passed (completed), or early when the state becomes
// non-finite, |e| exceeds sim.max_lateral_error, or the CG leaves the road
// corridor (not completed); the rows up to the end are kept either way.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "fmpc/model/reference.hpp"
#include "fmpc/sim/log.hpp"
#include "fmpc/sim/metrics.hpp"
#include "fmpc/sim/scenario.hpp"

namespace fmpc::sim {

enum class ControllerKind {
  kFmpc,      ///< FMPC, continuous flat feedforward
  kFmpcHeld,  ///< FMPC, forces held for T_s (the paper)
  kLtv,       ///< LTV MPC
  kOpenLoop,  ///< the scenario's manoeuvre, no controller
};
inline constexpr ChoiceName<ControllerKind> kControllerKindNames[] = {
    {"fmpc", ControllerKind::kFmpc},
    {"fmpc_held", ControllerKind::kFmpcHeld},
    {"ltv", ControllerKind::kLtv},
    {"open_loop", ControllerKind::kOpenLoop}};

/// Human-readable label of a controller kind, e.g. "FMPC (continuous flat feedforward)".
const char* ControllerLabel(ControllerKind kind) noexcept;

struct RunOutput {
  std::string controller;    ///< kControllerKindNames name
  std::string label;         ///< ControllerLabel
  std::vector<LogRow> rows;  ///< one per allocation step
  Metrics metrics;
};

/// One row of reference.csv.
struct ReferenceRow {
  double s, x, y, psi, kappa, v_ref, width_left, width_right;
};

/// Called about every 0.1 s of simulated time with (t, duration) [s].
using ProgressFn = std::function<void(double, double)>;

class ScenarioRunner {
 public:
  /// Validates the scenario and builds the path, speed profile and reference.
  /// Throws InputError naming the key.
  explicit ScenarioRunner(const Scenario& scenario);

  /// Throws InputError if `kind` cannot run on this scenario (open loop needs
  /// the twin-track plant). Run calls it; callers running several kinds can
  /// call it for all of them first.
  void Check(ControllerKind kind) const;

  [[nodiscard]] RunOutput Run(ControllerKind kind, const ProgressFn& progress = {}) const;

  [[nodiscard]] const Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const model::Reference& reference() const noexcept { return *reference_; }
  /// The reference sampled every `spacing` [m] (reference.csv).
  [[nodiscard]] std::vector<ReferenceRow> ReferenceTable(double spacing = 0.5) const;

 private:
  Scenario scenario_;
  std::unique_ptr<model::Reference> reference_;
};

/// The model parameters of the tracking model for a vehicle (mass, inertia,
/// axle distances; C_y from the tyre model unless given).
model::ModelParams ModelParamsFor(const vehicle::VehicleParams& vehicle,
                                  const ReferenceOptions& reference);

}  // namespace fmpc::sim
