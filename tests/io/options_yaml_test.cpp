#include "fmpc/io/options_yaml.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "fmpc/common/text.hpp"
#include "fmpc/io/json.hpp"
#include "fmpc/io/options_doc.hpp"

namespace fmpc::io {
namespace {

using ::testing::HasSubstr;

enum class Mode { kFast, kSlow };
constexpr ChoiceName<Mode> kModeNames[] = {{"fast", Mode::kFast}, {"slow", Mode::kSlow}};

struct Item {
  double length = 1.0;
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("length", self.length, {.unit = "m", .doc = "length", .min = 0.0});
  }
};

struct Inner {
  double mu = 1.0;
  int count = 3;
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mu", self.mu, {.unit = "-", .doc = "friction", .min = 0.05, .max = 2.0});
    v.Field("count", self.count, {.doc = "a count", .min = 1, .max = 10});
  }
  void Validate() const {
    if (count == 7) ThrowInputError({"", 0, "count"}, "not 7", "7");
  }
};

struct Outer {
  std::string name = "default";
  bool flag = false;
  Mode mode = Mode::kFast;
  std::vector<double> values{1.0, 2.0};
  Inner road;
  std::vector<Item> items;
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("name", self.name, {.doc = "a name"});
    v.Field("flag", self.flag, {.doc = "a flag"});
    v.Choice("mode", self.mode, std::span<const ChoiceName<Mode>>(kModeNames), {.doc = "mode"});
    v.Field("values", self.values, {.doc = "numbers", .min = 0.0});
    v.Section("road", self.road);
    v.List("items", self.items, {.doc = "items"});
  }
};

Outer Read(const std::string& text, const std::vector<std::string>& sets = {}) {
  YAML::Node root = YAML::Load(text);
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  YamlSource source{"test.yaml", {}};
  for (const auto& s : sets) ApplyOverride(root, s, source);
  Outer out;
  ReadOptions(root, source, out);
  return out;
}

