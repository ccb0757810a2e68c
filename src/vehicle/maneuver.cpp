#include "fmpc/vehicle/maneuver.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fmpc/common/error.hpp"

namespace fmpc::vehicle {

double ProfileOptions::Value(double t) const noexcept {
  switch (kind) {
    case ProfileKind::kNone:
      return 0.0;
    case ProfileKind::kConstant:
      return value;
    case ProfileKind::kStep:
      if (t < t0) return initial;
      if (t < t0 + ramp_time) return initial + (value - initial) * (t - t0) / ramp_time;
      return value;
    case ProfileKind::kRamp: {
      if (t < t0) return initial;
      const double end = duration > 0.0 ? std::min(t, t0 + duration) : t;
      return initial + slope * (end - t0);
    }
    case ProfileKind::kSine:
      if (t < t0 || (duration > 0.0 && t > t0 + duration)) return initial;
      return initial + amplitude * std::sin(2.0 * std::numbers::pi * frequency * (t - t0));
    case ProfileKind::kTable: {
      if (times.empty()) return 0.0;
      if (t <= times.front()) return values.front();
      if (t >= times.back()) return values.back();
      const auto hi = std::upper_bound(times.begin(), times.end(), t);
      const auto i = static_cast<std::size_t>(hi - times.begin());
      const double w = (t - times[i - 1]) / (times[i] - times[i - 1]);
      return values[i - 1] + w * (values[i] - values[i - 1]);
    }
  }
  return 0.0;
}

void ProfileOptions::Validate() const {
  if (kind != ProfileKind::kTable) return;
  if (times.empty()) ThrowInputError({"", 0, "times"}, "at least one point", "an empty list");
  if (values.size() != times.size()) {
    ThrowInputError({"", 0, "values"}, std::to_string(times.size()) + " values (one per time)",
                    std::to_string(values.size()));
  }
  for (std::size_t i = 1; i < times.size(); ++i) {
    if (!(times[i] > times[i - 1])) {
      ThrowInputError({"", 0, "times"}, "strictly increasing times",
                      NumberText(times[i]) + " after " + NumberText(times[i - 1]));
    }
  }
}

const ProfileOptions& ChannelOptions::ForWheel(int wheel) const noexcept {
  const std::array<const ProfileOptions*, kNumWheels> own = {&fl, &fr, &rl, &rr};
  if (own[wheel]->kind != ProfileKind::kNone) return *own[wheel];
  const ProfileOptions& axle = IsFront(wheel) ? front : rear;
  if (axle.kind != ProfileKind::kNone) return axle;
  return all;
}

void ManeuverOptions::Validate() const {
  if (steer_deg != 0.0 && steer.front.kind != ProfileKind::kNone &&
      steer.front.kind != ProfileKind::kStep) {
    ThrowInputError({"", 0, "steer.front.kind"}, "none or step when steer_deg is set",
                    ChoiceToName(steer.front.kind,
                                 std::span<const ChoiceName<ProfileKind>>(kProfileKindNames)));
  }
}

Maneuver::Maneuver(const ManeuverOptions& options) {
  CheckOptions(options);  // ranges, then every profile's and the maneuver's Validate()
  for (int i = 0; i < kNumWheels; ++i) {
    steer_[i] = options.steer.ForWheel(i);
    torque_[i] = options.torque.ForWheel(i);
  }
  if (options.steer_deg != 0.0) {
    ProfileOptions step = options.steer.front;
    step.kind = ProfileKind::kStep;
    step.value = options.steer_deg * std::numbers::pi / 180.0;
    // The front wheels take the step unless a wheel has its own profile.
    if (options.steer.fl.kind == ProfileKind::kNone) steer_[kFL] = step;
    if (options.steer.fr.kind == ProfileKind::kNone) steer_[kFR] = step;
  }
}

ActuatorCommand Maneuver::Command(double t) const noexcept {
  ActuatorCommand cmd;
  for (int i = 0; i < kNumWheels; ++i) {
    cmd.steer[i] = steer_[i].Value(t);
    cmd.torque[i] = torque_[i].Value(t);
  }
  return cmd;
}

}  // namespace fmpc::vehicle
