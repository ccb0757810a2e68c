// Loading a scenario file (sim::Scenario) with `--set` overrides. Library
// fmpc::scenario (above fmpc::sim, so that fmpc::io does not link the
// simulator), namespace fmpc::io.
//
//   sim::Scenario sc = io::LoadScenario("paper", {"road.mu=0.6"});
//
// `name_or_file` is a YAML file, or the name of a shipped scenario
// (DataDir()/scenarios/<name>.yaml). The `vehicle` key is a vehicle name or
// file (a string), or a map with `file` plus VehicleParams keys that override
// the file's values (so `--set vehicle.mass=1500` works). Relative paths in
// the scenario (vehicle file, path.file) are resolved against the current
// directory, the scenario's folder, then the shipped data (io/files.hpp).
// Every error is an InputError naming the file and line (or the --set
// assignment), the key, what was expected and what was found.
#pragma once

#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/sim/scenario.hpp"

namespace fmpc::io {

/// Rethrows `error`, an InputError naming a scenario key from the root (as
/// sim::ScenarioRunner throws: "speed.table_s[8]: expected ..."), with the
/// file and line of that key in scenario `name_or_file` as LoadScenario reads
/// it with `overrides` (or the --set that set it); unchanged if the file no
/// longer reads.
[[noreturn]] void LocateScenarioError(const std::string& name_or_file,
                                      const std::vector<std::string>& overrides,
                                      const InputError& error);

/// The scenario, fully loaded and validated.
sim::Scenario LoadScenario(const std::string& name_or_file,
                           const std::vector<std::string>& overrides = {});

/// The file a scenario name or path refers to (throws InputError if none).
std::string ResolveScenarioFile(const std::string& name_or_file);

/// Names and descriptions of the shipped scenarios (DataDir()/scenarios).
struct ScenarioInfo {
  std::string name, description, file;
};
std::vector<ScenarioInfo> ListScenarios();

/// Markdown reference of every scenario key (docs/scenario_keys.md is this
/// text; a test keeps it current): generated from the VisitFields listings.
std::string ScenarioKeysMarkdown();

}  // namespace fmpc::io
