// Input bounds of issue 15 item 4 and the located YAML messages of item 9
// (docs/reliability.md): each hostile input ends in one InputError naming the
// file, line or key and the limit, before its cost is paid.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/io/options_yaml.hpp"

namespace fmpc {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string YamlError(const std::string& path) {
  try {
    (void)io::ParseYamlFile(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(YamlInput, AnUnterminatedQuoteNamesTheLineOfItsOpeningQuote) {
  // yaml-cpp reads the rest of the file into the string; the message used to
  // blame `path` ("expected a path section").
  const std::string file =
      WriteFile("unterminated.yaml", "name: x\ndescription: \"a road\npath:\n  type: segments\n");
  EXPECT_THAT(YamlError(file),
              AllOf(HasSubstr("unterminated.yaml:2: expected a closing \" for the string opened "
                              "at column 14"),
                    HasSubstr("unterminated quoted string")));
  const std::string single = WriteFile("single.yaml", "path:\n  type: 'it''s\n");
  EXPECT_THAT(YamlError(single), HasSubstr("single.yaml:2: expected a closing '"));
}

TEST(YamlInput, ClosedQuotesWithEscapesAreRead) {
  const std::string file =
      WriteFile("quotes.yaml", "a: 'it''s'\nb: \"x \\\" y\"\nc: \"two\n  lines\"\n");
  const YAML::Node root = io::ParseYamlFile(file);
  EXPECT_EQ(root["a"].Scalar(), "it's");
  EXPECT_EQ(root["b"].Scalar(), "x \" y");
  EXPECT_EQ(root["c"].Scalar(), "two lines");
}

TEST(YamlInput, AQuotedScalarAndACommaAreOneDocumentNotEndlessOnes) {
  // fuzz_vehicle's finding: yaml-cpp 0.7 returns an endless run of empty
  // documents after `"",`; YAML::LoadAll took all memory. (Regression input
  // tests/fuzz/regressions/vehicle/endless_documents.yaml.)
  EXPECT_THAT(YamlError(WriteFile("comma.yaml", "\"\",")),
              HasSubstr("comma.yaml:1: expected one YAML document, got text after its end"));
  EXPECT_THAT(YamlError(WriteFile("two.yaml", "a: 1\n---\nb: 2\n")),
              HasSubstr("two.yaml:2: expected one YAML document, got a second document"));
}

TEST(YamlInput, DeepNestingIsRefusedWithItsOwnMessage) {
  const std::string file =
      WriteFile("deep.yaml", "a: " + std::string(100000, '[') + std::string(100000, ']') + "\n");
  EXPECT_THAT(YamlError(file), AllOf(HasSubstr("deep.yaml:1: expected YAML nested less deeply"),
                                     HasSubstr("got deeper nesting")));
}

TEST(YamlInput, AFileAboveOneMebibyteIsRefusedBeforeItIsRead) {
  const std::string file = WriteFile("large.yaml", "");
  std::filesystem::resize_file(file, io::kMaxYamlFileBytes + 1);
  EXPECT_THAT(YamlError(file),
              HasSubstr("large.yaml: expected a YAML file of at most 1 MiB, got 1048577 bytes"));
  std::filesystem::resize_file(file, io::kMaxYamlFileBytes);  // at the limit: read (all zeros)
  EXPECT_THAT(YamlError(file), ::testing::Not(HasSubstr("at most 1 MiB")));
}

TEST(SpeedTableBounds, ARampOfHugeLengthIsRefusedBeforeItsTableIsBuilt) {
  // accel 1e-6 m/s² from 1 to 10 m/s takes (100 - 1) / 2e-6 ≈ 5e7 m: 1e8
  // nodes at 0.5 m (800 MB of nodes), so it is refused naming sample_spacing.
  const geometry::Path path = geometry::BuildSegmentPath({}, std::vector{geometry::Line(100.0)});
  const geometry::SpeedOptions o{
      .type = geometry::SpeedType::kRampTime, .v0 = 1.0, .v1 = 10.0, .accel = 1e-6};
  try {
    (void)geometry::BuildSpeedProfile(o, path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("sample_spacing: expected a speed table of at most 2e+06 "
                                    "nodes (length / sample_spacing)"));
  }
}

TEST(SpeedTableBounds, ACurvatureProfileOfTooManyNodesIsRefused) {
  // 1e5 m at the finest speed spacing 0.01 m: 1e7 nodes.
  const geometry::Path path =
      geometry::BuildSegmentPath({}, std::vector{geometry::Line(1e5)}, false, 10.0);
  const geometry::SpeedOptions o{.type = geometry::SpeedType::kCurvature, .sample_spacing = 0.01};
  try {
    (void)geometry::BuildSpeedProfile(o, path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("got 1e+07 nodes (1e+05 m at 0.01 m)"));
  }
}

TEST(WaypointBounds, ATrackFileOfTooManyRowsIsRefusedAtTheFirstRowTooMany) {
  // A million rows took 21 s and ran out of 2 GB in the spline fit; the
  // limit is checked while reading.
  std::string text = "# x_m,y_m,w_tr_right_m,w_tr_left_m\n";
  const std::size_t rows = geometry::kMaxWaypoints + 1;
  for (std::size_t i = 0; i < rows; ++i) {
    const double a = 2.0 * 3.141592653589793 * static_cast<double>(i) / static_cast<double>(rows);
    text += NumberText(1e4 * std::cos(a)) + "," + NumberText(1e4 * std::sin(a)) + ",5,5\n";
  }
  const std::string file = WriteFile("many_rows.csv", text);
  try {
    (void)geometry::LoadTrackCsv(file);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("many_rows.csv:100002: expected at most 100000 points in a path file"));
  }
}

TEST(WaypointBounds, AWaypointPathOfTooManyPointsIsRefusedBeforeFitting) {
  std::vector<double> x(geometry::kMaxWaypoints + 1), y(x.size(), 0.0);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i);
  try {
    (void)geometry::BuildWaypointPath(x, y, false, 1.0);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("x: expected at most 100000 waypoints, got 100001"));
  }
}

}  // namespace
}  // namespace fmpc
