// References of the controller tests: a segment path with a speed profile.
#pragma once

#include <memory>
#include <vector>

#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/reference.hpp"

namespace fmpc::testing {

/// The open path of `segments` (sampled every `spacing` m) with speed profile
/// `speed` and the default model parameters.
inline model::Reference SegmentReference(const std::vector<geometry::Segment>& segments,
                                         const geometry::SpeedOptions& speed, double spacing) {
  auto path = std::make_shared<const geometry::Path>(
      geometry::BuildSegmentPath({}, segments, false, spacing));
  auto profile =
      std::make_shared<const geometry::SpeedProfile>(geometry::BuildSpeedProfile(speed, *path));
  return model::Reference(path, profile, model::ModelParams{});
}

/// The same at the constant speed v [m/s].
inline model::Reference SegmentReference(const std::vector<geometry::Segment>& segments, double v,
                                         double spacing) {
  geometry::SpeedOptions so;
  so.type = geometry::SpeedType::kConstant;
  so.v0 = v;
  return SegmentReference(segments, so, spacing);
}

}  // namespace fmpc::testing
