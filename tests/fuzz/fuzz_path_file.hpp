// The body of the path-file fuzz targets (path_csv, gpx, lanelet): the input
// written as `name` (its extension picks the reader), read and built into a
// path by geometry::LoadPathFile (open or closed as detected), then a
// curvature-limited speed profile over it. Bad input must end in InputError.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/geometry/path_file.hpp"
#include "fuzz_input.hpp"

namespace fmpc::fuzz {

inline int FuzzPathFile(const std::uint8_t* data, std::size_t size, const std::string& name) {
  const std::string file = WriteInputFile(data, size, name);
  try {
    const geometry::Path path = geometry::LoadPathFile(file, {});
    geometry::SpeedOptions speed;
    speed.type = geometry::SpeedType::kCurvature;
    (void)geometry::BuildSpeedProfile(speed, path);
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace fmpc::fuzz
