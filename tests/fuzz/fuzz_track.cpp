// libFuzzer target: a race-track CSV file (tracks/*.csv) read and fitted
// (geometry::LoadTrackCsv), then a curvature-limited speed profile over it.
#include <cstddef>
#include <cstdint>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = fmpc::fuzz::WriteInputFile(data, size, "track.csv");
  try {
    const fmpc::geometry::Path path = fmpc::geometry::LoadTrackCsv(file);
    fmpc::geometry::SpeedOptions speed;
    speed.type = fmpc::geometry::SpeedType::kCurvature;
    (void)fmpc::geometry::BuildSpeedProfile(speed, path);
  } catch (const fmpc::InputError&) {
  }
  return 0;
}
