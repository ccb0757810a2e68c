#include "fmpc/sim/disturbance.hpp"

#include <algorithm>
#include <string>

#include "fmpc/common/error.hpp"

namespace fmpc::sim {

namespace {

// Times within this of a window's edge count as inside it [s]: the runner's
// times k T_a carry rounding (3000 × 0.001 is not exactly 3).
constexpr double kTimeTolerance = 1e-9;

std::string PatchKey(std::size_t i, const char* field) {
  return "patches." + std::to_string(i) + "." + field;
}

}  // namespace

void RoadOptions::Validate() const {
  for (std::size_t i = 0; i < patches.size(); ++i) {
    const FrictionPatch& p = patches[i];
    if (!(p.s_end > p.s_start)) {
      ThrowInputError({"", 0, PatchKey(i, "s_end")},
                      "a station > s_start (" + NumberText(p.s_start) + " m)", NumberText(p.s_end));
    }
    if (i > 0 && p.s_start < patches[i - 1].s_end) {
      ThrowInputError({"", 0, PatchKey(i, "s_start")},
                      "a station >= the end of patch " + std::to_string(i - 1) + " (" +
                          NumberText(patches[i - 1].s_end) +
                          " m): patches in order of station, not overlapping",
                      NumberText(p.s_start));
    }
  }
}

double RoadOptions::MuAt(double s) const noexcept {
  // The last patch starting at or before s (patches are sorted and disjoint).
  const auto after =
      std::upper_bound(patches.begin(), patches.end(), s,
                       [](double v, const FrictionPatch& p) { return v < p.s_start; });
  if (after == patches.begin()) return mu;
  const FrictionPatch& p = *(after - 1);
  return s < p.s_end ? p.mu : mu;
}

Disturbances::Disturbances(const Scenario& scenario)
    : road_(scenario.road), wind_(scenario.disturbance) {}

Environment Disturbances::At(double t, double s, double road_heading) const noexcept {
  const bool started = t >= wind_.start - kTimeTolerance;
  const bool ended = wind_.duration > 0.0 && t >= wind_.start + wind_.duration - kTimeTolerance;
  const bool blowing = started && !ended;
  Environment env;
  env.mu = road_.MuAt(s);
  env.side_force = blowing ? wind_.side_force : 0.0;
  env.yaw_moment = blowing ? wind_.yaw_moment : 0.0;
  env.grade = road_.grade;
  env.bank = road_.bank;
  env.road_heading = road_heading;
  return env;
}

}  // namespace fmpc::sim
