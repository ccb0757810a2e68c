#include "fmpc/sim/runner.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "fmpc/common/error.hpp"
#include "fmpc/control/allocation.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "fmpc/sim/kinodynamic_plant.hpp"
#include "fmpc/vehicle/maneuver.hpp"
#include "fmpc/vehicle/plant.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace fmpc::sim {

namespace {

// Whole number of `small` in `large` (InputError naming key if not one).
int Ratio(double large, double small, const char* key, const char* of) {
  const double r = large / small;
  const double n = std::round(r);
  if (n < 1 || std::abs(r - n) > 1e-6 * n) {
    ThrowInputError({"", 0, key},
                    std::string("a whole multiple of ") + of + " (" + NumberText(small) + " s)",
                    NumberText(large));
  }
  return static_cast<int>(n);
}

bool Finite(const control::Measurement& m) {
  const auto& b = m.body;
  return std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.psi) && std::isfinite(b.vx) &&
         std::isfinite(b.vy) && std::isfinite(b.yaw_rate);
}

constexpr double kProgressInterval = 0.1;  // s of simulated time between progress calls

}  // namespace

void SimOptions::Validate() const {
  if (allocation_period < dt * (1 - 1e-9)) {
    ThrowInputError({"", 0, "allocation_period"}, "at least dt (" + NumberText(dt) + " s)",
                    NumberText(allocation_period));
  }
}

void Scenario::Validate() const {
  Ratio(sim.allocation_period, sim.dt, "sim.allocation_period", "sim.dt");
  Ratio(controller.horizon.sample_time, sim.allocation_period, "controller.horizon.sample_time",
        "sim.allocation_period");
}

const char* ControllerLabel(ControllerKind kind) noexcept {
  switch (kind) {
    case ControllerKind::kFmpc:
      return "FMPC (continuous flat feedforward)";
    case ControllerKind::kFmpcHeld:
      return "FMPC (forces held for T_s)";
    case ControllerKind::kLtv:
      return "LTV MPC";
    case ControllerKind::kOpenLoop:
      return "open loop";
  }
  return "?";
}

model::ModelParams ModelParamsFor(const vehicle::VehicleParams& vehicle,
                                  const ReferenceOptions& reference) {
  model::ModelParams p;
  p.mass = vehicle.mass;
  p.yaw_inertia = vehicle.yaw_inertia;
  p.lf = vehicle.lf;
  p.lr = vehicle.lr;
  p.cornering_stiffness = reference.cornering_stiffness > 0
                              ? reference.cornering_stiffness
                              : 0.5 * vehicle::AxleCorneringStiffness(vehicle).rear;
  p.sideslip_amendment = reference.sideslip_amendment;
  return p;
}

ScenarioRunner::ScenarioRunner(const Scenario& scenario) : scenario_(scenario) {
  scenario_.Validate();
  auto path = std::make_shared<const geometry::Path>(geometry::BuildPath(scenario_.path));
  auto speed = std::make_shared<const geometry::SpeedProfile>(
      geometry::BuildSpeedProfile(scenario_.speed, *path));
  reference_ = std::make_unique<model::Reference>(
      path, speed, ModelParamsFor(scenario_.vehicle, scenario_.reference));
  reference_->set_projection_window(scenario_.path.projection_window);
  // The start must lie on the road.
  const geometry::Path& p = reference_->path();
  if (!p.closed() && scenario_.initial.s > p.length()) {
    ThrowInputError({"", 0, "initial.s"},
                    "a station on the path, in [0, " + NumberText(p.length()) + "] m",
                    NumberText(scenario_.initial.s));
  }
  const double s0 = p.Wrap(scenario_.initial.s), e0 = scenario_.initial.e;
  if (p.corridor().bounded() &&
      (e0 > p.corridor().width_left(s0) || -e0 > p.corridor().width_right(s0))) {
    ThrowInputError({"", 0, "initial.e"},
                    "an offset inside the road corridor [-" +
                        NumberText(p.corridor().width_right(s0)) + ", " +
                        NumberText(p.corridor().width_left(s0)) + "] m",
                    NumberText(e0));
  }
}

