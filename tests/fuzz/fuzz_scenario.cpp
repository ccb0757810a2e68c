// libFuzzer target: a scenario YAML file, loaded (io::LoadScenario: the YAML
// reader, every section's fields and checks, the vehicle and track files it
// names) and built (sim::ScenarioRunner: path, speed profile, reference).
// Bad input must end in fmpc::InputError; anything else escaping is a defect.
#include <cstddef>
#include <cstdint>

#include "fmpc/common/error.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/runner.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = fmpc::fuzz::WriteInputFile(data, size, "scenario.yaml");
  try {
    const fmpc::sim::Scenario scenario = fmpc::io::LoadScenario(file);
    const fmpc::sim::ScenarioRunner runner(scenario);
  } catch (const fmpc::InputError&) {
  }
  return 0;
}
