// The shipped vehicle files load through fmpc::io into VehicleParams: the
// C-class file equals the in-class defaults, the BMW 320i file matches its
// CommonRoad sources (read here directly with yaml-cpp), and the CommonRoad
// tyre file itself reproduces the published reference forces.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/io/options_yaml.hpp"
#include "fmpc/vehicle/maneuver.hpp"
#include "fmpc/vehicle/plant.hpp"
#include "fmpc/vehicle/tyre.hpp"
#include "support/test_paths.hpp"

namespace fmpc::vehicle {
namespace {

using Value = std::variant<double, bool, std::string, int>;

// Flattens an options struct into dotted key -> value (a read-only visitor).
class Flatten {
 public:
  explicit Flatten(std::map<std::string, Value>& out, std::string prefix = "")
      : out_(out), prefix_(std::move(prefix)) {}
  void Field(const char* key, const double& v, const FieldSpec&) { out_[prefix_ + key] = v; }
  void Field(const char* key, const bool& v, const FieldSpec&) { out_[prefix_ + key] = v; }
  void Field(const char* key, const int& v, const FieldSpec&) { out_[prefix_ + key] = v; }
  void Field(const char* key, const std::string& v, const FieldSpec&) { out_[prefix_ + key] = v; }
  void Field(const char*, const std::vector<double>&, const FieldSpec&) {}
  template <class E>
  void Choice(const char* key, const E& v, std::span<const ChoiceName<E>> names, const FieldSpec&) {
    out_[prefix_ + key] = std::string(ChoiceToName(v, names));
  }
  template <class T>
  void Section(const char* key, const T& sub) {
    Flatten inner(out_, prefix_ + key + ".");
    fmpc::VisitFields(sub, inner);
  }

