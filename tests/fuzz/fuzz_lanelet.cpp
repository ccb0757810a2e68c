// libFuzzer target: a CommonRoad-style lanelet XML file (geometry::ReadLanelets) read,
// built into a path (geometry::LoadPathFile: open or closed as detected), then
// a curvature-limited speed profile over it.
#include <cstddef>
#include <cstdint>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/geometry/path_file.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string file = fmpc::fuzz::WriteInputFile(data, size, "path.xml");
  try {
    const fmpc::geometry::Path path = fmpc::geometry::LoadPathFile(file, {});
    fmpc::geometry::SpeedOptions speed;
    speed.type = fmpc::geometry::SpeedType::kCurvature;
    (void)fmpc::geometry::BuildSpeedProfile(speed, path);
  } catch (const fmpc::InputError&) {
  }
  return 0;
}
