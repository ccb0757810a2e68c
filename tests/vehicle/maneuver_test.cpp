// Open-loop manoeuvre profiles: each kind against its formula, the per-wheel
// resolution order, steer_deg, and validation.
#include "fmpc/vehicle/maneuver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fmpc/common/error.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::vehicle {
namespace {

TEST(Profile, EachKindFollowsItsFormula) {
  ProfileOptions p;
  EXPECT_EQ(p.Value(3.0), 0.0);  // none
  p.kind = ProfileKind::kConstant;
  p.value = 2.5;
  EXPECT_EQ(p.Value(-1.0), 2.5);

  p = ProfileOptions{
      .kind = ProfileKind::kStep, .value = 3.0, .initial = 1.0, .t0 = 2.0, .ramp_time = 0.5};
  EXPECT_EQ(p.Value(1.99), 1.0);
  EXPECT_DOUBLE_EQ(p.Value(2.25), 2.0);
  EXPECT_EQ(p.Value(2.5), 3.0);
  p.ramp_time = 0.0;
  EXPECT_EQ(p.Value(2.0), 3.0);

  p = ProfileOptions{
      .kind = ProfileKind::kRamp, .initial = 1.0, .t0 = 1.0, .slope = 2.0, .duration = 3.0};
  EXPECT_EQ(p.Value(0.5), 1.0);
  EXPECT_DOUBLE_EQ(p.Value(2.0), 3.0);
  EXPECT_DOUBLE_EQ(p.Value(10.0), 7.0);  // held after t0 + duration

  p = ProfileOptions{.kind = ProfileKind::kSine,
                     .initial = 0.1,
                     .t0 = 1.0,
                     .amplitude = 2.0,
                     .frequency = 0.5,
                     .duration = 2.0};
  EXPECT_EQ(p.Value(0.9), 0.1);
  EXPECT_DOUBLE_EQ(p.Value(1.5), 0.1 + 2.0 * std::sin(std::numbers::pi * 0.5));
  EXPECT_EQ(p.Value(3.5), 0.1);  // one period, then back to the offset

  p = ProfileOptions{
      .kind = ProfileKind::kTable, .times = {0.0, 1.0, 3.0}, .values = {0.0, 2.0, -2.0}};
  EXPECT_EQ(p.Value(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(p.Value(0.25), 0.5);
  EXPECT_DOUBLE_EQ(p.Value(2.0), 0.0);
  EXPECT_EQ(p.Value(9.0), -2.0);
}

TEST(Profile, TableValidation) {
  ProfileOptions p{.kind = ProfileKind::kTable, .times = {0.0, 1.0}, .values = {1.0}};
  EXPECT_THROW(p.Validate(), InputError);
  p.values = {1.0, 2.0};
  EXPECT_NO_THROW(p.Validate());
  p.times = {1.0, 1.0};
  EXPECT_THROW(p.Validate(), InputError);
  p.times.clear();
  p.values.clear();
  EXPECT_THROW(p.Validate(), InputError);
}

TEST(Maneuver, MostSpecificProfileWins) {
  ManeuverOptions o;
  o.torque.all = {.kind = ProfileKind::kConstant, .value = 100.0};
  o.torque.rear = {.kind = ProfileKind::kConstant, .value = 200.0};
  o.torque.rr = {.kind = ProfileKind::kConstant, .value = 300.0};
  o.steer.front = {.kind = ProfileKind::kConstant, .value = 0.1};
  const Maneuver m(o);
  testing::HeapCounter counter;
  const ActuatorCommand c = m.Command(1.0);
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_EQ(c.torque[kFL], 100.0);
  EXPECT_EQ(c.torque[kFR], 100.0);
  EXPECT_EQ(c.torque[kRL], 200.0);
  EXPECT_EQ(c.torque[kRR], 300.0);
  EXPECT_EQ(c.steer[kFL], 0.1);
  EXPECT_EQ(c.steer[kRL], 0.0);
}

TEST(Maneuver, SteerDegIsAFrontStepInDegrees) {
  ManeuverOptions o;
  o.steer_deg = 2.0;
  o.steer.front = {.kind = ProfileKind::kNone, .t0 = 1.0, .ramp_time = 0.2};
  o.steer.rear = {.kind = ProfileKind::kConstant, .value = -0.01};
  const Maneuver m(o);
  EXPECT_EQ(m.Command(0.5).steer[kFL], 0.0);
  EXPECT_DOUBLE_EQ(m.Command(1.1).steer[kFR], 1.0 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(m.Command(2.0).steer[kFL], 2.0 * std::numbers::pi / 180.0);
  EXPECT_EQ(m.Command(2.0).steer[kRR], -0.01);
  o.steer.front.kind = ProfileKind::kSine;
  EXPECT_THROW(Maneuver{o}, InputError);
}

}  // namespace
}  // namespace fmpc::vehicle
