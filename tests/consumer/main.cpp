// Builds a reference, an FMPC and one step of it, through the installed
// package only. Exit 0 when the step is solved and finite.
#include <cstdio>
#include <memory>

#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"

int main() {
  using namespace fmpc;
  const geometry::Segment segments[] = {geometry::Line(20.0), geometry::Arc(0.02, 100.0)};
  auto path = std::make_shared<const geometry::Path>(geometry::BuildSegmentPath({}, segments));
  geometry::SpeedOptions speed;
  speed.v0 = 12.0;
  auto profile =
      std::make_shared<const geometry::SpeedProfile>(geometry::BuildSpeedProfile(speed, *path));
  control::FmpcController fmpc(control::ControllerOptions{},
                               model::Reference(path, profile, model::ModelParams{}), 1.0);
  control::Measurement m;
  m.body.x = 25.0;
  m.body.y = 0.3;
  m.body.vx = 12.0;
  fmpc.Reset(m);
  const control::StepResult& r = fmpc.Step(m);
  std::printf("consumer: status %s, force [%.1f, %.1f, %.1f]\n", qp::ToString(r.qp.status),
              r.force(0), r.force(1), r.force(2));
  return r.qp.status == qp::QpStatus::kSolved && r.force.allFinite() ? 0 : 1;
}
