#include "fmpc/scenario/scenario_file.hpp"

#include <algorithm>
#include <filesystem>

#include "fmpc/io/files.hpp"
#include "fmpc/io/options_doc.hpp"
#include "fmpc/io/options_yaml.hpp"

namespace fmpc::io {

namespace fs = std::filesystem;

std::string ResolveScenarioFile(const std::string& name_or_file) {
  return ResolveDataFile(name_or_file, "", "scenarios", ".yaml", "SCENARIO");
}

namespace {

// The scenario file's tree with the overrides applied (recorded in `source`).
// `vehicle_line`: the line of a `vehicle: NAME` (0: none), whose expanded
// node has no mark.
YAML::Node ReadTree(const std::string& file, const std::vector<std::string>& overrides,
                    YamlSource& source, int* vehicle_line = nullptr) {
  YAML::Node root = ParseYamlFile(file);
  if (!root.IsMap()) {
    ThrowInputError({file, root.Mark().line + 1, ""}, "a map of scenario sections",
                    "a " + std::string(root.IsSequence() ? "list" : "scalar"));
  }
  // `vehicle: NAME` is short for `vehicle: {file: NAME}`; the long form lets
  // --set vehicle.KEY=VALUE override one parameter.
  if (root["vehicle"] && root["vehicle"].IsScalar()) {
    if (vehicle_line != nullptr) *vehicle_line = root["vehicle"].Mark().line + 1;
    YAML::Node expanded(YAML::NodeType::Map);
    expanded["file"] = root["vehicle"].Scalar();
    root["vehicle"] = expanded;
  }
  for (const std::string& assignment : overrides) ApplyOverride(root, assignment, source);
  return root;
}

}  // namespace

void LocateScenarioError(const std::string& name_or_file, const std::vector<std::string>& overrides,
                         const InputError& error) {
  YAML::Node root;
  YamlSource source{"", {}};
  try {
    source.file = ResolveScenarioFile(name_or_file);
    root = ReadTree(source.file, overrides, source);
  } catch (const InputError&) {
    throw error;  // the file no longer reads: the message as it was
  }
  internal::YamlReader(root, "", source).Relocate(error, true);
}

sim::Scenario LoadScenario(const std::string& name_or_file,
                           const std::vector<std::string>& overrides) {
  const std::string file = ResolveScenarioFile(name_or_file);
  YamlSource source{file, {}};
  int vehicle_line = 0;
  YAML::Node root = ReadTree(file, overrides, source, &vehicle_line);

  sim::Scenario scenario;
  scenario.name = fs::path(file).stem().string();
  const std::string base_dir = DirName(file);
  // A shipped name or file that is not found: the message located at its key.
  const auto resolve = [&](const std::string& name, const char* subdir, const char* key, int line) {
    try {
      return ResolveDataFile(name, base_dir, subdir, subdir[0] == 'v' ? ".yaml" : ".csv", key);
    } catch (const InputError& e) {
      if (line > 0) throw InputError(file + ":" + std::to_string(line) + ": " + e.what());
      internal::YamlReader(root, "", source).Relocate(e, true);
      throw;
    }
  };

  // The vehicle: a name/file, or {file, overrides...}.
  // (Nodes are taken out of the parsed tree rather than cloned: clones lose
  // the line marks the messages need.)
  YAML::Node vehicle_node = root["vehicle"];
  YAML::Node vehicle_overrides(YAML::NodeType::Map);
  if (vehicle_node.IsScalar()) {
    scenario.vehicle_file = vehicle_node.Scalar();
  } else if (vehicle_node.IsMap()) {
    if (vehicle_node["file"]) {
      if (!vehicle_node["file"].IsScalar()) {
        ThrowInputError({file, vehicle_node["file"].Mark().line + 1, "vehicle.file"},
                        "a vehicle name or file", "a " + std::string("non-scalar"));
      }
      scenario.vehicle_file = vehicle_node["file"].Scalar();
      vehicle_node.remove("file");
    }
    vehicle_overrides = vehicle_node;
  } else if (vehicle_node.IsDefined() && !vehicle_node.IsNull()) {
    ThrowInputError({file, vehicle_node.Mark().line + 1, "vehicle"},
                    "a vehicle name or a map with file and overrides", "a list");
  }
  const bool vehicle_set = std::any_of(overrides.begin(), overrides.end(), [](const auto& o) {
    return o.rfind("vehicle=", 0) == 0 || o.rfind("vehicle.file=", 0) == 0;
  });
  const std::string vehicle_file =
      resolve(scenario.vehicle_file, "vehicles", "vehicle.file", vehicle_set ? 0 : vehicle_line);
  LoadOptionsFile(vehicle_file, scenario.vehicle);
  ReadOptions(vehicle_overrides, source, scenario.vehicle, "vehicle");

  root.remove("vehicle");
  const bool has_path = root["path"] && !root["path"].IsNull();
  ReadOptions(root, source, scenario);
  if (!has_path) {  // after reading, so that errors with a line come first
    ThrowInputError({file, 0, "path"}, "a path section (the reference to track)", "none");
  }

  if (!scenario.path.file.empty() && scenario.path.type != geometry::PathType::kSegments) {
    scenario.path.file = resolve(scenario.path.file, "tracks", "path.file", 0);
  }
  return scenario;
}

std::vector<ScenarioInfo> ListScenarios() {
  std::vector<ScenarioInfo> list;
  const fs::path dir = fs::path(DataDir()) / "scenarios";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() != ".yaml") continue;
    ScenarioInfo info{entry.path().stem().string(), "", entry.path().string()};
    try {
      const YAML::Node root = ParseYamlFile(info.file);
      if (root.IsMap() && root["description"] && root["description"].IsScalar()) {
        info.description = root["description"].Scalar();
      }
    } catch (const InputError& e) {
      info.description = std::string("(unreadable: ") + e.what() + ")";
    }
    list.push_back(info);
  }
  std::sort(list.begin(), list.end(),
            [](const ScenarioInfo& a, const ScenarioInfo& b) { return a.name < b.name; });
  return list;
}

