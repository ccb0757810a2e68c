// Plant/model mismatch and disturbances (issue 10 items 1-2): the plant keys,
// the estimated μ, the environment (wind window, μ patches by station) and
// what each plant does with it, against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/disturbance.hpp"
#include "fmpc/sim/plant.hpp"
#include "fmpc/sim/runner.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::sim {
namespace {

constexpr double kG = vehicle::kGravity;

// A straight 400 m road at a constant 15 m/s (no corridor).
Scenario StraightRoad() {
  Scenario sc;
  sc.name = "straight";
  sc.path.segments = {
      geometry::SegmentOptions{.type = geometry::SegmentType::kLine, .length = 400.0}};
  sc.speed.type = geometry::SpeedType::kConstant;
  sc.speed.v0 = 15.0;
  sc.initial.s = 50.0;
  sc.sim.duration = 12.0;
  return sc;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// ----------------------------------------------------------------- options

TEST(EstimatedMu, ZeroMeansTheRoad) {
  Scenario sc;
  sc.road.mu = 0.6;
  EXPECT_EQ(EstimatedMu(sc), 0.6);
  sc.controller.mu_estimate = 1.0;
  EXPECT_EQ(EstimatedMu(sc), 1.0);
}

TEST(FrictionPatches, MuByStationAtTheBoundaries) {
  RoadOptions road;
  road.mu = 0.9;
  road.patches = {{.s_start = 50.0, .s_end = 80.0, .mu = 0.5},
                  {.s_start = 80.0, .s_end = 90.0, .mu = 0.3},
                  {.s_start = 120.0, .s_end = 150.0, .mu = 0.2}};
  EXPECT_NO_THROW(road.Validate());
  EXPECT_EQ(road.MuAt(0.0), 0.9);
  EXPECT_EQ(road.MuAt(std::nextafter(50.0, 0.0)), 0.9);
  EXPECT_EQ(road.MuAt(50.0), 0.5);  // s_start belongs to the patch
  EXPECT_EQ(road.MuAt(std::nextafter(80.0, 0.0)), 0.5);
  EXPECT_EQ(road.MuAt(80.0), 0.3);  // s_end does not: the next patch starts there
  EXPECT_EQ(road.MuAt(100.0), 0.9);
  EXPECT_EQ(road.MuAt(149.0), 0.2);
  EXPECT_EQ(road.MuAt(150.0), 0.9);
  EXPECT_EQ(road.MuAt(1e6), 0.9);
}

TEST(FrictionPatches, ReversedOrOverlappingPatchesNameTheKey) {
  RoadOptions road;
  road.patches = {{.s_start = 50.0, .s_end = 40.0, .mu = 0.5}};
  EXPECT_NE(ErrorOf([&] { road.Validate(); }).find("patches.0.s_end: expected a station > s_start"),
            std::string::npos)
      << ErrorOf([&] { road.Validate(); });
  road.patches = {{.s_start = 50.0, .s_end = 80.0, .mu = 0.5},
                  {.s_start = 70.0, .s_end = 90.0, .mu = 0.5}};
  EXPECT_NE(ErrorOf([&] { road.Validate(); }).find("patches.1.s_start"), std::string::npos);

  // From a file: the full dotted key, the file and the line.
  const auto dir = std::filesystem::temp_directory_path() / "fmpc_patch_test";
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "patches.yaml").string();
  {
    std::ofstream out(file);
    out << "name: patches\npath:\n  segments:\n    - {type: line, length: 300}\n"
        << "road:\n  patches:\n    - {s_start: 10, s_end: 40, mu: 0.5}\n"
        << "    - {s_start: 60, s_end: 55, mu: 0.4}\n";
  }
  const std::string what = ErrorOf([&] { (void)io::LoadScenario(file); });
  EXPECT_NE(what.find("road.patches.1.s_end"), std::string::npos) << what;
  EXPECT_NE(what.find("patches.yaml"), std::string::npos) << what;
  // A patch's mu is range-checked like road.mu, and can be overridden by index.
  const std::string range = ErrorOf([&] { (void)io::LoadScenario(file, {"road.patches.0.mu=3"}); });
  EXPECT_NE(range.find("road.patches.0.mu"), std::string::npos) << range;
  const Scenario sc = io::LoadScenario(file, {"road.patches.1.s_end=70"});
  EXPECT_EQ(sc.road.patches.size(), 2U);
  EXPECT_EQ(sc.road.MuAt(65.0), 0.4);
  std::filesystem::remove_all(dir);
}

TEST(Disturbances, WindWindowAndRoad) {
  Scenario sc;
  sc.road.mu = 0.8;
  sc.road.grade = 0.03;
  sc.road.bank = -0.02;
  sc.road.patches = {{.s_start = 10.0, .s_end = 20.0, .mu = 0.4}};
  sc.disturbance = {.side_force = 1500.0, .yaw_moment = -300.0, .start = 3.0, .duration = 2.0};
  const Disturbances d(sc);
  const Environment before = d.At(2.999, 5.0, 0.7);
  EXPECT_EQ(before.side_force, 0.0);
  EXPECT_EQ(before.yaw_moment, 0.0);
  EXPECT_EQ(before.mu, 0.8);
  EXPECT_EQ(before.grade, 0.03);
  EXPECT_EQ(before.bank, -0.02);
  EXPECT_EQ(before.road_heading, 0.7);
  // The runner's times k T_a carry rounding: 3000 × 0.001 starts the wind.
  const Environment on = d.At(3000 * 0.001, 15.0);
  EXPECT_EQ(on.side_force, 1500.0);
  EXPECT_EQ(on.yaw_moment, -300.0);
  EXPECT_EQ(on.mu, 0.4);
  EXPECT_EQ(d.At(4.999, 0.0).side_force, 1500.0);
  EXPECT_EQ(d.At(5.0, 0.0).side_force, 0.0);
  sc.disturbance.duration = 0.0;  // to the end
  EXPECT_EQ(Disturbances(sc).At(1e4, 0.0).side_force, 1500.0);
}

TEST(PlantVehicle, ScalesAndShiftsOnlyThePlant) {
  Scenario sc;
  const vehicle::VehicleParams nominal = sc.vehicle;
  EXPECT_EQ(PlantVehicle(sc).mass, nominal.mass);  // defaults: the vehicle itself
  sc.plant = {.mass_scale = 1.2,
              .yaw_inertia_scale = 0.8,
              .cornering_stiffness_scale = 1.3,
              .cg_shift = 0.25};
  const vehicle::VehicleParams p = PlantVehicle(sc);
  EXPECT_DOUBLE_EQ(p.mass, 1.2 * nominal.mass);
  EXPECT_DOUBLE_EQ(p.yaw_inertia, 0.8 * nominal.yaw_inertia);
  EXPECT_DOUBLE_EQ(p.lf, nominal.lf + 0.25);
  EXPECT_DOUBLE_EQ(p.lr, nominal.lr - 0.25);
  EXPECT_DOUBLE_EQ(p.wheelbase(), nominal.wheelbase());
  EXPECT_EQ(sc.vehicle.mass, nominal.mass);  // the controller's vehicle is untouched
  sc.plant.cg_shift = nominal.lr + 0.01;
  const std::string what = ErrorOf([&] { sc.Validate(); });
  EXPECT_NE(what.find("plant.cg_shift"), std::string::npos) << what;
}

// ------------------------------------------------- the model-exact plant

// One allocation period of the model-exact plant with a held zero force, from
// zero tracking error on a straight road: the finite difference of the body
// velocities is the disturbance's acceleration, exactly (RK4 integrates a
// constant derivative exactly).
struct Rates3 {
  double vx, vy, yaw;  // finite differences [m/s², m/s², rad/s²]
};
Rates3 OneStep(const std::vector<std::string>& sets, const Environment& env) {
  Scenario sc = StraightRoad();
  sc.sim.plant = PlantKind::kKinodynamic;
  for (const std::string& s : sets) {
    if (s == "mass") sc.plant.mass_scale = 1.2;
    if (s == "inertia") sc.plant.yaw_inertia_scale = 0.8;
  }
  const ScenarioRunner runner(sc);
  const model::Reference& ref = runner.reference();
  const Rates rates = RatesOf(sc);
  const std::unique_ptr<Plant> plant = MakePlant(sc, ref, rates);
  const model::ReferencePoint r0 = ref.At(sc.initial.s);
  plant->Reset(sc.initial, r0, r0.v);
  const control::Measurement a = plant->Measure(0.0);
  EXPECT_TRUE(plant->Advance(ForceLaw{}, env));
  const control::Measurement b = plant->Measure(rates.allocation_period);
  const double dt = rates.allocation_period;
  return {(b.body.vx - a.body.vx) / dt, (b.body.vy - a.body.vy) / dt,
          (b.body.yaw_rate - a.body.yaw_rate) / dt};
}

TEST(ModelExactPlant, DisturbancesAreTheBodyWrench) {
  const Scenario sc = StraightRoad();
  const double m = sc.vehicle.mass, iz = sc.vehicle.yaw_inertia;
  constexpr double kRel = 1e-9;
  const double f = 1500.0, mz = 800.0, grade = 0.03, bank = 0.05;
  // Side force: v̇_y = F / m_plant.
  EXPECT_NEAR(OneStep({}, {.side_force = f}).vy, f / m, kRel * f / m);
  EXPECT_NEAR(OneStep({"mass"}, {.side_force = f}).vy, f / (1.2 * m), kRel * f / m);
  // Yaw moment: γ̇ = M / I_plant.
  EXPECT_NEAR(OneStep({}, {.yaw_moment = mz}).yaw, mz / iz, kRel * mz / iz);
  EXPECT_NEAR(OneStep({"inertia"}, {.yaw_moment = mz}).yaw, mz / (0.8 * iz), kRel * mz / iz);
  // Grade: v̇ = −g sin θ (any mass); bank: v̇_y = −g sin φ.
  const Rates3 up = OneStep({"mass"}, {.grade = grade});
  EXPECT_NEAR(up.vx, -kG * std::sin(grade), kRel * kG);
  EXPECT_NEAR(up.vy, 0.0, 1e-12);
  const Rates3 banked = OneStep({}, {.bank = bank});
  EXPECT_NEAR(banked.vy, -kG * std::sin(bank), kRel * kG);
  EXPECT_NEAR(banked.vx, 0.0, 1e-12);
  // Nothing: nothing moves.
  const Rates3 calm = OneStep({}, {});
  EXPECT_EQ(calm.vy, 0.0);
  EXPECT_EQ(calm.yaw, 0.0);
}

// ------------------------------------------------- the twin-track plant

TEST(TwinTrackPlant, StaticLoadsFollowTheCgShiftAndMass) {
  Scenario sc = StraightRoad();
  sc.plant.mass_scale = 1.2;
  sc.plant.cg_shift = 0.3;
  const ScenarioRunner runner(sc);
  const std::unique_ptr<Plant> plant = MakePlant(sc, runner.reference(), RatesOf(sc));
  const model::ReferencePoint r0 = runner.reference().At(sc.initial.s);
  plant->Reset(sc.initial, r0, r0.v);
  LogRow row;
  plant->Log(row, model::Input::Zero());
  const vehicle::VehicleParams& v = sc.vehicle;  // nominal
  const double m = 1.2 * v.mass, length = v.lf + v.lr, d = 0.3;
  const double front = row.fz[0] + row.fz[1], rear = row.fz[2] + row.fz[3];
  EXPECT_NEAR(front, m * kG * (v.lr - d) / length, 1e-9 * m * kG);
  EXPECT_NEAR(rear, m * kG * (v.lf + d) / length, 1e-9 * m * kG);
}

// Closed loop on a straight road to a steady state: the tyres hold the car
// against the slope, and the quasi-static load transfer of those ground
// forces is the closed form.
struct Steady {
  LogRow last;
  double vx_rate = 0.0, vy_rate = 0.0;  // over the last second [m/s²]
};
Steady SteadyRun(double grade, double bank) {
  Scenario sc = StraightRoad();
  sc.road.grade = grade;
  sc.road.bank = bank;
  const ScenarioRunner runner(sc);
  const RunOutput out = runner.Run("fmpc");
  EXPECT_TRUE(out.metrics.completed);
  const LogRow& last = out.rows.back();
  const LogRow& earlier = out.rows[out.rows.size() - 1001];
  const double span = last.t - earlier.t;
  return {last, (last.vx - earlier.vx) / span, (last.vy - earlier.vy) / span};
}

TEST(TwinTrackPlant, GradeShiftsTheAxleLoadsByTheClosedForm) {
  const vehicle::VehicleParams v;
  const double theta = 0.03, length = v.wheelbase(), m = v.mass, h = v.cg_height;
  const Steady s = SteadyRun(theta, 0.0);
  EXPECT_LT(std::abs(s.vx_rate), 1e-4);
  const LogRow& r = s.last;
  const double sum = r.fz[0] + r.fz[1] + r.fz[2] + r.fz[3];
  EXPECT_NEAR(sum, m * kG * std::cos(theta), 1e-9 * m * kG);
  // The ground forces push m g sin θ plus the drag: rear gains h/L of that.
  const double drag = 0.5 * v.air_density * v.drag_area * r.vx * r.vx;
  const double transfer = h * (m * kG * std::sin(theta) + drag) / length;
  const double rear = r.fz[2] + r.fz[3];
  EXPECT_NEAR(rear, m * kG * std::cos(theta) * v.lf / length + transfer, 0.5);
  EXPECT_GT(m * kG * std::sin(theta) * h / length, 70.0);  // the grade's share is not small
  EXPECT_NEAR(r.grade, theta, 0.0);
}

TEST(TwinTrackPlant, BankShiftsTheSideLoadsByTheClosedForm) {
  const vehicle::VehicleParams v;
  ASSERT_EQ(v.track_front, v.track_rear);
  const double phi = 0.05, m = v.mass, h = v.cg_height, t = v.track_front;
  const Steady s = SteadyRun(0.0, phi);
  EXPECT_LT(std::abs(s.vy_rate), 1e-4);
  EXPECT_LT(std::abs(s.last.yaw_rate), 5e-4);
  const LogRow& r = s.last;
  const double sum = r.fz[0] + r.fz[1] + r.fz[2] + r.fz[3];
  EXPECT_NEAR(sum, m * kG * std::cos(phi), 1e-9 * m * kG);
  // The tyres push m g sin φ to the left; each side's load moves by
  // m g sin φ h / t, onto the lower (right) side.
  const double shift = m * kG * std::sin(phi) * h / t;
  const double left = r.fz[0] + r.fz[2], right = r.fz[1] + r.fz[3];
  EXPECT_NEAR(right - left, 2.0 * shift, 0.5);
  EXPECT_GT(shift, 200.0);
  EXPECT_NEAR(r.bank, phi, 0.0);
}

// ------------------------------------------------------------ closed loop

TEST(ClosedLoop, MismatchAndDisturbancesComplete) {
  Scenario sc =
      io::LoadScenario("paper", {"plant.mass_scale=1.2", "disturbance.side_force=1500",
                                 "disturbance.start=3", "road.grade=0.03", "road.bank=0.05"});
  sc.road.patches = {{.s_start = 120.0, .s_end = 150.0, .mu = 0.5}};
  const ScenarioRunner runner(sc);
  const RunOutput out = runner.Run("fmpc");
  EXPECT_TRUE(out.metrics.completed);
  bool on_patch = false;
  for (const LogRow& r : out.rows) {
    EXPECT_EQ(r.dist_fy, r.t < 3.0 - 1e-9 ? 0.0 : 1500.0) << r.t;
    EXPECT_EQ(r.road_mu, (r.s >= 120.0 && r.s < 150.0) ? 0.5 : 1.0) << r.s;
    on_patch = on_patch || r.road_mu == 0.5;
    EXPECT_EQ(r.grade, 0.03);
    EXPECT_EQ(r.bank, 0.05);
    EXPECT_EQ(r.dist_mz, 0.0);
  }
  EXPECT_TRUE(on_patch);
}

TEST(ClosedLoop, LimitsAndAllocationUseTheEstimatedMu) {
  const auto run = [](const char* estimate) {
    const ScenarioRunner runner(io::LoadScenario(
        "paper",
        {"road.mu=0.6", std::string("controller.mu_estimate=") + estimate, "sim.duration=3"}));
    return runner.Run("fmpc");
  };
  const RunOutput wrong = run("1.0");
  const control::LimitOptions limits;
  for (const LogRow& r : wrong.rows) {
    EXPECT_EQ(r.road_mu, 0.6);  // the tyres keep the true road
    EXPECT_DOUBLE_EQ(r.yaw_rate_limit, control::SoftLimits(limits, 1.0, r.vx)[1]);
  }
  // An estimate equal to road.mu is the run of "0: road.mu", bit for bit; a
  // wrong one changes the controller and the allocation (different commands).
  const RunOutput right = run("0.6"), zero = run("0");
  ASSERT_EQ(right.rows.size(), zero.rows.size());
  ASSERT_EQ(wrong.rows.size(), zero.rows.size());
  bool differs = false;
  for (std::size_t k = 0; k < zero.rows.size(); ++k) {
    EXPECT_EQ(right.rows[k].e, zero.rows[k].e);
    EXPECT_EQ(right.rows[k].delta[0], zero.rows[k].delta[0]);
    differs = differs || wrong.rows[k].delta[0] != zero.rows[k].delta[0];
  }
  EXPECT_TRUE(differs);
}

TEST(ClosedLoop, DisturbedLoopUsesNoHeap) {
  const auto heap_calls = [](const char* plant, double duration) {
    Scenario sc = io::LoadScenario(
        "paper", {"sim.duration=" + std::to_string(duration), std::string("sim.plant=") + plant,
                  "disturbance.side_force=500", "disturbance.start=0.5", "road.grade=0.01"});
    sc.road.patches = {{.s_start = 5.0, .s_end = 10.0, .mu = 0.8},
                       {.s_start = 20.0, .s_end = 30.0, .mu = 0.9}};
    const ScenarioRunner runner(sc);
    const testing::HeapCounter counter;
    const RunOutput out = runner.Run("fmpc");
    EXPECT_TRUE(out.metrics.completed);
    return counter.count();
  };
  for (const char* plant : {"twin_track", "kinodynamic"}) {
    EXPECT_EQ(heap_calls(plant, 3.0), heap_calls(plant, 1.5)) << plant;
  }
}

}  // namespace
}  // namespace fmpc::sim
