// libFuzzer target: `--set KEY=VALUE` overrides, one per line of the input,
// applied to the shipped scenario named on the first line (paper when that
// line is not a shipped name), loaded and built as `fmpc run` does.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/runner.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const char* const kScenarios[] = {"paper",     "double_lane_change", "low_mu_curve",
                                           "racetrack", "step_steer",         "paper_clothoid"};
  std::vector<std::string> lines =
      fmpc::fuzz::Lines(std::string_view(reinterpret_cast<const char*>(data), size));
  std::string scenario = "paper";
  if (!lines.empty() && std::find(std::begin(kScenarios), std::end(kScenarios), lines.front()) !=
                            std::end(kScenarios)) {
    scenario = lines.front();
    lines.erase(lines.begin());
  }
  try {
    const fmpc::sim::ScenarioRunner runner(fmpc::io::LoadScenario(scenario, lines));
  } catch (const fmpc::InputError&) {
  }
  return 0;
}