std::string ErrorOf(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    Read(text, sets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(OptionsYaml, MissingKeysKeepDefaults) {
  const Outer out = Read("name: x\n");
  EXPECT_EQ(out.name, "x");
  EXPECT_EQ(out.road.mu, 1.0);
  EXPECT_EQ(out.road.count, 3);
  EXPECT_EQ(out.values, (std::vector<double>{1.0, 2.0}));
}

TEST(OptionsYaml, ReadsEveryKind) {
  const Outer out = Read(
      "name: n\nflag: true\nmode: slow\nvalues: [3, 4.5]\nroad: {mu: 0.6, count: 5}\n"
      "items:\n  - {length: 2}\n  - {length: 3}\n");
  EXPECT_TRUE(out.flag);
  EXPECT_EQ(out.mode, Mode::kSlow);
  EXPECT_EQ(out.values, (std::vector<double>{3.0, 4.5}));
  EXPECT_EQ(out.road.mu, 0.6);
  EXPECT_EQ(out.road.count, 5);
  ASSERT_EQ(out.items.size(), 2u);
  EXPECT_EQ(out.items[1].length, 3.0);
}

TEST(OptionsYaml, UnknownKeyNamesFileLineAndKey) {
  const std::string msg = ErrorOf("name: x\nroad:\n  mu: 0.5\n  muu: 0.7\n");
  EXPECT_THAT(msg, HasSubstr("test.yaml:4"));
  EXPECT_THAT(msg, HasSubstr("road.muu"));
  EXPECT_THAT(msg, HasSubstr("unknown key 'muu'"));
  EXPECT_THAT(msg, HasSubstr("mu"));
}

TEST(OptionsYaml, OutOfRangeNamesExpectedAndFound) {
  const std::string msg = ErrorOf("road:\n  mu: 3\n");
  EXPECT_THAT(msg, HasSubstr("test.yaml:2: road.mu: expected a number in [0.05, 2], got 3"));
}

TEST(OptionsYaml, RejectsNanTextAndFractionalIntegers) {
  EXPECT_THAT(ErrorOf("road: {mu: .nan}\n"), HasSubstr("road.mu: expected a number"));
  EXPECT_THAT(ErrorOf("road: {mu: abc}\n"), HasSubstr("got 'abc'"));
  EXPECT_THAT(ErrorOf("road: {count: 2.5}\n"), HasSubstr("road.count: expected an integer"));
  EXPECT_THAT(ErrorOf("flag: maybe\n"), HasSubstr("flag: expected true or false, got 'maybe'"));
  EXPECT_THAT(ErrorOf("mode: medium\n"), HasSubstr("expected one of fast, slow, got 'medium'"));
  EXPECT_THAT(ErrorOf("values: [1, -1]\n"), HasSubstr("values.1: expected a number >= 0"));
  EXPECT_THAT(ErrorOf("road: 3\n"), HasSubstr("road: expected a map of options, got '3'"));
  EXPECT_THAT(ErrorOf("items: [{length: -1}]\n"), HasSubstr("items.0.length"));
}

TEST(OptionsYaml, ValidateErrorsGetFileLineAndDottedKey) {
  // The line of the key the check names, the key dotted from the root.
  EXPECT_THAT(ErrorOf("road:\n  mu: 1\n  count: 7\n"),
              HasSubstr("test.yaml:3: road.count: expected not 7, got 7"));
}

TEST(OptionsYaml, SetOverridesAndCreatesSections) {
  const Outer out = Read("road:\n  mu: 0.5\n", {"road.mu=0.8", "road.count=9"});
  EXPECT_EQ(out.road.mu, 0.8);
  EXPECT_EQ(out.road.count, 9);
  // There is no list to index, so the override makes a map where a list belongs.
  EXPECT_THAT(ErrorOf("", {"items.0.length=5"}), HasSubstr("items: expected a list"));
}

TEST(OptionsYaml, SetErrorsNameTheAssignment) {
  EXPECT_THAT(ErrorOf("", {"road.mu=abc"}),
              HasSubstr("--set road.mu=abc: road.mu: expected a number"));
  EXPECT_THAT(ErrorOf("", {"road.grip=1"}), HasSubstr("--set road.grip=1: road.grip"));
  EXPECT_THAT(ErrorOf("", {"nokey"}), HasSubstr("expected KEY=VALUE"));
  EXPECT_THAT(ErrorOf("name: x\n", {"name.sub=1"}), HasSubstr("a path through sections"));
  EXPECT_THAT(ErrorOf("items: [{length: 1}]\n", {"items.3.length=1"}),
              HasSubstr("a list index below 1"));
}

// Issue 15 item 9: an unknown section made by --set named the file, not the --set.
TEST(OptionsYaml, UnknownSectionFromSetNamesTheSet) {
  EXPECT_THAT(ErrorOf("road:\n  mu: 0.5\n", {"nosuch.key=1"}),
              HasSubstr("--set nosuch.key=1: nosuch: expected a known key"));
  EXPECT_THAT(ErrorOf("road:\n  mu: 0.5\n", {"road.nosuch.key=1"}),
              HasSubstr("--set road.nosuch.key=1: road.nosuch: expected a known key"));
}

TEST(OptionsYaml, SetIndexesLists) {
  const Outer out = Read("items: [{length: 1}, {length: 2}]\n", {"items.1.length=7"});
  EXPECT_EQ(out.items[1].length, 7.0);
}

TEST(OptionsYaml, FileErrors) {
  Outer out;
  try {
    LoadOptionsFile("/nonexistent/x.yaml", out);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/x.yaml"));
  }
  const std::string path = ::testing::TempDir() + "/bad.yaml";
  std::ofstream(path) << "name: x\nroad: [unclosed\n";
  try {
    LoadOptionsFile(path, out);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.yaml:"));
    EXPECT_THAT(e.what(), HasSubstr("valid YAML"));
  }
}

// Issue 15 item 2: text that is not UTF-8 would reach summary.json; it is
// rejected where it enters, naming the file and line or the --set key.
TEST(OptionsYaml, RejectsTextThatIsNotUtf8) {
  EXPECT_THAT(ErrorOf("", {"name=caf\xE9"}),
              HasSubstr("--set: name: expected a value in UTF-8, got the byte \\xe9"));
  EXPECT_THAT(ErrorOf("", {"na\xE9me=x"}), HasSubstr("--set: expected a key in UTF-8"));
  EXPECT_EQ(Read("", {"name=caf\xC3\xA9"}).name, "caf\xC3\xA9");
  const std::string path = ::testing::TempDir() + "/latin1.yaml";
  std::ofstream(path) << "flag: true\nname: \"caf\xE9\"\n";
  Outer out;
  try {
    LoadOptionsFile(path, out);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("latin1.yaml:2: expected text in UTF-8, got the byte \\xe9"
                                    " at column 11"));
  }
  // A leading byte-order mark is not an error.
  std::ofstream(path, std::ios::trunc) << "\xEF\xBB\xBFname: caf\xC3\xA9\n";
  LoadOptionsFile(path, out);
  EXPECT_EQ(out.name, "caf\xC3\xA9");
}

// Issue 15 item 5: a second document was silently ignored.
TEST(OptionsYaml, RejectsASecondDocumentNamingItsLine) {
  const std::string path = ::testing::TempDir() + "/two_docs.yaml";
  Outer out;
  for (const char* text :
       {"name: a\nflag: true\n---\nflag: false\n", "---\nname: a\nflag: true\n---\n"}) {
    std::ofstream(path, std::ios::trunc) << text;
    try {
      LoadOptionsFile(path, out);
      ADD_FAILURE() << text;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("two_docs.yaml:" + std::string(text[0] == '-' ? "4" : "3") +
                                      ": expected one YAML document, got a second document"));
    }
  }
  // One document with its optional markers is fine.
  std::ofstream(path, std::ios::trunc) << "---\nname: b\n...\n";
  LoadOptionsFile(path, out);
  EXPECT_EQ(out.name, "b");
}

