// Closed-loop behaviour: the exact linearisation demonstrated on the
// model-exact plant, the shipped scenarios, termination and determinism.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/kinodynamic_plant.hpp"
#include "fmpc/sim/runner.hpp"
#include "support/heap_counter.hpp"
#include "support/test_references.hpp"

namespace fmpc::sim {
namespace {

const char* TerminationName(const Metrics& m) {
  return ChoiceToName(m.termination, std::span(kTerminationNames));
}

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

// A curved reference with a clothoid (κ' ≠ 0) and a varying speed (v' ≠ 0).
model::Reference CurvedReference() {
  const std::vector<geometry::Segment> segments = {
      geometry::Line(10.0), geometry::Clothoid(30.0, 0.0, 0.03), geometry::Arc(0.03, 100.0)};
  geometry::SpeedOptions so;
  so.type = geometry::SpeedType::kSine;
  so.v0 = 14.0;
  so.amplitude = 1.5;
  so.wavelength = 60.0;
  return testing::SegmentReference(segments, so, 0.05);
}

struct ExactnessGap {
  double max_error = 0.0;  // max over the horizon of ‖x_p,realised − x_p,predicted‖∞
};

// One FMPC solve, then the plan applied open loop to the model-exact plant:
// continuous = (15)-(17) re-evaluated at every RK4 stage with the planned ν_i;
// held = the force of (15)-(17) at each sample instant, held for T_s.
ExactnessGap PlanVersusRealised(bool continuous) {
  const model::Reference ref = CurvedReference();
  control::ControllerOptions o = control::PaperOptions({});
  o.horizon.prediction_steps = 10;
  o.horizon.control_steps = 10;  // a varying ν over the horizon
  o.limits.lateral_velocity = false;
  o.limits.yaw_rate = false;
  control::FmpcController fmpc(o, ref, 1.0);
  KinodynamicPlant plant(ref);
  model::State x0;
  x0 << 0.4, -0.05, -0.6, 0.3, 0.05;
  plant.Reset(15.0, x0);
  fmpc.Reset(plant.measurement());
  const control::StepResult& r = fmpc.Step(plant.measurement());
  EXPECT_EQ(r.qp.status, qp::QpStatus::kSolved);
  const Eigen::VectorXd plan = fmpc.qp().x();
  const Eigen::MatrixXd predicted = fmpc.predicted();

  const double ts = o.horizon.sample_time, dt = 1e-3;
  const int substeps = static_cast<int>(std::lround(ts / dt));
  double s_guess = 15.0;
  auto locate = [&](const control::Measurement& m) {
    const model::Location loc = ref.Locate(m.body, s_guess);
    s_guess = loc.projection.s;
    return loc;
  };
  ExactnessGap gap;
  for (int i = 0; i < o.horizon.prediction_steps; ++i) {
    const Eigen::Vector3d nu = plan.segment<3>(3 * i);
    const model::Location at_sample = locate(plant.measurement());
    const model::Input held =
        model::FlatToInput(at_sample.states.xp, nu, at_sample.ref, ref.params());
    for (int k = 0; k < substeps; ++k) {
      plant.Step(
          [&](const control::Measurement& m) {
            if (!continuous) return held;
            const model::Location loc = ref.Locate(m.body, s_guess);
            return model::FlatToInput(loc.states.xp, nu, loc.ref, ref.params());
          },
          dt);
    }
    const model::FlatState realised = locate(plant.measurement()).states.xp;
    gap.max_error = std::max(gap.max_error, (realised - predicted.col(i)).cwiseAbs().maxCoeff());
  }
  return gap;
}

// The exact linearisation: with (15)-(17) evaluated continuously, the
// nonlinear model follows the FMPC's linear prediction to integration accuracy.
TEST(Exactness, ContinuousFlatFeedforwardFollowsThePrediction) {
  const ExactnessGap gap = PlanVersusRealised(/*continuous=*/true);
  EXPECT_LT(gap.max_error, 1e-6);
  std::printf("exactness: continuous flat feedforward, max |x_p - predicted| = %.3g\n",
              gap.max_error);
}

// With the forces held for T_s (the paper) the exactness is lost between
// samples: the gap is measured (recorded in docs/results.md).
TEST(Exactness, HeldForcesLeaveAMeasuredGap) {
  const ExactnessGap gap = PlanVersusRealised(/*continuous=*/false);
  std::printf("exactness: forces held for T_s, max |x_p - predicted| = %.3g\n", gap.max_error);
  EXPECT_GT(gap.max_error, 1e-4);  // far from exact ...
  EXPECT_LT(gap.max_error, 0.5);   // ... but the same trajectory
}

class ShippedScenarioTest : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {
};

// Every shipped scenario completes with both controllers.
TEST_P(ShippedScenarioTest, Completes) {
  const auto [name, kind] = GetParam();
  std::vector<std::string> sets;
  // The lap is 4-5 min of simulated time: under the sanitizers only its start.
  if (kSanitized && name == "racetrack") sets.push_back("sim.laps=0.15");
  // The GPX loop: half a lap (two of its four corners) keeps the test < 2 s.
  if (name == "gpx_loop") sets.push_back(kSanitized ? "sim.laps=0.25" : "sim.laps=0.5");
  const Scenario sc = io::LoadScenario(name, sets);
  const ScenarioRunner runner(sc);
  const RunOutput out = runner.Run(kind);
  EXPECT_TRUE(out.metrics.completed) << name << ": " << TerminationName(out.metrics);
  EXPECT_EQ(out.metrics.qp_failures, 0) << name;
  EXPECT_GT(out.metrics.distance_m, 10.0);
  for (const LogRow& row : out.rows) {
    ASSERT_TRUE(std::isfinite(row.e) && std::isfinite(row.fx_cmd) && std::isfinite(row.delta[0]))
        << name << " t=" << row.t;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, ShippedScenarioTest,
    ::testing::Combine(::testing::Values("paper", "paper_clothoid", "double_lane_change",
                                         "low_mu_curve", "racetrack", "gpx_loop"),
                       ::testing::Values("fmpc_paper", "ltv_paper", "fmpc", "ltv")),
    [](const auto& param_info) {
      return std::get<0>(param_info.param) + "_" + std::get<1>(param_info.param);
    });

// The paper's way of applying the FMPC (forces held for T_s) completes every
// scenario but the 80 km/h double lane change, where it leaves the corridor
// with the default allocation (docs/results.md): that case is asserted too,
// so a change in it is noticed.
// The real-time iteration on every shipped scenario but the 4-5 min lap.
INSTANTIATE_TEST_SUITE_P(RealTimeIteration, ShippedScenarioTest,
                         ::testing::Combine(::testing::Values("paper", "paper_clothoid",
                                                              "double_lane_change", "low_mu_curve"),
                                            ::testing::Values("nmpc_rti")),
                         [](const auto& param_info) {
                           return std::get<0>(param_info.param) + "_" +
                                  std::get<1>(param_info.param);
                         });

INSTANTIATE_TEST_SUITE_P(HeldForces, ShippedScenarioTest,
                         ::testing::Combine(::testing::Values("paper", "paper_clothoid",
                                                              "low_mu_curve"),
                                            ::testing::Values("fmpc_paper_held")));

// The real-time iteration tracks the paper scenario on the twin-track plant:
// bounded errors, and the LTV MPC's accuracy within a fifth (the two share the
// cost, the options and the QP; they differ in the linearisation).
TEST(ClosedLoop, RealTimeIterationTracksThePaperScenario) {
  const ScenarioRunner runner(io::LoadScenario("paper"));
  const Metrics rti = runner.Run("nmpc_rti").metrics;
  const Metrics ltv = runner.Run("ltv").metrics;
  ASSERT_TRUE(rti.completed) << TerminationName(rti);
  EXPECT_EQ(rti.fallbacks, 0);
  EXPECT_LT(rti.max_lateral_error_m, 0.15);
  EXPECT_LT(rti.rms_lateral_error_m, 0.05);
  EXPECT_LT(rti.rms_heading_error_rad, 0.1);
  EXPECT_NEAR(rti.rms_lateral_error_m, ltv.rms_lateral_error_m, 0.2 * ltv.rms_lateral_error_m);
  std::printf("paper: rms e nmpc_rti %.4g m, ltv %.4g m\n", rti.rms_lateral_error_m,
              ltv.rms_lateral_error_m);
}

TEST(ClosedLoop, HeldForcesLeaveTheCorridorInTheDoubleLaneChange) {
  const ScenarioRunner runner(io::LoadScenario("double_lane_change"));
  EXPECT_EQ(runner.Run("fmpc_paper_held").metrics.termination, Termination::kLeftCorridor);
  const ScenarioRunner measured(
      io::LoadScenario("double_lane_change", {"allocation.force_feedback=measured"}));
  EXPECT_TRUE(measured.Run("fmpc_paper_held").metrics.completed);
}

// The dual active-set method is a drop-in for the default: its QPs solve
// where GI's do, and both methods solve the same QPs to the same tolerances,
// so the closed loops agree (measured: within 5e-7 of the cost and 9e-7 m;
// asserted: 1e-5. Where a slack moves, the dual's larger proximal weight
// leaves its solution ~1e-6 from GI's inside the KKT tolerances, and the lane
// change amplifies that). The double lane change
// at H_p = H_c = 30 (LTV QPs whose slacks carry ρ = 1e6 against curvatures ~0.03: 44 of ltv's and
// 18 of ltv_paper's QPs ended in kMaxIterations before the proximal weight of
// a slack followed ρ), and two draws of the randomized campaign (seed 7,
// runs 47 and 286, deterministic: no computation delay) that still failed 2
// and 6 QPs with that weight at 1e-11·ρ instead of 1e-7·ρ (docs/qp.md §3.1).
TEST(ClosedLoop, DualActiveSetSolvesWhereGoldfarbIdnaniSolves) {
  struct Case {
    const char* scenario;
    const char* controller;
    std::vector<std::string> sets;
  };
  const std::vector<std::string> long_horizon = {"controller.horizon.prediction_steps=30",
                                                 "controller.horizon.control_steps=30"};
  const std::vector<Case> cases = {
      {"double_lane_change", "ltv", long_horizon},
      {"double_lane_change", "ltv_paper", long_horizon},
      {"double_lane_change",
       "ltv_paper",
       {"sim.duration=2.184", "road.mu=0.593", "initial.heading_error=0.0075", "initial.vy=-0.002",
        "initial.yaw_rate=-0.068", "sim.computation_delay=false", "sim.noise.seed=1935816428",
        "initial.e=-1.125", "speed.v0=4.02", "controller.horizon.prediction_steps=19",
        "controller.horizon.control_steps=5", "controller.horizon.sample_time=0.025"}},
      {"racetrack",
       "fmpc_paper",
       {"sim.duration=2.925", "road.mu=0.423", "initial.heading_error=-0.0552", "initial.vy=-0.263",
        "initial.yaw_rate=0.098", "sim.computation_delay=false", "sim.noise.seed=10887",
        "initial.e=-2.5", "sim.noise.position=0.0316", "sim.noise.heading=0.0015",
        "sim.noise.velocity=0.0783", "sim.noise.yaw_rate=0.00027", "speed.v_max=35.56",
        "speed.ay_max=4.01", "controller.horizon.prediction_steps=23",
        "controller.horizon.control_steps=3", "controller.horizon.sample_time=0.025"}},
  };
  for (const Case& c : cases) {
    std::vector<std::string> dual = c.sets;
    dual.push_back("controller.qp.solver=dual_active_set");
    const Metrics a =
        ScenarioRunner(io::LoadScenario(c.scenario, c.sets)).Run(c.controller).metrics;
    const Metrics b = ScenarioRunner(io::LoadScenario(c.scenario, dual)).Run(c.controller).metrics;
    const std::string what = std::string(c.scenario) + " " + c.controller;
    EXPECT_EQ(a.qp_failures, 0) << what;
    EXPECT_EQ(b.qp_failures, 0) << what;
    EXPECT_EQ(b.fallbacks, 0) << what;
    EXPECT_EQ(b.termination, a.termination) << what;
    EXPECT_NEAR(b.closed_loop_cost, a.closed_loop_cost, 1e-5 * a.closed_loop_cost) << what;
    EXPECT_NEAR(b.max_lateral_error_m, a.max_lateral_error_m, 1e-5) << what;
  }
}

// Three draws of the randomized campaign (docs/reliability.md) with the
// real-time iteration, where an active-set method left a QP unsolved:
// seed 11 run 169 (step steer, input curvatures 4e-4 to 1.9e7, slacks at
// ρ = 1e6) stopped both at 1000 proximal outer iterations (now 21: the
// zero-pivot test relative to H_jj and the lowered weights, docs/qp.md §3);
// seed 11 run 214 (low-μ curve, one sample of computation delay) made the
// dual method cycle to its 10 000-change cap from the working set carried
// over (now restarted from the empty set after 2(n + m) changes); and in
// seed 7 run 398 the dual method's outer iterations from the carried set
// stood still at a point 6e-5 off a bound of W for 1000 iterations (now
// restarted from the empty set at the first zero step). Every QP solved is the
// assertion: the two methods' closed loops on run 169 differ by more than
// round-off (max |e| 3.5 m with GI, 0.32 m with the dual method, as before
// the change; its QPs meet the tolerances of §2, relative to gradients of
// 1e10, that leave the small-curvature inputs loose).
TEST(ClosedLoop, CampaignDrawsOfTheRealTimeIterationSolveEveryQp) {
  const std::vector<std::string> run169 = {"sim.duration=2.958",
                                           "sim.plant=twin_track",
                                           "road.mu=0.878",
                                           "initial.heading_error=0.012",
                                           "initial.vy=-0.108",
                                           "initial.yaw_rate=-0.071",
                                           "sim.computation_delay=false",
                                           "sim.noise.seed=1277350179",
                                           "initial.e=-0.324",
                                           "sim.noise.position=0.0267",
                                           "sim.noise.heading=0.00829",
                                           "sim.noise.velocity=0.0679",
                                           "sim.noise.yaw_rate=0.00573",
                                           "speed.v0=10.57",
                                           "initial.vx=26.07",
                                           "controller.horizon.prediction_steps=28",
                                           "controller.horizon.control_steps=4",
                                           "controller.horizon.sample_time=0.05"};
  const std::vector<std::string> run214 = {"sim.duration=1.551",
                                           "sim.plant=twin_track",
                                           "road.mu=0.315",
                                           "initial.heading_error=0.0815",
                                           "initial.vy=-0.217",
                                           "initial.yaw_rate=-0.022",
                                           "sim.computation_delay=true",
                                           "sim.noise.seed=431200610",
                                           "initial.e=2.536",
                                           "speed.v0=29.46",
                                           "controller.horizon.prediction_steps=21",
                                           "controller.horizon.control_steps=4",
                                           "controller.horizon.sample_time=0.01"};
  const std::vector<std::string> run398 = {"sim.duration=2.878",
                                           "sim.plant=kinodynamic",
                                           "road.mu=0.359",
                                           "initial.heading_error=-0.0294",
                                           "initial.vy=-0.272",
                                           "initial.yaw_rate=-0.032",
                                           "sim.computation_delay=true",
                                           "sim.noise.seed=543086013",
                                           "initial.e=-1.138",
                                           "speed.v0=24.41",
                                           "controller.horizon.prediction_steps=24",
                                           "controller.horizon.control_steps=5",
                                           "controller.horizon.sample_time=0.01"};
  struct Draw {
    const char* scenario;
    const std::vector<std::string>& sets;
    Termination termination;  // run 398 slides out of its corridor at μ = 0.36 with either
  };
  for (const char* solver : {"active_set", "dual_active_set"}) {
    for (const Draw& draw : {Draw{"step_steer", run169, Termination::kFinished},
                             Draw{"low_mu_curve", run214, Termination::kFinished},
                             Draw{"low_mu_curve", run398, Termination::kLeftCorridor}}) {
      std::vector<std::string> with = draw.sets;
      with.push_back(std::string("controller.qp.solver=") + solver);
      const Metrics m =
          ScenarioRunner(io::LoadScenario(draw.scenario, with)).Run("nmpc_rti").metrics;
      const std::string what = std::string(draw.scenario) + " " + solver;
      EXPECT_EQ(m.qp_failures, 0) << what;
      EXPECT_EQ(m.fallbacks, 0) << what;
      EXPECT_EQ(m.termination, draw.termination) << what;
    }
  }
}

// The interior point solves the MPCs' QPs from its cold starting point every
// sample (docs/qp.md §5), to the same tolerances as GI, so the closed loops
// agree (measured: within 1.3e-7 of the cost and 1e-9 m; asserted: 1e-6).
// Started from the previous solution with reset slacks, as it was, it stalled
// at its 200-step cap in 71 to 145 of these runs' QPs and fell back.
TEST(ClosedLoop, InteriorPointSolvesThePaperRunAsGoldfarbIdnani) {
  const ScenarioRunner gi(io::LoadScenario("paper"));
  const ScenarioRunner ipm(io::LoadScenario("paper", {"controller.qp.solver=interior_point"}));
  for (const char* controller : {"fmpc_paper", "ltv_paper", "fmpc", "ltv"}) {
    const Metrics a = gi.Run(controller).metrics;
    const Metrics b = ipm.Run(controller).metrics;
    EXPECT_EQ(b.qp_failures, 0) << controller;
    EXPECT_EQ(b.fallbacks, 0) << controller;
    EXPECT_TRUE(b.completed) << controller;
    EXPECT_NEAR(b.closed_loop_cost, a.closed_loop_cost, 1e-6 * a.closed_loop_cost) << controller;
    EXPECT_NEAR(b.max_lateral_error_m, a.max_lateral_error_m, 1e-6) << controller;
    std::printf("paper %s: interior point - GI: cost %.3g (relative), max |e| %.3g m\n", controller,
                (b.closed_loop_cost - a.closed_loop_cost) / a.closed_loop_cost,
                b.max_lateral_error_m - a.max_lateral_error_m);
  }
}

// On the model-exact plant the FMPC with continuous flat feedforward tracks
// the speed exactly (ṽ is an integrator driven by ν_v, and ν_v = 0 at ṽ = 0):
// the runner's kinodynamic path, stage-wise force law and logging.
TEST(ClosedLoop, KinodynamicPlantIsModelExact) {
  const ScenarioRunner runner(io::LoadScenario("paper", {"sim.plant=kinodynamic"}));
  const RunOutput fmpc = runner.Run("fmpc_paper");
  EXPECT_TRUE(fmpc.metrics.completed);
  EXPECT_LT(fmpc.metrics.max_speed_error_mps, 1e-6);
  const RunOutput held = runner.Run("fmpc_paper_held");
  EXPECT_GT(held.metrics.max_speed_error_mps, 1e-3);  // holding the forces is not exact
  // The accelerometer of the model-exact plant reads F/m.
  const LogRow& row = fmpc.rows[300];  // t = 3 s (10 ms log)
  EXPECT_NEAR(row.ay, row.fy_cmd / runner.scenario().vehicle.mass, 1e-9);
}

TEST(ClosedLoop, NoiseAndDelayChangeTheRunAndSeedsDiffer) {
  const std::vector<std::string> base = {"sim.duration=3"};
  auto run = [](std::vector<std::string> sets) {
    return ScenarioRunner(io::LoadScenario("paper", sets)).Run("fmpc_paper");
  };
  auto with = [&](std::initializer_list<std::string> extra) {
    std::vector<std::string> sets = base;
    sets.insert(sets.end(), extra.begin(), extra.end());
    return sets;
  };
  const RunOutput clean = run(base);
  const RunOutput noisy = run(with({"sim.noise.yaw_rate=0.01"}));
  const RunOutput noisy2 = run(with({"sim.noise.yaw_rate=0.01", "sim.noise.seed=2"}));
  const RunOutput delayed = run(with({"sim.computation_delay=true"}));
  auto differs = [](const RunOutput& a, const RunOutput& b) {
    double d = 0;
    for (std::size_t k = 0; k < std::min(a.rows.size(), b.rows.size()); ++k) {
      d = std::max(d, std::abs(a.rows[k].delta[0] - b.rows[k].delta[0]));
    }
    return d;
  };
  EXPECT_GT(differs(clean, noisy), 1e-6);
  EXPECT_GT(differs(noisy, noisy2), 1e-6);
  EXPECT_GT(differs(clean, delayed), 1e-6);
  // With the delay, the first MPC command is computed from the same
  // measurement (no earlier one exists); from the second sample on, from the
  // previous sample's measurement.
  EXPECT_EQ(clean.rows[0].fy_cmd, delayed.rows[0].fy_cmd);
}

// The closed loop uses the heap only at setup and for the log: a run twice as
// long (2000 more plant, allocation and MPC-sample steps, all rows reserved
// up front) makes exactly as many heap calls, with noise and the
// computation delay on, for every controller and the open-loop manoeuvre.
TEST(ClosedLoop, LoopUsesNoHeap) {
  const auto heap_calls = [](const char* scenario, double duration, const char* kind) {
    const ScenarioRunner runner(io::LoadScenario(
        scenario, {"sim.duration=" + std::to_string(duration), "sim.noise.position=0.01",
                   "sim.noise.yaw_rate=0.001", "sim.computation_delay=true"}));
    const testing::HeapCounter counter;
    const RunOutput out = runner.Run(kind);
    EXPECT_TRUE(out.metrics.completed) << scenario;
    return counter.count();
  };
  for (const char* kind : {"fmpc_paper", "fmpc_paper_held", "ltv_paper", "nmpc_rti"}) {
    const std::size_t short_run = heap_calls("paper", 2.0, kind);
    EXPECT_EQ(heap_calls("paper", 4.0, kind), short_run) << kind;
    EXPECT_GT(short_run, 0U);  // the counter sees the setup
  }
  EXPECT_EQ(heap_calls("step_steer", 2.0, "open_loop"), heap_calls("step_steer", 1.0, "open_loop"));
}

// sim.log_period thins the log only: the metrics come from every allocation
// step. Truth for both: ComputeMetrics over the full 1 ms log (every step's
// row). At 10 ms the log is every tenth row of the 1 ms log plus the last,
// and the metrics are the same bit for bit but for the measured wall times
// (solve/step time, wall_time_s: two runs never time alike).
TEST(ClosedLoop, LogPeriodThinsTheLogNotTheMetrics) {
  const auto run = [](const char* period) {
    return ScenarioRunner(io::LoadScenario("paper", {"sim.duration=6.005",
                                                     std::string("sim.log_period=") + period}))
        .Run("fmpc");
  };
  const RunOutput fine = run("0.001"), coarse = run("0.01");
  ASSERT_EQ(fine.rows.size(), 6006U);
  ASSERT_EQ(coarse.rows.size(), 602U);  // t = 0, 0.01, ..., 6.0 and the last, 6.005
  for (std::size_t i = 0; i + 1 < coarse.rows.size(); ++i) {
    EXPECT_EQ(coarse.rows[i].t, fine.rows[10 * i].t);
    EXPECT_EQ(coarse.rows[i].e, fine.rows[10 * i].e);
    EXPECT_EQ(coarse.rows[i].delta[0], fine.rows[10 * i].delta[0]);
  }
  EXPECT_EQ(coarse.rows.back().t, fine.rows.back().t);
  const Metrics truth = ComputeMetrics(fine.rows);
  for (const Metrics* m : {&fine.metrics, &coarse.metrics}) {
    EXPECT_EQ(m->rms_lateral_error_m, truth.rms_lateral_error_m);
    EXPECT_EQ(m->max_lateral_error_m, truth.max_lateral_error_m);
    EXPECT_EQ(m->rms_heading_error_rad, truth.rms_heading_error_rad);
    EXPECT_EQ(m->rms_speed_error_mps, truth.rms_speed_error_mps);
    EXPECT_EQ(m->peak_vy_ratio, truth.peak_vy_ratio);
    EXPECT_EQ(m->peak_yaw_rate_ratio, truth.peak_yaw_rate_ratio);
    EXPECT_EQ(m->rms_steer_rate_radps, truth.rms_steer_rate_radps);
    EXPECT_EQ(m->rms_torque_rate_nmps, truth.rms_torque_rate_nmps);
    EXPECT_EQ(m->qp_iterations.mean, truth.qp_iterations.mean);
    EXPECT_EQ(m->mpc_steps, truth.mpc_steps);
    EXPECT_EQ(m->distance_m, truth.distance_m);
    EXPECT_EQ(m->sim_time_s, truth.sim_time_s);
  }
  // A thinned log alone would give other metrics (the check can fail).
  EXPECT_NE(ComputeMetrics(coarse.rows).rms_lateral_error_m, truth.rms_lateral_error_m);
}

TEST(ClosedLoop, LogPeriodMustBeAMultipleOfTheAllocationPeriod) {
  for (const char* bad : {"sim.log_period=0.0015", "sim.log_period=0.0005"}) {
    try {
      (void)ScenarioRunner(io::LoadScenario("paper", {bad}));
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("sim.log_period"));
      EXPECT_THAT(e.what(), ::testing::HasSubstr("whole multiple of sim.allocation_period"));
    }
  }
}

// closed_loop_cost is the stage_cost of the MPC samples summed, and each
// sample's stage cost holds at least the tracking part of the logged errors
// under the LTV weights (the input part is non-negative).
TEST(ClosedLoop, ClosedLoopCostSumsTheSamplesStageCost) {
  const ScenarioRunner runner(
      io::LoadScenario("paper", {"sim.duration=1", "sim.log_period=0.001", "initial.e=0.2"}));
  const control::LtvOptions ltv;
  for (const char* kind : {"fmpc_paper", "ltv"}) {
    const RunOutput out = runner.Run(kind);
    double sum = 0.0;
    int samples = 0;
    for (const LogRow& r : out.rows) {
      if (r.mpc_step == 0) continue;
      ++samples;
      sum += r.stage_cost;
      const double tracking =
          0.5 * (ltv.q_e * r.e * r.e + ltv.q_psi * r.heading_error * r.heading_error +
                 ltv.q_v * r.speed_error * r.speed_error);
      EXPECT_GE(r.stage_cost, tracking - 1e-9 * (1.0 + tracking)) << kind << " t = " << r.t;
    }
    EXPECT_EQ(samples, out.metrics.mpc_steps);
    EXPECT_NEAR(out.metrics.closed_loop_cost, sum, 1e-9 * sum) << kind;
    // The start 0.2 m off: the first sample alone weighs ½ q_e 0.04 ≈ 204.
    EXPECT_GT(out.metrics.closed_loop_cost, 0.5 * ltv.q_e * 0.04) << kind;
  }
}

TEST(ClosedLoop, OpenLoopStepSteerRuns) {
  const ScenarioRunner runner(io::LoadScenario("step_steer", {"maneuver.steer_deg=2"}));
  const RunOutput out = runner.Run("open_loop");
  EXPECT_TRUE(out.metrics.completed) << TerminationName(out.metrics);
  EXPECT_NEAR(out.rows.back().delta[0], 2.0 * M_PI / 180.0, 1e-3);
  EXPECT_NEAR(out.rows.back().delta[2], 0.0, 1e-12);
  EXPECT_GT(out.rows.back().yaw_rate, 0.1);  // steady left turn
  EXPECT_EQ(out.metrics.mpc_steps, 0);
}

TEST(ClosedLoop, DivergedRunIsReportedNotCompleted) {
  // A far too low friction for the curve: the car leaves the road.
  const ScenarioRunner runner(io::LoadScenario("paper", {"road.mu=0.1"}));
  const RunOutput out = runner.Run("ltv_paper");
  EXPECT_FALSE(out.metrics.completed);
  EXPECT_NE(out.metrics.termination, Termination::kFinished);
  EXPECT_FALSE(out.rows.empty());
}

// Issue 15 item 6: with no corridor, initial.e = 50 puts the start beside the
// curve, projecting past the path's end; the run "completed" with 0 s simulated.
TEST(ClosedLoop, StartProjectingOffThePathIsBadInput) {
  const std::vector<std::string> far = {"initial.e=50", "path.width_left=0", "path.width_right=0",
                                        "sim.max_lateral_error=100"};
  for (const char* plant : {"sim.plant=twin_track", "sim.plant=kinodynamic"}) {
    std::vector<std::string> sets = far;
    sets.emplace_back(plant);
    const Scenario sc = io::LoadScenario("paper", sets);
    try {
      const ScenarioRunner runner(sc);
      ADD_FAILURE() << plant << ": no InputError";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("initial.s, initial.e: expected a start that "
                                                 "projects onto the path, at a station in "
                                                 "[0, 278.8] m, got (s, e) = (0, 50) m"));
    }
  }
  // An offset that stays beside the path's stations is still a run.
  const std::vector<std::string> near = {"initial.e=4", "path.width_left=0", "path.width_right=0",
                                         "sim.duration=0.5"};
  EXPECT_NO_THROW(ScenarioRunner(io::LoadScenario("paper", near)).Run("fmpc_paper"));
}

TEST(ClosedLoop, RunsAreDeterministicWithNoiseAndDelay) {
  const std::vector<std::string> sets = {"sim.noise.position=0.01", "sim.noise.yaw_rate=0.002",
                                         "sim.computation_delay=true", "sim.duration=4"};
  const ScenarioRunner runner(io::LoadScenario("paper", sets));
  const RunOutput a = runner.Run("fmpc_paper");
  const RunOutput b = runner.Run("fmpc_paper");
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    ASSERT_EQ(a.rows[k].e, b.rows[k].e) << k;
    ASSERT_EQ(a.rows[k].delta[1], b.rows[k].delta[1]) << k;
  }
  EXPECT_TRUE(a.metrics.completed);
}

// Mirrored scenario (the curve to the right) gives the mirrored run.
TEST(ClosedLoop, MirroredScenarioGivesMirroredRun) {
  const ScenarioRunner left(io::LoadScenario("paper_clothoid", {"sim.duration=5"}));
  const ScenarioRunner right(io::LoadScenario(
      "paper_clothoid",
      {"sim.duration=5", "path.segments.1.kappa_end=-0.0166666667", "path.segments.2.radius=-60"}));
  for (const char* kind : {"fmpc_paper", "ltv_paper"}) {
    const RunOutput a = left.Run(kind), b = right.Run(kind);
    ASSERT_EQ(a.rows.size(), b.rows.size());
    double worst = 0;
    for (std::size_t k = 0; k < a.rows.size(); ++k) {
      worst =
          std::max({worst, std::abs(a.rows[k].e + b.rows[k].e), std::abs(a.rows[k].y + b.rows[k].y),
                    std::abs(a.rows[k].delta[0] + b.rows[k].delta[1])});
    }
    EXPECT_LT(worst, 1e-6) << kind;
  }
}

}  // namespace
}  // namespace fmpc::sim
