// The multi-rate closed loop (DESIGN.md §9): plant every dt (1 ms), the
// allocation and the continuous flat map every allocation period (1 ms), the
// MPC every T_s. Full state feedback from the plant, optionally with seeded
// measurement noise and a one-sample computation delay.
//
//   ScenarioRunner runner(scenario);          // builds path, profile, reference
//   RunOutput out = runner.Run("fmpc");       // a control::Controllers() name or "open_loop"
//
// One LogRow per sim.log_period (and the last step's), while the metrics see
// every allocation step. A run ends when the duration is reached or
// an open path's end is passed (completed), or early when the state becomes
// non-finite, |e| exceeds sim.max_lateral_error, or the CG leaves the road
// corridor (not completed); the rows up to the end are kept either way.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fmpc/control/force_limits.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/sim/log.hpp"
#include "fmpc/sim/metrics.hpp"
#include "fmpc/sim/plant.hpp"
#include "fmpc/sim/scenario.hpp"

namespace fmpc::sim {

/// The name of the run without a controller: the scenario's manoeuvre drives
/// the twin-track plant's actuators.
inline constexpr std::string_view kOpenLoop = "open_loop";

/// Every name Run accepts: the controllers of control::Controllers(), then
/// kOpenLoop.
[[nodiscard]] std::vector<std::string_view> RunNames();

/// Human-readable label of a run name, e.g. "FMPC (continuous flat
/// feedforward)"; "?" for an unknown name.
[[nodiscard]] const char* RunLabel(std::string_view name) noexcept;

/// What the scenario's controllers know of the vehicle: the nominal vehicle's
/// force limits and resistances (none on the model-exact plant, which has no
/// resistances).
[[nodiscard]] control::VehicleCapability CapabilityFor(const Scenario& scenario);

struct RunOutput {
  std::string controller;    ///< the run name (a controller or kOpenLoop)
  std::string label;         ///< RunLabel
  std::vector<LogRow> rows;  ///< one per sim.log_period, and the last step's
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
  /// Throws InputError naming the key (dotted from the scenario root, e.g.
  /// "speed.table_s[8]: ..."; io::LocateScenarioError adds the file and line).
  explicit ScenarioRunner(const Scenario& scenario);

  /// Throws InputError naming `key` if `name` is no run name, or if it cannot
  /// run on this scenario (open loop needs the twin-track plant). Run calls it;
  /// callers running several can call it for all of them first.
  void Check(std::string_view name, const char* key = "--controller") const;

  /// One closed-loop (or open-loop) run of the controller called `name`.
  /// `stop` (optional): read once per allocation step (one relaxed atomic
  /// load, no allocation); when it reads true the run ends after the step
  /// just logged with Termination::kInterrupted (not completed), its rows and
  /// metrics covering the time simulated so far. A null or never-set flag
  /// changes nothing (results bit-identical).
  [[nodiscard]] RunOutput Run(std::string_view name, const ProgressFn& progress = {},
                              const std::atomic<bool>* stop = nullptr) const;

  [[nodiscard]] const Scenario& scenario() const noexcept { return scenario_; }
  [[nodiscard]] const model::Reference& reference() const noexcept { return *reference_; }
  /// The reference sampled every `spacing` [m] (reference.csv).
  [[nodiscard]] std::vector<ReferenceRow> ReferenceTable(double spacing = 0.5) const;

 private:
  Scenario scenario_;
  Rates rates_;
  std::unique_ptr<model::Reference> reference_;
};

}  // namespace fmpc::sim
