// Builds a reference, an FMPC and one step of it, and loads the shipped
// `paper` scenario, through the installed package only. Prints the data
// folder it uses first ("data: <io::DataDir()>", checked by run.cmake); with
// `--data-dir` only that. Exit 0 when the scenario loads and the step is
// solved and finite.
#include <cstdio>
#include <cstring>
#include <memory>

#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/io/files.hpp"
#include "fmpc/scenario/scenario_file.hpp"

int main(int argc, char** argv) {
  using namespace fmpc;
  std::printf("data: %s\n", io::DataDir().c_str());
  if (argc > 1 && std::strcmp(argv[1], "--data-dir") == 0) return 0;
  const sim::Scenario paper = io::LoadScenario("paper");
  std::printf("consumer: scenario %s, vehicle %s\n", paper.name.c_str(),
              paper.vehicle_file.c_str());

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
