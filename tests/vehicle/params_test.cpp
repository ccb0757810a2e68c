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

// A read-only visitor that walks the listing, checking keys and default ranges.
class ListingChecker {
 public:
  explicit ListingChecker(std::string prefix = "") : prefix_(std::move(prefix)) {}
  void Field(const char* key, const double& value, const FieldSpec& spec) {
    Key(key);
    EXPECT_TRUE(InRange(value, spec)) << prefix_ << key << " = " << value;
    ++count;
  }
  void Field(const char* key, const bool&, const FieldSpec&) { Key(key); }
  void Field(const char* key, const int&, const FieldSpec&) { Key(key); }
  void Field(const char* key, const std::string&, const FieldSpec&) { Key(key); }
  void Field(const char* key, const std::vector<double>&, const FieldSpec&) { Key(key); }
  template <class E>
  void Choice(const char* key, const E& value, std::span<const ChoiceName<E>> names,
              const FieldSpec&) {
    Key(key);
    EXPECT_STRNE(ChoiceToName(value, names), "?");
  }
  template <class T>
  void Section(const char* key, const T& sub) {
    Key(key);
    ListingChecker inner(prefix_ + key + ".");
    fmpc::VisitFields(sub, inner);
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
  const VehicleParams p;
  ListingChecker checker;
  fmpc::VisitFields(p, checker);
  EXPECT_GT(checker.count, 60);
  EXPECT_NO_THROW(CheckOptions(p));
  const ManeuverOptions m;
  ListingChecker mc;
  fmpc::VisitFields(m, mc);
  const PlantOptions o;
  ListingChecker oc;
  fmpc::VisitFields(o, oc);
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

TEST(VehicleParams, CheckOptionsChecksTheFieldRangesOfStructsBuiltInCode) {
  VehicleParams p;
  p.tyre.mu_nominal = 0.0;
  try {
    CheckOptions(p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tyre.mu_nominal"), std::string::npos) << e.what();
  }
  p = VehicleParams{};
  p.steer_rear.time_constant = std::nan("");
  EXPECT_THROW(CheckOptions(p), InputError);
  EXPECT_THROW(Plant{p}, InputError);
  ManeuverOptions m;
  m.torque.rl.t0 = -1.0;
  EXPECT_THROW(Maneuver{m}, InputError);
}

TEST(VehicleParams, ValidateRejectsBadCombinedShift) {
  VehicleParams p;
  p.tyre.magic_formula.r_hx1 = 0.9;
  EXPECT_THROW(CheckOptions(p), InputError);
}

}  // namespace
}  // namespace fmpc::vehicle
