// libFuzzer target: a vehicle file (vehicles/*.yaml) read into
// vehicle::VehicleParams with its checks (io::LoadOptionsFile).
#include <cstddef>
#include <cstdint>

#include "fmpc/common/error.hpp"
#include "fmpc/io/options_yaml.hpp"
#include "fmpc/vehicle/params.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = fmpc::fuzz::WriteInputFile(data, size, "vehicle.yaml");
  try {
    fmpc::vehicle::VehicleParams params;
    fmpc::io::LoadOptionsFile(file, params);
  } catch (const fmpc::InputError&) {
  }
  return 0;
}
