#include "fmpc/scenario/scenario_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "fmpc/common/error.hpp"
#include "support/test_paths.hpp"

namespace fmpc::io {
namespace {

using ::testing::HasSubstr;

// docs/scenario_keys.md is generated from the code; it must match it.
TEST(ScenarioFile, KeyReferenceIsCurrent) {
  std::ifstream in(fmpc::testing::SourceFile("docs/scenario_keys.md"));
  std::stringstream doc;
  doc << in.rdbuf();
  EXPECT_EQ(doc.str(), ScenarioKeysMarkdown())
      << "regenerate with: build/bin/fmpc keys > docs/scenario_keys.md";
}

TEST(ScenarioFile, EveryShippedScenarioLoads) {
  const auto list = ListScenarios();
  EXPECT_GE(list.size(), 6u);
  for (const auto& info : list) {
    EXPECT_NO_THROW(LoadScenario(info.name)) << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
  }
}

TEST(ScenarioFile, VehicleFileThenOverrides) {
  const sim::Scenario sc = LoadScenario("paper", {"vehicle.mass=1500", "vehicle.tyre.model=brush"});
  EXPECT_EQ(sc.vehicle.mass, 1500.0);
  EXPECT_EQ(sc.vehicle.yaw_inertia, 1536.7);  // from vehicles/c_class.yaml
  EXPECT_EQ(sc.vehicle.tyre.model, vehicle::TyreModel::kBrush);
  const sim::Scenario bmw = LoadScenario("paper", {"vehicle.file=bmw_320i"});
  EXPECT_NEAR(bmw.vehicle.mass, 1093.3, 0.1);
}

TEST(ScenarioFile, TrackFileResolvesAgainstTheShippedData) {
  const sim::Scenario sc = LoadScenario("racetrack", {"path.file=tracks/Spa.csv"});
  EXPECT_THAT(sc.path.file, HasSubstr("tracks/Spa.csv"));
  std::ifstream probe(sc.path.file);
  EXPECT_TRUE(probe.good());
  try {
    LoadScenario("racetrack", {"path.file=nowhere.csv"});
    FAIL();
  } catch (const fmpc::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("path.file"));
    EXPECT_THAT(e.what(), HasSubstr("nowhere.csv"));
  }
}

TEST(ScenarioFile, OverrideOfAListItem) {
  const sim::Scenario sc = LoadScenario("paper", {"path.segments.1.radius=-80"});
  ASSERT_EQ(sc.path.segments.size(), 2u);
  EXPECT_EQ(sc.path.segments[1].radius, -80.0);
}

TEST(ScenarioFile, UnknownScenarioNameListsWhereItLooked) {
  try {
    LoadScenario("no_such_scenario");
    FAIL();
  } catch (const fmpc::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no_such_scenario"));
    EXPECT_THAT(e.what(), HasSubstr("scenarios/no_such_scenario"));
  }
}

}  // namespace
}  // namespace fmpc::io
