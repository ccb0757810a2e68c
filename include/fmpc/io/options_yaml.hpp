// YAML loading of options structs, driven by their VisitFields (see
// fmpc/common/options.hpp), and `--set KEY=VALUE` overrides.
//
//   RoadOptions road;
//   fmpc::io::LoadOptionsFile("road.yaml", road);        // throws InputError
//
// Every error names the file and line (or "--set KEY=VALUE"), the dotted key,
// what was expected and what was found. Unknown keys are errors. Numbers must
// be finite and in the field's range; integers must be whole; enums must be
// one of their names.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/options.hpp"

namespace fmpc::io {

/// Where the nodes being read came from, for messages.
struct YamlSource {
  std::string file;                               ///< file shown in messages
  std::map<std::string, std::string> overridden;  ///< dotted key -> raw value from --set
};

/// Largest scenario or vehicle YAML file: 1 MiB (about 100 000 numbers, 50
/// times the largest shipped file). yaml-cpp builds a node of ~0.5 KB per
/// scalar and reads ~1 MB/s, so a file of the general limit
/// kMaxInputFileBytes (64 MiB) would take minutes and gigabytes; this one takes
/// about a second and 50 MB. Checked before reading.
inline constexpr std::uintmax_t kMaxYamlFileBytes = std::uintmax_t{1} << 20;

/// Parses a YAML file. Throws InputError (file, line) on a missing file, one
/// that is not a regular file or is larger than kMaxYamlFileBytes (1 MiB), a
/// syntax error, nesting deeper than yaml-cpp's depth guard, a quoted string
/// never closed (the line of its opening quote), text that is not UTF-8 (a
/// leading byte-order mark is allowed) or a second document (the line of its
/// `---`); an empty file gives an empty map.
YAML::Node ParseYamlFile(const std::string& file);

/// Applies one "KEY=VALUE" override (dotted path into nested maps; a numeric
/// component indexes a list) to `root`, creating maps as needed, and records
/// it in `source`. Throws InputError for a malformed assignment, a key or
/// value that is not UTF-8, or a path through a scalar.
void ApplyOverride(YAML::Node& root, const std::string& assignment, YamlSource& source);

namespace internal {

/// Reads the fields of one YAML map into an options struct (a writing visitor).
class YamlReader {
 public:
  YamlReader(const YAML::Node& map, std::string prefix, const YamlSource& source);

  void Field(const char* key, double& value, const FieldSpec& spec);
  void Field(const char* key, int& value, const FieldSpec& spec);
  void Field(const char* key, bool& value, const FieldSpec& spec);
  void Field(const char* key, std::string& value, const FieldSpec& spec);
  void Field(const char* key, std::vector<double>& value, const FieldSpec& spec);

  template <class E, std::size_t N>
  void Choice(const char* key, E& value, std::span<const ChoiceName<E>, N> names,
              const FieldSpec& spec) {
    const YAML::Node node = Take(key, spec);
    if (!node) return;
    const std::string text = ScalarText(key, node, "one of " + NameList(names));
    for (const auto& [name, e] : names) {
      if (text == name) {
        value = e;
        return;
      }
    }
    Fail(Join(key), node, "one of " + NameList(names), Quoted(text));
  }

  template <class T>
  void Section(const char* key, T& sub) {
    const YAML::Node node = Take(key, FieldSpec{});
    if (!node) return;
    ReadSection(node, Join(key), sub);
  }

  template <class T>
  void List(const char* key, std::vector<T>& items, const FieldSpec& spec) {
    const YAML::Node node = Take(key, spec);
    if (!node) return;
    if (!node.IsSequence()) Fail(Join(key), node, "a list", Describe(node));
    std::vector<T> read(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      ReadSection(node[i], Join(key) + "." + std::to_string(i), read[i]);
    }
    items = std::move(read);
  }

  /// Rejects keys of the map that no visitor call named.
  void Finish() const;

  /// Reads `node` (a map) into `out` under dotted prefix `prefix`, then
  /// checks for unknown keys and calls out.Validate() if it exists.
  template <class T>
  void ReadSection(const YAML::Node& node, const std::string& prefix, T& out) const {
    if (!node.IsMap()) {
      Fail(prefix, node, "a map of options", Describe(node));
    }
    YamlReader reader(node, prefix, source_);
    fmpc::VisitFields(out, reader);
    reader.Finish();
    reader.RunValidate(out);
  }

  /// Rethrows `error`, a component's "KEY: expected ..." (KEY relative to this
  /// section: "table_v", "table_s[3]", "segments.1.radius"), as
  /// "FILE:LINE: PREFIX.KEY: expected ..." with LINE that of the deepest node
  /// of KEY present in the section (its list item, else its key, else the
  /// section), or "--set K=V: ..." when an override set it. A message that
  /// does not start with such a key (letters, digits, '_', '.', '[', ']')
  /// keeps the section's line and prefix, or is rethrown as it is with
  /// `keep_unlocated`.
  [[noreturn]] void Relocate(const InputError& error, bool keep_unlocated = false) const;

  template <class T>
  void RunValidate(const T& out) const {
    if constexpr (HasValidate<T>) {
      try {
        out.Validate();
      } catch (const InputError& e) {  // add the file, line, section and overrides
        Relocate(e);
      }
    }
  }

 private:
  YAML::Node Take(const char* key, const FieldSpec& spec);
  std::string Join(const std::string& key) const;
  std::string ScalarText(const std::string& key, const YAML::Node& node,
                         const std::string& expected) const;
  double Number(const std::string& key, const YAML::Node& node, const FieldSpec& spec) const;
  std::string Where(const YAML::Node& node, const std::string& dotted = "") const;
  /// " (with --set K=V, ...)" for the overrides inside this section, or "".
  std::string OverridesOfSection() const;
  [[noreturn]] void Fail(const std::string& dotted, const YAML::Node& node,
                         const std::string& expected, const std::string& found) const;
  static std::string Describe(const YAML::Node& node);
  template <class E, std::size_t N>
  static std::string NameList(std::span<const ChoiceName<E>, N> names) {
    std::string list;
    for (const auto& [name, e] : names) {
      if (!list.empty()) list += ", ";
      list += name;
    }
    return list;
  }

  YAML::Node node_;
  std::string prefix_;
  const YamlSource& source_;
  std::set<std::string> seen_;
};

}  // namespace internal

/// Reads `node` (a map) into `options`. Keys absent from the map keep their
/// current values (so a struct can be read twice: defaults, then overrides).
template <class T>
void ReadOptions(const YAML::Node& node, const YamlSource& source, T& options,
                 const std::string& prefix = "") {
  if (!node || node.IsNull()) {
    internal::YamlReader(YAML::Node(YAML::NodeType::Map), prefix, source).RunValidate(options);
    return;
  }
  internal::YamlReader top(node, prefix, source);
  top.ReadSection(node, prefix, options);
}

/// ParseYamlFile + ReadOptions.
template <class T>
void LoadOptionsFile(const std::string& file, T& options) {
  const YamlSource source{file, {}};
  ReadOptions(ParseYamlFile(file), source, options);
}

}  // namespace fmpc::io