std::string ScenarioKeysMarkdown() {
  std::string md =
      "# Scenario keys\n\n"
      "Generated by `fmpc keys` from the options structs (one `VisitFields` listing per\n"
      "component); a test fails when this file and the code disagree. Every key is\n"
      "optional unless marked required; a key not listed here is an error. Any scalar\n"
      "can be overridden from the command line with `--set KEY=VALUE`; list items are\n"
      "addressed by index (`path.segments.1.radius=-60`).\n\n"
      "The `valid` column is what is enforced, on a file as on options built in code:\n"
      "every number must be finite and in that range (`[a, b]` inclusive, `(a, b]`\n"
      "excludes a, `>= a`, `> a`, `<= b`; integers must be whole). The components'\n"
      "cross-field checks (e.g. `control_steps <= prediction_steps`, the fields a\n"
      "path or speed type needs) come on top and name the field they reject.\n\n"
      "## Scenario\n\n";
  md += OptionsMarkdown(sim::Scenario{}, "");
  md +=
      "\n## Vehicle\n\n"
      "`vehicle:` is a vehicle name (`c_class`, `bmw_320i`: `vehicles/<name>.yaml`) or a\n"
      "file, or a map with `file:` plus any of the keys below, which override that\n"
      "file's values. Defaults shown are those of the C-class hatchback.\n\n";
  md += "| key | unit | default | valid | meaning |\n|---|---|---|---|---|\n";
  md += "| `vehicle.file` |  | c_class |  | vehicle name or YAML file |\n";
  const std::string table = OptionsMarkdown(vehicle::VehicleParams{}, "vehicle");
  md += table.substr(table.find("|---|---|---|---|---|\n") + 22);
  return md;
}

}  // namespace fmpc::io
