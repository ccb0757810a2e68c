// The closed loop's parts on their own: the controller factory, the rates,
// the plants behind the Plant interface, the sensor (noise, delay) and the
// end conditions, each against a closed form or an exact expectation.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/control/factory.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/plant.hpp"
#include "fmpc/sim/runner.hpp"
#include "fmpc/sim/sensor.hpp"
#include "fmpc/sim/termination.hpp"

namespace fmpc::sim {
namespace {

TEST(ControllerFactory, EveryEntryBuildsTheControllerOfItsName) {
  const ScenarioRunner runner(io::LoadScenario("paper"));
  const Scenario& sc = runner.scenario();
  ASSERT_EQ(control::Controllers().size(), 6U);
  for (const control::ControllerEntry& e : control::Controllers()) {
    const auto c = control::MakeController(e.name, sc.controller, runner.reference(), sc.road.mu,
                                           CapabilityFor(sc));
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->name(), e.name);
    EXPECT_EQ(control::FindController(e.name), &e);
  }
}

TEST(ControllerFactory, UnknownNameNamesTheKeyAndTheChoices) {
  const ScenarioRunner runner(io::LoadScenario("paper"));
  const Scenario& sc = runner.scenario();
  try {
    (void)control::MakeController("mpcc", sc.controller, runner.reference(), sc.road.mu, {},
                                  "--controller");
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("--controller"), std::string::npos) << what;
    EXPECT_NE(what.find("fmpc, ltv, fmpc_paper, fmpc_paper_held, ltv_paper, nmpc_rti"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("'mpcc'"), std::string::npos) << what;
  }
  EXPECT_EQ(control::FindController("mpcc"), nullptr);
  EXPECT_THROW(runner.Check("mpcc"), InputError);
  EXPECT_NO_THROW(runner.Check(kOpenLoop));
}

TEST(ControllerFactory, ModelParamsComeFromTheVehicle) {
  const Scenario sc = io::LoadScenario("paper");
  const model::ModelParams given = control::ModelParamsFor(sc.vehicle, false, 41000.0);
  EXPECT_EQ(given.mass, sc.vehicle.mass);
  EXPECT_EQ(given.yaw_inertia, sc.vehicle.yaw_inertia);
  EXPECT_EQ(given.lf, sc.vehicle.lf);
  EXPECT_EQ(given.lr, sc.vehicle.lr);
  EXPECT_EQ(given.cornering_stiffness, 41000.0);
  EXPECT_FALSE(given.sideslip_amendment);
  // 0: from the tyre model, a positive stiffness of the order of 20 /rad times
  // a rear wheel's static load (docs/theory.md §4).
  const model::ModelParams from_tyre = control::ModelParamsFor(sc.vehicle, true, 0.0);
  const double rear_load =
      sc.vehicle.mass * 9.81 * sc.vehicle.lf / (sc.vehicle.lf + sc.vehicle.lr) / 2;
  EXPECT_GT(from_tyre.cornering_stiffness, 10.0 * rear_load);
  EXPECT_LT(from_tyre.cornering_stiffness, 40.0 * rear_load);
}

TEST(Rates, WholeMultiplesOrANamedError) {
  Scenario sc = io::LoadScenario("paper");
  sc.sim.dt = 0.0005;
  sc.sim.allocation_period = 0.001;
  sc.controller.horizon.sample_time = 0.05;
  sc.sim.duration = 10.0;
  const Rates r = RatesOf(sc);
  EXPECT_EQ(r.plant_steps, 2);
  EXPECT_EQ(r.mpc_every, 50);
  EXPECT_EQ(r.steps, 10000);
  sc.controller.horizon.sample_time = 0.0505;
  try {
    (void)RatesOf(sc);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.horizon.sample_time"), std::string::npos);
  }
}

// Both plants put the vehicle where the initial options say: located on the
// reference, the reset pose gives back initial.s, e and heading error.
TEST(Plants, ResetPutsTheVehicleAtTheInitialOffset) {
  for (const char* plant : {"twin_track", "kinodynamic"}) {
    const Scenario sc =
        io::LoadScenario("paper", {std::string("sim.plant=") + plant, "initial.s=30",
                                   "initial.e=0.4", "initial.heading_error=0.02"});
    const ScenarioRunner runner(sc);
    const model::Reference& ref = runner.reference();
    const std::unique_ptr<Plant> p = MakePlant(sc, ref, RatesOf(sc));
    const model::ReferencePoint r0 = ref.At(sc.initial.s);
    p->Reset(sc.initial, r0, r0.v);
    const control::Measurement m = p->Measure(1.25);
    EXPECT_EQ(m.t, 1.25) << plant;
    const model::Location loc = ref.LocateGlobal(m.body);
    EXPECT_NEAR(loc.projection.s, 30.0, 1e-6) << plant;
    EXPECT_NEAR(loc.projection.e, 0.4, 1e-6) << plant;
    EXPECT_NEAR(m.body.psi - r0.psi_p, 0.02, 1e-9) << plant;
  }
}

control::Measurement Pose(double x) {
  control::Measurement m;
  m.body = {x, 2.0, 0.3, 15.0, 0.1, 0.05};
  return m;
}

TEST(Sensor, NoNoiseIsTheTruthAndTheDelayIsOneSample) {
  SimOptions sim;
  Sensor plain(sim);
  const control::Measurement a = Pose(1.0), b = Pose(2.0), c = Pose(3.0);
  EXPECT_EQ(plain.Noisy(a).body.x, 1.0);
  EXPECT_EQ(plain.ForStep(a).body.x, 1.0);
  EXPECT_EQ(plain.ForStep(b).body.x, 2.0);
  sim.computation_delay = true;
  Sensor delayed(sim);
  EXPECT_EQ(delayed.ForStep(a).body.x, 1.0);  // nothing older at the first sample
  EXPECT_EQ(delayed.ForStep(b).body.x, 1.0);
  EXPECT_EQ(delayed.ForStep(c).body.x, 2.0);
}

TEST(Sensor, NoiseHasTheStatedDeviationsAndTheSeedReproducesIt) {
  SimOptions sim;
  sim.noise.position = 0.2;
  sim.noise.yaw_rate = 0.01;
  sim.noise.seed = 7;
  Sensor s(sim), same(sim);
  sim.noise.seed = 8;
  Sensor other(sim);
  constexpr int kN = 40000;
  double sx = 0, sxx = 0, sg = 0, sgg = 0;
  bool all_same = true, all_other = true;
  for (int i = 0; i < kN; ++i) {
    const control::Measurement m = s.Noisy(Pose(0.0));
    all_same = all_same && m.body.x == same.Noisy(Pose(0.0)).body.x;
    all_other = all_other && m.body.x == other.Noisy(Pose(0.0)).body.x;
    EXPECT_EQ(m.body.vx, 15.0);  // no velocity noise asked for
    sx += m.body.x;
    sxx += m.body.x * m.body.x;
    sg += m.body.yaw_rate - 0.05;
    sgg += (m.body.yaw_rate - 0.05) * (m.body.yaw_rate - 0.05);
  }
  EXPECT_TRUE(all_same);
  EXPECT_FALSE(all_other);
  // Sample mean within 4 standard errors; sample std within 2 %.
  EXPECT_NEAR(sx / kN, 0.0, 4 * 0.2 / std::sqrt(kN));
  EXPECT_NEAR(std::sqrt(sxx / kN), 0.2, 0.004);
  EXPECT_NEAR(sg / kN, 0.0, 4 * 0.01 / std::sqrt(kN));
  EXPECT_NEAR(std::sqrt(sgg / kN), 0.01, 0.0002);
}

LogRow Row(double s, double e, double v) {
  LogRow r;
  r.s = s;
  r.e = e;
  r.v_tangential = v;
  return r;
}

TEST(EndCheck, OpenPathDivergenceCorridorAndEnd) {
  const geometry::Segment line[] = {geometry::Line(100.0)};
  geometry::Path path = geometry::BuildSegmentPath({}, line);
  path.set_corridor(geometry::Corridor::Constant(2.0, 1.0));
  SimOptions sim;
  sim.max_lateral_error = 1.5;
  EndCheck end(sim, path, 0.001, 1000);
  EXPECT_FALSE(end.After(Row(10, 0.5, 10), 0).has_value());
  EXPECT_EQ(end.After(Row(10, -1.2, 10), 1), Termination::kLeftCorridor);  // right width 1
  EXPECT_EQ(end.After(Row(10, 1.8, 10), 2), Termination::kDiverged);       // before the corridor
  EXPECT_EQ(end.After(Row(100.01, 0, 10), 3), Termination::kFinished);     // past the end
  EXPECT_EQ(end.After(Row(50, 0, 10), 1000), Termination::kFinished);      // the last step
  EXPECT_TRUE(Completed(Termination::kFinished));
  EXPECT_TRUE(Completed(Termination::kDurationBeforeLaps));
  EXPECT_FALSE(Completed(Termination::kDiverged));
  EXPECT_FALSE(Completed(Termination::kLeftCorridor));
  EXPECT_FALSE(Completed(Termination::kNonFinite));
  EXPECT_FALSE(Completed(Termination::kNothingSimulated));
}

// Issue 15 item 6: a run that would complete at its first row simulated no
// time and is not completed.
TEST(EndCheck, NothingSimulatedIsNeverCompleted) {
  const geometry::Segment line[] = {geometry::Line(100.0)};
  const geometry::Path path = geometry::BuildSegmentPath({}, line);
  SimOptions sim;
  EndCheck past_end(sim, path, 0.001, 1000);
  EXPECT_EQ(past_end.After(Row(100.5, 0, 10), 0), Termination::kNothingSimulated);
  EndCheck no_steps(sim, path, 0.001, 0);
  EXPECT_EQ(no_steps.After(Row(10, 0, 10), 0), Termination::kNothingSimulated);
  EndCheck later(sim, path, 0.001, 1000);
  EXPECT_FALSE(later.After(Row(99.9, 0, 10), 0).has_value());
  EXPECT_EQ(later.After(Row(100.5, 0, 10), 1), Termination::kFinished);
  sim.max_lateral_error = 1.0;  // a failure at the first row stays what it is
  EndCheck diverged(sim, path, 0.001, 1000);
  EXPECT_EQ(diverged.After(Row(10, 2, 10), 0), Termination::kDiverged);
}

// On a closed circle of length L at constant speed V the distance after row k
// is k T_a V, so `laps` laps end at the first k with k T_a V ≥ laps L.
TEST(EndCheck, LapsEndAtTheDistanceDriven) {
  const double radius = 50.0, length = 2 * std::numbers::pi * radius;
  const geometry::Segment circle[] = {geometry::Arc(1.0 / radius, length)};
  const geometry::Path path = geometry::BuildSegmentPath({}, circle, true);
  SimOptions sim;
  sim.laps = 1.5;
  const double ta = 0.01, v = 20.0;
  const long expected = static_cast<long>(std::ceil(sim.laps * path.length() / (v * ta)));
  EndCheck end(sim, path, ta, 100000);
  long k = 0;
  while (!end.After(Row(0, 0, v), k).has_value()) ++k;
  EXPECT_EQ(k, expected);
  EndCheck short_run(sim, path, ta, 100);
  long j = 0;
  std::optional<Termination> t;
  while (!(t = short_run.After(Row(0, 0, v), j))) ++j;
  EXPECT_EQ(j, 100);
  EXPECT_EQ(t, Termination::kDurationBeforeLaps);
}

}  // namespace
}  // namespace fmpc::sim
