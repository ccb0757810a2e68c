// libFuzzer target: a CommonRoad-style lanelet XML file (geometry::ReadLanelets) read,
// built into a path (geometry::LoadPathFile: open or closed as detected), then
// a curvature-limited speed profile over it.
#include <cstddef>
#include <cstdint>

#include "fuzz_path_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return fmpc::fuzz::FuzzPathFile(data, size, "path.xml");
}
