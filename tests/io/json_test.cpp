#include "fmpc/io/json.hpp"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

namespace fmpc::io {
namespace {

TEST(JsonWriter, NestedValuesParseBack) {
  JsonWriter json;
  json.BeginObject()
      .Field("a", 1.5)
      .Field("s", "q\"uote\n")
      .Field("nan", std::nan(""))
      .Key("list")
      .BeginArray()
      .Value(1)
      .Value(true)
      .BeginObject()
      .EndObject()
      .EndArray()
      .EndObject();
  const YAML::Node n = YAML::Load(json.str());
  EXPECT_EQ(n["a"].as<double>(), 1.5);
  EXPECT_EQ(n["s"].as<std::string>(), "q\"uote\n");
  EXPECT_TRUE(n["nan"].IsNull());
  EXPECT_EQ(n["list"].size(), 3u);
  EXPECT_EQ(n["list"][0].as<int>(), 1);
  EXPECT_TRUE(n["list"][1].as<bool>());
}

}  // namespace
}  // namespace fmpc::io
