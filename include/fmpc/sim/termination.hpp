// How a run ends (summary.json `termination`, DESIGN.md §9).
//
// Checked after each logged row, in this order: |e| beyond sim.max_lateral_error
// (diverged), the CG outside the road corridor (left_corridor), an open path's
// end passed (finished), sim.laps laps driven on a closed path (finished), the
// last step of sim.duration (finished, or duration_before_laps when laps were
// asked for and not driven). A non-finite state ends it as non_finite. A run
// that would complete at its first row (k = 0: no time simulated, e.g. a start
// past an open path's end) ends as nothing_simulated, not completed. A new
// end condition is one case of Termination (metrics.hpp) and its check in
// EndCheck::After.
#pragma once

#include <optional>

#include "fmpc/common/options.hpp"
#include "fmpc/geometry/path.hpp"
#include "fmpc/sim/log.hpp"
#include "fmpc/sim/metrics.hpp"
#include "fmpc/sim/scenario.hpp"

namespace fmpc::sim {

/// The end conditions of one run, fed every logged row.
class EndCheck {
 public:
  /// `path` must outlive the check; steps = the last step index (sim.duration).
  EndCheck(const SimOptions& sim, const geometry::Path& path, double allocation_period,
           long steps) noexcept
      : sim_(sim), path_(path), ta_(allocation_period), steps_(steps) {}

  /// After row k (rows in time order): the termination, or nothing to go on.
  [[nodiscard]] std::optional<Termination> After(const LogRow& row, long k) noexcept;

 private:
  // The end conditions in order, without the rule for k = 0.
  [[nodiscard]] std::optional<Termination> Condition(const LogRow& row, long k) noexcept;

  const SimOptions& sim_;
  const geometry::Path& path_;
  double ta_;
  long steps_;
  double travelled_ = 0.0;       // ∫ V dt [m] (trapezoidal), for sim.laps
  double previous_speed_ = 0.0;  // V of the previous row [m/s]
};

}  // namespace fmpc::sim