std::vector<ReferenceRow> ScenarioRunner::ReferenceTable(double spacing) const {
  const geometry::Path& path = reference_->path();
  const auto& corridor = path.corridor();
  std::vector<ReferenceRow> rows;
  const auto n = static_cast<long>(std::floor(path.length() / spacing));
  rows.reserve(static_cast<std::size_t>(n + 2));
  for (long i = 0; i <= n + 1; ++i) {
    const double s = std::min(static_cast<double>(i) * spacing, path.length());
    const geometry::PathSample p = path.Sample(s);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double wl = corridor.bounded() ? corridor.width_left(s) : nan;
    const double wr = corridor.bounded() ? corridor.width_right(s) : nan;
    rows.push_back({s, p.x, p.y, p.psi, p.kappa, reference_->speed().Sample(s).v,
                    std::isfinite(wl) ? wl : nan, std::isfinite(wr) ? wr : nan});
    if (s >= path.length()) break;
  }
  return rows;
}

void ScenarioRunner::Check(ControllerKind kind) const {
  if (kind == ControllerKind::kOpenLoop && scenario_.sim.plant == PlantKind::kKinodynamic) {
    ThrowInputError({"", 0, "sim.plant"},
                    "twin_track for an open-loop run (the manoeuvre drives the actuators)",
                    "kinodynamic");
  }
}

