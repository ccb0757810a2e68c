// The control-loop queries use no heap (fmpc::testing::HeapCounter).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "fmpc/geometry/options.hpp"
#include "geometry_test_util.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::geometry {
namespace {

TEST(GeometryHeap, QueriesUseNoHeap) {
  const Path& track = testing::Track("Monza");
  const std::vector<Segment> segments{Line(50.0), Clothoid(20.0, 0.0, 0.05), Arc(0.05, 30.0)};
  const Path road = BuildSegmentPath({}, segments);
  const SpeedProfile speed = BuildSpeedProfile(
      {.type = SpeedType::kCurvature, .ay_max = 6.0, .ax_max = 2.0, .ax_min = -5.0}, track);
  const SpeedProfile ramp =
      BuildSpeedProfile({.type = SpeedType::kRampTime, .v0 = 5.0, .v1 = 15.0}, road);
  double sum = 0.0;
  fmpc::testing::HeapCounter counter;
  for (const Path* path : {&track, &road}) {
    for (double s = -20.0; s < path->length() + 20.0; s += 7.3) {
      const PathSample p = path->Sample(s);
      const Projection q = path->Project(p.x + 1.0, p.y - 0.5, s + 2.0, 5.0);
      sum += p.kappa + p.dkappa + p.ddkappa + q.e + q.at.psi;
      sum += path->corridor().width_left(s) < 1e300 ? path->corridor().width_right(s) : 0.0;
      sum += speed.Sample(s).ddv + ramp.Sample(s).ddv + path->Wrap(s);
    }
    sum += path->ProjectGlobal(100.0, 50.0).e;
  }
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace fmpc::geometry
