#include "fmpc/io/json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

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
  const nlohmann::json n = nlohmann::json::parse(json.str());
  EXPECT_EQ(n["a"].get<double>(), 1.5);
  EXPECT_EQ(n["s"].get<std::string>(), "q\"uote\n");
  EXPECT_TRUE(n["nan"].is_null());
  ASSERT_EQ(n["list"].size(), 3u);
  EXPECT_EQ(n["list"][0].get<int>(), 1);
  EXPECT_TRUE(n["list"][1].get<bool>());
}

// The text summary.json has always had (the hand-written writer's layout):
// members in written order, two-space indent, numbers with 10 significant
// digits and integral ones without ".0", a newline after the top-level object.
TEST(JsonWriter, LayoutAndNumberText) {
  JsonWriter json;
  json.BeginObject()
      .Field("z", 1.0 / 3.0)
      .Field("a", 3.0)
      .Field("big", 123456789.0)
      .Field("small", 1e-9)
      .Field("n", 42)
      .Field("flag", false)
      .Key("empty")
      .BeginArray()
      .EndArray()
      .Key("obj")
      .BeginObject()
      .Field("x", -2.5e-7)
      .EndObject()
      .EndObject();
  EXPECT_EQ(json.str(),
            "{\n"
            "  \"z\": 0.3333333333,\n"
            "  \"a\": 3,\n"
            "  \"big\": 123456789,\n"
            "  \"small\": 1e-09,\n"
            "  \"n\": 42,\n"
            "  \"flag\": false,\n"
            "  \"empty\": [],\n"
            "  \"obj\": {\n"
            "    \"x\": -2.5e-07\n"
            "  }\n"
            "}\n");
}

}  // namespace
}  // namespace fmpc::io