// Issue 15 item 8: echoed input is escaped and cut.
TEST(OptionsYaml, EchoedValuesAreEscapedAndCut) {
  const std::string esc = ErrorOf("road:\n  mu: \"\\e[31mred\"\n");
  EXPECT_THAT(esc, HasSubstr("test.yaml:2: road.mu: expected a number in [0.05, 2], got "
                             "'\\x1b[31mred'"));
  EXPECT_EQ(esc.find('\x1b'), std::string::npos);
  const std::string set = ErrorOf("", {"road.mu=\x1b[2J"});
  EXPECT_THAT(set, HasSubstr("--set road.mu=\\x1b[2J: road.mu"));
  EXPECT_EQ(set.find('\x1b'), std::string::npos);
  const std::string long_value(100000, '9');
  const std::string cut = ErrorOf("", {"road.count=" + long_value});
  EXPECT_THAT(cut, HasSubstr("got '" + std::string(kEchoLimit, '9') + "\xE2\x80\xA6'"));
  EXPECT_LT(cut.size(), 400u);
  EXPECT_THAT(ErrorOf("\x01key: 1\n"), HasSubstr("got unknown key '\\x01key'"));
}

TEST(OptionsYaml, JsonRoundTripOfEffectiveSettings) {
  Outer out = Read("mode: slow\nitems: [{length: 2}]\n");
  JsonWriter json;
  WriteOptionsJson(json, out);
  const YAML::Node back = YAML::Load(json.str());  // JSON is YAML
  EXPECT_EQ(back["mode"].as<std::string>(), "slow");
  EXPECT_EQ(back["road"]["mu"].as<double>(), 1.0);
  EXPECT_EQ(back["items"][0]["length"].as<double>(), 2.0);
  EXPECT_EQ(back["values"][1].as<double>(), 2.0);
}

// Strict bounds: one FieldSpec, honoured alike by the YAML reader, the checker
// (options built in code) and the generated docs.
struct Bounded {
  double mass = 1.0;
  double share = 0.5;
  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mass", self.mass, {.unit = "kg", .doc = "mass", .min = 0.0, .min_exclusive = true});
    v.Field("share", self.share,
            {.unit = "-", .doc = "share", .min = 0.0, .max = 1.0, .max_exclusive = true});
  }
};

std::string ReadBoundedError(const std::string& text) {
  try {
    Bounded b;
    ReadOptions(YAML::Load(text), YamlSource{"b.yaml", {}}, b);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

std::string CheckBoundedError(const Bounded& b) {
  try {
    CheckOptions(b, "bounded");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(OptionsYaml, ExclusiveBoundsInReaderCheckerAndDocs) {
  EXPECT_EQ(ReadBoundedError("mass: 0\n"), "b.yaml:1: mass: expected a number > 0 [kg], got 0");
  EXPECT_EQ(ReadBoundedError("mass: 1e-300\nshare: 0\n"), "no error");
  EXPECT_EQ(ReadBoundedError("share: 1\n"), "b.yaml:1: share: expected a number in [0, 1), got 1");
  EXPECT_EQ(CheckBoundedError({.mass = 0.0}), "bounded.mass: expected a number > 0 [kg], got 0");
  EXPECT_EQ(CheckBoundedError({.share = 1.0}), "bounded.share: expected a number in [0, 1), got 1");
  EXPECT_EQ(CheckBoundedError({.mass = 2.0, .share = 0.0}), "no error");
  const std::string md = OptionsMarkdown(Bounded{}, "b");
  EXPECT_THAT(md, HasSubstr("| `b.mass` | kg | 1 | > 0 | mass |"));
  EXPECT_THAT(md, HasSubstr("| `b.share` | - | 0.5 | [0, 1) | share |"));
}

// A nested struct's Validate() message names its section (reader and checker).
TEST(OptionsYaml, CheckerNamesTheSectionOfAValidateError) {
  Outer out;
  out.road.count = 7;
  try {
    CheckOptions(out);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "road: count: expected not 7, got 7");
  }
}

}  // namespace
}  // namespace fmpc::io
