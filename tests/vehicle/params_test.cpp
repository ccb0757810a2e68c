// Option listings: every key unique, every default inside its declared range,
// and the C-class defaults of DESIGN.md §8.
#include "fmpc/vehicle/params.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/vehicle/maneuver.hpp"
#include "fmpc/vehicle/plant.hpp"

namespace fmpc::vehicle {
namespace {

// A visitor that walks the listing, checking keys and default ranges.
class ListingChecker {
 public:
  explicit ListingChecker(std::string prefix = "") : prefix_(std::move(prefix)) {}
  void Field(const char* key, double& value, const FieldSpec& spec) {
    Key(key);
    EXPECT_TRUE(value >= spec.min && value <= spec.max) << prefix_ << key << " = " << value;
    ++count;
  }
  void Field(const char* key, bool&, const FieldSpec&) { Key(key); }
  void Field(const char* key, int&, const FieldSpec&) { Key(key); }
  void Field(const char* key, std::string&, const FieldSpec&) { Key(key); }
  void Field(const char* key, std::vector<double>&, const FieldSpec&) { Key(key); }
  template <class E>
  void Choice(const char* key, E& value, std::span<const ChoiceName<E>> names, const FieldSpec&) {
    Key(key);
    EXPECT_STRNE(ChoiceToName(value, names), "?");
  }
  template <class T>
  void Section(const char* key, T& sub) {
    Key(key);
    ListingChecker inner(prefix_ + key + ".");
    sub.VisitFields(inner);
    count += inner.count;
  }
  int count = 0;

 private:
  void Key(const char* key) {
    EXPECT_TRUE(keys_.insert(key).second) << "duplicate " << prefix_ << key;
  }
  std::string prefix_;
  std::set<std::string> keys_;
};

TEST(VehicleParams, ListingIsCompleteAndDefaultsAreInRange) {
  VehicleParams p;
  ListingChecker checker;
  p.VisitFields(checker);
  EXPECT_GT(checker.count, 60);
  EXPECT_NO_THROW(p.Validate());
  ManeuverOptions m;
  ListingChecker mc;
  m.VisitFields(mc);
  PlantOptions o;
  ListingChecker oc;
  o.VisitFields(oc);
  EXPECT_EQ(oc.count, 1);
}

TEST(VehicleParams, DefaultsAreTheCClassHatchback) {
  const VehicleParams p;
  EXPECT_EQ(p.mass, 1412.0);
  EXPECT_EQ(p.yaw_inertia, 1536.7);
  EXPECT_EQ(p.wheelbase(), 2.91);
  EXPECT_EQ(p.WheelY(kFL), 0.8);
  EXPECT_EQ(p.WheelY(kRR), -0.8);
  EXPECT_EQ(p.WheelX(kRL), -1.85);
  EXPECT_EQ(p.tyre.magic_formula.r_vy1, 0.0);  // mirror-symmetric tyre
  EXPECT_EQ(p.tyre.magic_formula.p_ky1, -21.92);
}

TEST(VehicleParams, ValidateChecksTheFieldRangesOfStructsBuiltInCode) {
  VehicleParams p;
  p.tyre.mu_nominal = 0.0;
  try {
    p.Validate();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tyre.mu_nominal"), std::string::npos) << e.what();
  }
  p = VehicleParams{};
  p.steer_rear.time_constant = std::nan("");
  EXPECT_THROW(p.Validate(), InputError);
  ManeuverOptions m;
  m.torque.rl.t0 = -1.0;
  EXPECT_THROW(Maneuver{m}, InputError);
}

TEST(VehicleParams, ValidateRejectsBadCombinedShift) {
  VehicleParams p;
  p.tyre.magic_formula.r_hx1 = 0.9;
  EXPECT_THROW(p.Validate(), InputError);
}

}  // namespace
}  // namespace fmpc::vehicle
