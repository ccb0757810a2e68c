// libFuzzer target: a GPX track or route (geometry::ReadGpx, WGS-84 to local ENU) read,
// built into a path (geometry::LoadPathFile: open or closed as detected), then
// a curvature-limited speed profile over it.
#include <cstddef>
#include <cstdint>

#include "fuzz_path_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return fmpc::fuzz::FuzzPathFile(data, size, "path.gpx");
}
