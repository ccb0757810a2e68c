#include "fmpc/io/scenario_file.hpp"

#include <algorithm>
#include <filesystem>

#include "fmpc/io/files.hpp"
#include "fmpc/io/options_yaml.hpp"

namespace fmpc::io {

namespace fs = std::filesystem;

std::string ResolveScenarioFile(const std::string& name_or_file) {
  return ResolveDataFile(name_or_file, "", "scenarios", ".yaml", "SCENARIO");
}

sim::Scenario LoadScenario(const std::string& name_or_file,
                           const std::vector<std::string>& overrides) {
  const std::string file = ResolveScenarioFile(name_or_file);
  YAML::Node root = ParseYamlFile(file);
  if (!root.IsMap()) {
    ThrowInputError({file, root.Mark().line + 1, ""}, "a map of scenario sections",
                    "a " + std::string(root.IsSequence() ? "list" : "scalar"));
  }
  YamlSource source{file, {}};
  for (const std::string& assignment : overrides) ApplyOverride(root, assignment, source);

  sim::Scenario scenario;
  scenario.name = fs::path(file).stem().string();
  const std::string base_dir = DirName(file);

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
  const std::string vehicle_file =
      ResolveDataFile(scenario.vehicle_file, base_dir, "vehicles", ".yaml", "vehicle.file");
  LoadOptionsFile(vehicle_file, scenario.vehicle);
  ReadOptions(vehicle_overrides, source, scenario.vehicle, "vehicle");

  root.remove("vehicle");
  ReadOptions(root, source, scenario);

  if (scenario.path.type == geometry::PathType::kTrack && !scenario.path.file.empty()) {
    scenario.path.file =
        ResolveDataFile(scenario.path.file, base_dir, "tracks", ".csv", "path.file");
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

}  // namespace fmpc::io
