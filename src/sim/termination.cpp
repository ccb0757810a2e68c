#include "fmpc/sim/termination.hpp"

#include <cmath>

namespace fmpc::sim {

std::optional<Termination> EndCheck::After(const LogRow& row, long k) noexcept {
  const std::optional<Termination> ended = Condition(row, k);
  // The first row is the start: a run that "completes" there simulated nothing.
  if (ended && k == 0 && Completed(*ended)) return Termination::kNothingSimulated;
  return ended;
}

std::optional<Termination> EndCheck::Condition(const LogRow& row, long k) noexcept {
  if (std::abs(row.e) > sim_.max_lateral_error) return Termination::kDiverged;
  const auto& corridor = path_.corridor();
  if (corridor.bounded() &&
      (row.e > corridor.width_left(row.s) || -row.e > corridor.width_right(row.s))) {
    return Termination::kLeftCorridor;
  }
  if (!path_.closed() && row.s > path_.length()) return Termination::kFinished;
  if (k > 0) travelled_ += 0.5 * (row.v_tangential + previous_speed_) * ta_;
  previous_speed_ = row.v_tangential;
  if (path_.closed() && sim_.laps > 0 && travelled_ >= sim_.laps * path_.length()) {
    return Termination::kFinished;
  }
  if (k == steps_) {
    return path_.closed() && sim_.laps > 0 ? Termination::kDurationBeforeLaps
                                           : Termination::kFinished;
  }
  return std::nullopt;
}

}  // namespace fmpc::sim
