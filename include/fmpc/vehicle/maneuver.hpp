// Open-loop manoeuvres: a pure function of time giving the actuator command
// (for `fmpc run --controller open-loop` and the plant tests).
//
// Each channel (steering [rad], torque [N m]) has one profile per wheel,
// resolved once from the most specific profile that is set (kind != none):
// the wheel's own (fl, fr, rl, rr), else its axle's (front, rear), else `all`,
// else 0. Profiles of time t [s]:
//   constant  value
//   step      initial before t0, value after t0 + ramp_time, linear in between
//   ramp      initial before t0, then initial + slope (t − t0), held after t0 + duration
//   sine      initial + amplitude sin(2π frequency (t − t0)) for t0 ≤ t ≤ t0 + duration,
//             initial otherwise
//   table     linear interpolation of (times, values), held beyond the ends
// (duration 0 = no end). The key steer_deg ≠ 0 makes the front steering a step
// of that amplitude in degrees (ISO 7401 step steer), timed by steer.front's
// t0, ramp_time and initial.
#pragma once

#include <array>
#include <vector>

#include "fmpc/common/options.hpp"
#include "fmpc/vehicle/plant.hpp"

namespace fmpc::vehicle {

enum class ProfileKind { kNone, kConstant, kStep, kRamp, kSine, kTable };
inline constexpr ChoiceName<ProfileKind> kProfileKindNames[] = {
    {"none", ProfileKind::kNone}, {"constant", ProfileKind::kConstant},
    {"step", ProfileKind::kStep}, {"ramp", ProfileKind::kRamp},
    {"sine", ProfileKind::kSine}, {"table", ProfileKind::kTable}};

/// One signal of time (unit of its channel: rad for steering, N m for torque).
struct ProfileOptions {
  ProfileKind kind = ProfileKind::kNone;
  double value = 0.0;            ///< constant value; step: value after the step
  double initial = 0.0;          ///< value before t0 (step, ramp), offset (sine)
  double t0 = 0.0;               ///< start time [s]
  double ramp_time = 0.0;        ///< step: linear rise time, 0 = ideal step [s]
  double slope = 0.0;            ///< ramp: rate [unit/s]
  double amplitude = 0.0;        ///< sine amplitude
  double frequency = 0.0;        ///< sine frequency [Hz]
  double duration = 0.0;         ///< ramp, sine: active time after t0, 0 = no end [s]
  std::vector<double> times{};   ///< table: strictly increasing times [s]
  std::vector<double> values{};  ///< table: values at `times`

  /// The profile at time t [s] (0 for kind none).
  [[nodiscard]] double Value(double t) const noexcept;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Choice("kind", self.kind, std::span<const ChoiceName<ProfileKind>>(kProfileKindNames),
             {.doc = "none, constant, step, ramp, sine or table"});
    v.Field("value", self.value, {.doc = "constant value; step: final value (rad or N m)"});
    v.Field("initial", self.initial, {.doc = "value before t0; sine offset (rad or N m)"});
    v.Field("t0", self.t0, {.unit = "s", .doc = "start time", .min = 0.0});
    v.Field("ramp_time", self.ramp_time, {.unit = "s", .doc = "step rise time", .min = 0.0});
    v.Field("slope", self.slope, {.doc = "ramp rate (rad/s or N m/s)"});
    v.Field("amplitude", self.amplitude, {.doc = "sine amplitude (rad or N m)"});
    v.Field("frequency", self.frequency, {.unit = "Hz", .doc = "sine frequency", .min = 0.0});
    v.Field("duration", self.duration,
            {.unit = "s", .doc = "ramp/sine active time, 0 = no end", .min = 0.0});
    v.Field("times", self.times, {.unit = "s", .doc = "table times, strictly increasing"});
    v.Field("values", self.values, {.doc = "table values (rad or N m)"});
  }
  /// Table sizes and ordering; throws InputError naming the field.
  void Validate() const;
};

/// The profiles of one channel, from general to specific.
struct ChannelOptions {
  ProfileOptions all, front, rear, fl, fr, rl, rr;

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Section("all", self.all);
    v.Section("front", self.front);
    v.Section("rear", self.rear);
    v.Section("fl", self.fl);
    v.Section("fr", self.fr);
    v.Section("rl", self.rl);
    v.Section("rr", self.rr);
  }
  /// The profile wheel i uses (see the header comment).
  [[nodiscard]] const ProfileOptions& ForWheel(int wheel) const noexcept;
};

struct ManeuverOptions {
  double steer_deg = 0.0;  ///< ≠ 0: front step steer of this amplitude [deg]
  ChannelOptions steer;    ///< road-wheel angles [rad]
  ChannelOptions torque;   ///< wheel torques [N m]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("steer_deg", self.steer_deg,
            {.unit = "deg",
             .doc = "front step-steer amplitude (0: use steer.*)",
             .min = -90.0,
             .max = 90.0});
    v.Section("steer", self.steer);
    v.Section("torque", self.torque);
  }
  /// steer_deg needs steer.front of kind none or step; throws InputError.
  void Validate() const;
};

/// The manoeuvre as a function of time. Construction validates and resolves the
/// per-wheel profiles (may allocate); Command is pure, noexcept, allocation-free.
class Maneuver {
 public:
  explicit Maneuver(const ManeuverOptions& options);
  [[nodiscard]] ActuatorCommand Command(double t) const noexcept;

 private:
  std::array<ProfileOptions, kNumWheels> steer_, torque_;
};

}  // namespace fmpc::vehicle