RunOutput ScenarioRunner::Run(ControllerKind kind, const ProgressFn& progress) const {
  Check(kind);
  const Scenario& sc = scenario_;
  const bool kinodynamic = sc.sim.plant == PlantKind::kKinodynamic;
  const double ta = sc.sim.allocation_period;
  const int plant_steps = Ratio(ta, sc.sim.dt, "sim.allocation_period", "sim.dt");
  const int mpc_every = Ratio(sc.controller.horizon.sample_time, ta,
                              "controller.horizon.sample_time", "sim.allocation_period");
  const auto steps = static_cast<long>(std::floor(sc.sim.duration / ta + 1e-9));
  const double mu = sc.road.mu;
  const model::Reference& ref = *reference_;
  const geometry::Path& path = ref.path();

  // Construction (allocates; throws InputError on bad options).
  std::unique_ptr<control::Controller> controller;
  control::ControllerOptions copts = sc.controller;
  if (kind == ControllerKind::kFmpc || kind == ControllerKind::kFmpcHeld) {
    copts.fmpc.application = kind == ControllerKind::kFmpc ? control::FlatApplication::kContinuous
                                                           : control::FlatApplication::kHeld;
    controller = std::make_unique<control::FmpcController>(copts, ref, mu);
  } else if (kind == ControllerKind::kLtv) {
    controller = std::make_unique<control::LtvController>(copts, ref, mu);
  }
  vehicle::Plant plant(sc.vehicle, vehicle::PlantOptions{.step = sc.sim.dt});
  KinodynamicPlant kplant(ref);
  control::Allocator allocator(sc.vehicle, sc.allocation, ta);
  const vehicle::Maneuver maneuver(sc.maneuver);

  // Initial state relative to the reference.
  const model::ReferencePoint r0 = ref.At(sc.initial.s);
  const double vx0 = sc.initial.vx < 0 ? r0.v : sc.initial.vx;
  const double x0 = r0.x - sc.initial.e * std::sin(r0.psi_p);
  const double y0 = r0.y + sc.initial.e * std::cos(r0.psi_p);
  const double psi0 = r0.psi_p + sc.initial.heading_error;
  vehicle::PlantState ps = vehicle::RollingState(sc.vehicle, vx0, x0, y0, psi0);
  ps.vy = sc.initial.vy;
  ps.yaw_rate = sc.initial.yaw_rate;
  plant.Reset(ps, mu);
  {
    const double theta = sc.initial.heading_error;
    model::State x;
    x.e() = sc.initial.e;
    x.psi() = theta - r0.psi_pv;
    x.v() = vx0 * std::cos(theta) - sc.initial.vy * std::sin(theta) - r0.v;
    x.vy() = sc.initial.vy;
    x.gamma() = sc.initial.yaw_rate;
    kplant.Reset(sc.initial.s, x);
  }

  RunOutput out;
  out.controller = ChoiceToName(kind, std::span(kControllerKindNames));
  out.label = ControllerLabel(kind);
  // Rows for up to 5 min at 1 ms up front; longer runs grow the log (logging
  // is outside the control loop's no-allocation contract).
  constexpr long kReservedRows = 300001;
  out.rows.reserve(static_cast<std::size_t>(std::min(steps + 1, kReservedRows)));

  std::mt19937_64 rng(static_cast<std::uint64_t>(sc.sim.noise.seed));
  std::normal_distribution<double> normal(0.0, 1.0);
  const NoiseOptions& noise = sc.sim.noise;
  auto measure = [&](double t) {
    control::Measurement m;
    if (kinodynamic) {
      m = kplant.measurement();
    } else {
      const vehicle::PlantState& s = plant.state();
      m.body = {s.x, s.y, s.psi, s.vx, s.vy, s.yaw_rate};
    }
    m.t = t;
    return m;
  };
  auto add_noise = [&](control::Measurement m) {
    if (!noise.enabled()) return m;
    m.body.x += noise.position * normal(rng);
    m.body.y += noise.position * normal(rng);
    m.body.psi += noise.heading * normal(rng);
    m.body.vx += noise.velocity * normal(rng);
    m.body.vy += noise.velocity * normal(rng);
    m.body.yaw_rate += noise.yaw_rate * normal(rng);
    return m;
  };

  if (controller) controller->Reset(add_noise(measure(0.0)));
  allocator.Reset();
  double s_log = ref.LocateGlobal(measure(0.0).body).projection.s;
  control::Measurement delayed;
  bool have_delayed = false;
  std::string termination = "finished";
  bool completed = true;
  double next_progress = 0.0;
  double travelled = 0.0;  // ∫ V dt [m], for sim.laps
  model::Input u = model::Input::Zero();

  const auto wall_start = std::chrono::steady_clock::now();
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * ta;
    const control::Measurement truth = measure(t);
    if (!Finite(truth)) {
      termination = "non_finite";
      completed = false;
      break;
    }
    const control::Measurement meas = add_noise(truth);

    LogRow row;
    if (controller) {
      if (k % mpc_every == 0) {
        controller->Step(sc.sim.computation_delay && have_delayed ? delayed : meas);
        delayed = meas;
        have_delayed = true;
        row.mpc_step = 1;
      }
      u = controller->Force(meas);
    }
    vehicle::ActuatorCommand command;
    if (!kinodynamic) {
      command =
          controller ? allocator.Allocate(u, plant.output(), mu).command : maneuver.Command(t);
    }

    // Log the state at t with the commands decided at t.
    const model::Location loc = ref.Locate(truth.body, s_log);
    s_log = loc.projection.s;
    const auto [vy_limit, yaw_limit] = control::SoftLimits(sc.controller.limits, mu, truth.body.vx);
    row.t = t;
    row.x = truth.body.x;
    row.y = truth.body.y;
    row.psi = truth.body.psi;
    row.vx = truth.body.vx;
    row.vy = truth.body.vy;
    row.yaw_rate = truth.body.yaw_rate;
    row.s = loc.projection.s;
    row.e = loc.projection.e;
    row.heading_error = loc.states.x.psi();
    row.speed_error = loc.states.x.v();
    row.v_tangential = loc.states.x.v() + loc.ref.v;
    row.v_ref = loc.ref.v;
    row.psi_path = loc.ref.psi_p;
    row.psi_ref = loc.ref.psi_p + loc.ref.psi_pv;
    row.vy_limit = vy_limit;
    row.yaw_rate_limit = yaw_limit;
    row.fx_cmd = u(0);
    row.fy_cmd = u(1);
    row.mz_cmd = u(2);
    if (kinodynamic) {
      const Eigen::Vector2d a = kplant.Accelerometer(u);
      row.ax = a(0);
      row.ay = a(1);
      row.fx = u(0);
      row.fy = u(1);
      row.mz = u(2);
    } else {
      const vehicle::PlantOutput& po = plant.output();
      row.ax = po.ax;
      row.ay = po.ay;
      row.fx = po.resultant(0);
      row.fy = po.resultant(1);
      row.mz = po.resultant(2);
      for (std::size_t w = 0; w < 4; ++w) {
        const vehicle::WheelOutput& wo = po.wheels[w];
        row.delta[w] = wo.steer;
        row.torque[w] = wo.torque;
        row.slip_ratio[w] = wo.kappa;
        row.slip_angle[w] = wo.alpha;
        row.fz[w] = wo.fz;
        row.fx_tyre[w] = wo.fx;
        row.fy_tyre[w] = wo.fy;
      }
    }
    if (controller) {
      const control::StepResult& last = controller->last();
      row.solve_time_us = last.qp.solve_time_us;
      row.step_time_us = last.step_time_us;
      row.qp_iterations = last.qp.iterations;
      row.status = qp::ToString(last.qp.status);
      row.fallback = last.fallback ? 1 : 0;
    }
    out.rows.push_back(row);

    if (std::abs(row.e) > sc.sim.max_lateral_error) {
      termination = "diverged";
      completed = false;
      break;
    }
    const auto& corridor = path.corridor();
    if (corridor.bounded() &&
        (row.e > corridor.width_left(row.s) || -row.e > corridor.width_right(row.s))) {
      termination = "left_corridor";
      completed = false;
      break;
    }
    if (!path.closed() && row.s > path.length()) break;  // end of an open path: finished
    if (k > 0)
      travelled += 0.5 * (row.v_tangential + out.rows[out.rows.size() - 2].v_tangential) * ta;
    if (path.closed() && sc.sim.laps > 0 && travelled >= sc.sim.laps * path.length()) break;
    if (k == steps) {
      // Completed (nothing went wrong), but say so if the laps asked for were not driven.
      if (path.closed() && sc.sim.laps > 0) termination = "duration_before_laps";
      break;
    }
    if (progress && t >= next_progress) {
      progress(t, sc.sim.duration);
      next_progress = t + kProgressInterval;
    }

    // Advance the plant over one allocation period.
    bool plant_ok = true;
    for (int j = 0; j < plant_steps; ++j) {
      if (kinodynamic) {
        // Continuous flat feedforward sees the state at every RK4 stage (the
        // exact linearisation); held modes return their held force. With
        // measurement noise the force is held over the allocation period.
        if (controller && !noise.enabled()) {
          kplant.Step([&](const control::Measurement& m) { return controller->Force(m); },
                      sc.sim.dt);
        } else {
          kplant.Step([&](const control::Measurement&) { return u; }, sc.sim.dt);
        }
      } else {
        plant_ok = plant.Step(command, mu) != vehicle::PlantStatus::kNonFinite && plant_ok;
      }
    }
    if (!plant_ok) {
      termination = "non_finite";
      completed = false;
      break;
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (progress) progress(sc.sim.duration, sc.sim.duration);

  out.metrics = ComputeMetrics(out.rows);
  out.metrics.completed = completed;
  out.metrics.termination = termination;
  out.metrics.wall_time_s = wall;
  return out;
}

}  // namespace fmpc::sim