 private:
  std::map<std::string, Value>& out_;
  std::string prefix_;
};

std::map<std::string, Value> Flat(const VehicleParams& p) {
  std::map<std::string, Value> out;
  Flatten f(out);
  fmpc::VisitFields(p, f);
  return out;
}

VehicleParams Load(const std::string& file) {
  VehicleParams p;
  io::LoadOptionsFile(testing::SourceFile(file), p);
  return p;
}

TEST(VehicleFiles, CClassFileEqualsTheDefaults) {
  const auto file = Flat(Load("vehicles/c_class.yaml"));
  const auto defaults = Flat(VehicleParams{});
  ASSERT_EQ(file.size(), defaults.size());
  for (const auto& [key, value] : defaults) {
    const Value& loaded = file.at(key);
    if (const double* d = std::get_if<double>(&value)) {
      EXPECT_NEAR(std::get<double>(loaded), *d, 1e-15 * std::abs(*d)) << key;
    } else {
      EXPECT_EQ(loaded, value) << key;
    }
  }
}

TEST(VehicleFiles, BmwFileMatchesItsCommonRoadSources) {
  const VehicleParams p = Load("vehicles/bmw_320i.yaml");
  const YAML::Node v = YAML::LoadFile(testing::SharedData("commonroad/parameters_vehicle2.yaml"));
  const YAML::Node t =
      YAML::LoadFile(testing::SharedData("commonroad/parameters_tire.yaml"))["tire"];
  EXPECT_EQ(p.mass, v["m"].as<double>());
  EXPECT_EQ(p.yaw_inertia, v["I_z"].as<double>());
  EXPECT_EQ(p.lf, v["a"].as<double>());
  EXPECT_EQ(p.lr, v["b"].as<double>());
  EXPECT_EQ(p.cg_height, v["h_cg"].as<double>());
  EXPECT_EQ(p.track_front, v["T_f"].as<double>());
  EXPECT_EQ(p.track_rear, v["T_r"].as<double>());
  EXPECT_EQ(p.wheel_radius, v["R_w"].as<double>());
  EXPECT_EQ(p.wheel_inertia, v["I_y_w"].as<double>());
  EXPECT_EQ(p.steer_front.angle_max, v["steering"]["max"].as<double>());
  EXPECT_EQ(p.steer_front.rate_max, v["steering"]["v_max"].as<double>());
  EXPECT_FALSE(p.steer_rear.steered);
  EXPECT_EQ(p.torque_front.driven, v["T_se"].as<double>() > 0.0);
  // Derived (README): roll stiffness per axle K_s T²/2 + |K_ts|; brake and drive
  // limits from a_max, v_switch and the brake split T_sb.
  const double roll_f = v["K_sf"].as<double>() * std::pow(v["T_f"].as<double>(), 2) / 2 +
                        std::abs(v["K_tsf"].as<double>());
  const double roll_r = v["K_sr"].as<double>() * std::pow(v["T_r"].as<double>(), 2) / 2 +
                        std::abs(v["K_tsr"].as<double>());
  EXPECT_NEAR(p.roll_stiffness_front, roll_f / (roll_f + roll_r), 5e-4);
  const double m = v["m"].as<double>(), a_max = v["longitudinal"]["a_max"].as<double>();
  const double brake = m * a_max * p.wheel_radius;
  const double t_sb = v["T_sb"].as<double>();
  EXPECT_NEAR(p.torque_front.brake_torque_max, t_sb * brake / 2, 1.0);
  EXPECT_NEAR(p.torque_rear.brake_torque_max, (1 - t_sb) * brake / 2, 1.0);
  EXPECT_NEAR(p.torque_rear.drive_torque_max, brake / 2, 1.0);
  EXPECT_NEAR(p.torque_rear.drive_power_max,
              m * a_max * v["longitudinal"]["v_switch"].as<double>() / 2, 1.0);
  // Tyre: every PAC2002 coefficient of the file, unchanged.
  std::map<std::string, Value> mf;
  Flatten f(mf);
  fmpc::VisitFields(p.tyre.magic_formula, f);
  ASSERT_EQ(mf.size(), t.size());
  for (const auto& kv : t) {
    const std::string key = kv.first.as<std::string>();
    ASSERT_TRUE(mf.count(key)) << key;
    EXPECT_EQ(std::get<double>(mf.at(key)), kv.second.as<double>()) << key;
  }
}

// The CommonRoad tyre file itself, read through the same visitor listing.
struct TyreFile {
  MagicFormulaParams tire;
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Section("tire", self.tire);
  }
};

TEST(VehicleFiles, CommonRoadTyreFileGivesTheReferenceForces) {
  TyreFile file;
  file.tire = Pac2002Symmetric();  // every coefficient the file sets must be read
  io::LoadOptionsFile(testing::SharedData("commonroad/parameters_tire.yaml"), file);
  const auto f = MagicFormulaCommonRoad(file.tire, -0.1, 4.0 * std::numbers::pi / 180, 0.0, 4000.0);
  EXPECT_NEAR(f.fx, 3636.8, 3.6);
  EXPECT_NEAR(f.fy, -3331.3, 3.3);
  EXPECT_NEAR(MagicFormulaCommonRoad(file.tire, 0.1, 0.0, 0.0, 4000.0).fx0, -4561.20, 4.5);
}

TEST(VehicleFiles, BothVehiclesDriveAStepSteer) {
  for (const char* name : {"vehicles/c_class.yaml", "vehicles/bmw_320i.yaml"}) {
    const VehicleParams p = Load(name);
    Plant plant(p);
    plant.Reset(RollingState(p, 22.2));
    ManeuverOptions m;
    m.steer_deg = 1.0;
    m.steer.front = {.kind = ProfileKind::kStep, .t0 = 0.5, .ramp_time = 0.1};
    const Maneuver maneuver(m);
    for (int k = 0; k < 3000; ++k) {
      ASSERT_EQ(plant.Step(maneuver.Command(plant.time()), 1.0), PlantStatus::kOk) << name;
    }
    EXPECT_GT(plant.output().ay, 1.0) << name;  // turning left
    EXPECT_LT(plant.output().ay, 9.81) << name;
  }
}

TEST(VehicleFiles, UnknownKeyNamesFileAndKey) {
  const std::string path = ::testing::TempDir() + "bad_vehicle.yaml";
  {
    std::ofstream out(path);
    out << "mass: 1200\ntyre:\n  magic_formula:\n    p_kx9: 3\n";
  }
  VehicleParams p;
  try {
    io::LoadOptionsFile(path, p);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad_vehicle.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find("p_kx9"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace fmpc::vehicle
