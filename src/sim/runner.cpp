#include "fmpc/sim/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "fmpc/common/error.hpp"
#include "fmpc/control/factory.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/sim/logger.hpp"
#include "fmpc/sim/sensor.hpp"
#include "fmpc/sim/termination.hpp"

namespace fmpc::sim {

namespace {

// The problem the reference gap's NMPC solves and the plans are costed in:
// the scenario's controller options with a free force per sample (H_c = H_p)
// and every applied input weighted (input_cost: prediction), so that every
// plan -- the LTV MPC's blocked moves and the FMPC's flat moves, whose forces
// vary within a block -- lies in the NMPC's feasible set (docs/theory.md §11.3),
// without the offset-free estimator and with the soft limits not backed off.
control::ControllerOptions GapOptions(control::ControllerOptions o) {
  o.horizon.control_steps = o.horizon.prediction_steps;
  o.horizon.input_cost = control::InputCostHorizon::kPrediction;
  // Its own estimator would difference the measurements against moves it
  // never applied; the plans' d̂ is not shared (theory §11.3).
  o.offset_free = false;
  // The common cost's slacks are on the full limits (theory §11.1).
  o.limits.margin = 0.0;
  return o;
}

// controller.reference_gap: at every sample, the controller's plan under the
// common cost on the full model (control::PlanCost) relative to the NMPC's
// optimum from the same measurement, both in GapOptions. The NMPC comes from
// the controller table (fmpc::nmpc registers it), so sim does not depend on
// IPOPT. Off: no NMPC is built and value() stays 0.
class ReferenceGap {
 public:
  ReferenceGap(const Scenario& sc, std::string_view name, const model::Reference& ref)
      : options_(GapOptions(sc.controller)), reference_(&ref), mu_(EstimatedMu(sc)) {
    if (!sc.controller.reference_gap || name == kOpenLoop || name == "nmpc") return;
    if (control::FindController("nmpc") == nullptr) {
      ThrowInputError({"", 0, "controller.reference_gap"},
                      "false in a program without the nmpc controller (fmpc::nmpc)", "true");
    }
    nmpc_ = control::MakeController("nmpc", options_, ref, mu_, CapabilityFor(sc),
                                    "controller.reference_gap");
  }

  void Reset(const control::Measurement& m) {
    if (nmpc_) nmpc_->Reset(m);
  }

  // After the controller's Step at m. Keeps the last value when either side
  // has no answer (no plan yet, or the NMPC fell back).
  void Sample(const control::Controller& controller, const control::Measurement& m) {
    if (!nmpc_) return;
    const control::StepResult& best = nmpc_->Step(m);
    const control::StepResult& mine = controller.last();
    if (best.fallback || !controller.PlannedForces(forces_)) return;
    const double plan = control::PlanCost(options_, *reference_, mu_, mine.location.states.x,
                                          mine.location.ref, mine.vx, forces_);
    // Below this the optimum is round-off of a problem with nothing to do
    // (on the reference): the ratio means nothing, the gap is 0.
    constexpr double kNegligibleOptimum = 1e-6;
    const double gap =
        best.qp.objective < kNegligibleOptimum ? 0.0 : plan / best.qp.objective - 1.0;
    if (std::isfinite(gap)) value_ = gap;
  }

  [[nodiscard]] double value() const { return value_; }

 private:
  control::ControllerOptions options_;
  const model::Reference* reference_;
  double mu_;
  std::unique_ptr<control::Controller> nmpc_;
  Eigen::Matrix3Xd forces_;
  double value_ = 0.0;
};

bool Finite(const control::Measurement& m) {
  const auto& b = m.body;
  return std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.psi) && std::isfinite(b.vx) &&
         std::isfinite(b.vy) && std::isfinite(b.yaw_rate);
}

// How far before an open path's first station the start may project [m]
// (rounding of a start at s = 0).
constexpr double kStartTolerance = 1e-9;

constexpr double kProgressInterval = 0.1;  // s of simulated time between progress calls

// Rows for up to 300 000 logged rows up front (5 min at 1 ms); longer runs grow
// the log (logging is outside the control loop's no-allocation contract).
constexpr long kReservedRows = 300001;

// Allocation periods per logged row (sim.log_period, checked by Validate).
long LogEvery(const SimOptions& sim) {
  return std::max(1L, std::lround(sim.log_period / sim.allocation_period));
}

// Puts the plant at the scenario's start (the CG at initial.e from the
// reference point at initial.s; vx < 0 means the reference speed there).
void ResetToStart(Plant& plant, const Scenario& sc, const model::Reference& ref) {
  const model::ReferencePoint r0 = ref.At(sc.initial.s);
  plant.Reset(sc.initial, r0, sc.initial.vx < 0 ? r0.v : sc.initial.vx);
}

}  // namespace

control::VehicleCapability CapabilityFor(const Scenario& sc) {
  control::VehicleCapability c = control::CapabilityOf(sc.vehicle);
  if (sc.sim.plant == PlantKind::kKinodynamic) {  // the tracking model has no resistances
    c.drag = 0.0;
    c.rolling_force = 0.0;
  }
  return c;
}

void SimOptions::Validate() const {
  if (allocation_period < dt * (1 - 1e-9)) {
    ThrowInputError({"", 0, "allocation_period"}, "at least dt (" + NumberText(dt) + " s)",
                    NumberText(allocation_period));
  }
  const double ratio = log_period / allocation_period;
  if (ratio < 1 - 1e-9 || std::abs(ratio - std::round(ratio)) > 1e-6 * std::round(ratio)) {
    ThrowInputError(
        {"", 0, "log_period"},
        "a whole multiple of sim.allocation_period (" + NumberText(allocation_period) + " s)",
        NumberText(log_period));
  }
}

void Scenario::Validate() const {
  (void)RatesOf(*this);
  (void)PlantVehicle(*this);
}

std::vector<std::string_view> RunNames() {
  std::vector<std::string_view> names;
  for (const control::ControllerEntry& e : control::Controllers()) names.emplace_back(e.name);
  names.push_back(kOpenLoop);
  return names;
}

const char* RunLabel(std::string_view name) noexcept {
  if (name == kOpenLoop) return "open loop";
  const control::ControllerEntry* entry = control::FindController(name);
  return entry != nullptr ? entry->label : "?";
}

ScenarioRunner::ScenarioRunner(const Scenario& scenario) : scenario_(scenario) {
  CheckOptions(scenario_);  // ranges of every section and the cross-section checks
  rates_ = RatesOf(scenario_);
  std::shared_ptr<const geometry::Path> path;
  try {  // keys under path. (a path file's own messages name that file)
    path = std::make_shared<const geometry::Path>(geometry::BuildPath(scenario_.path));
  } catch (const InputError& e) {
    const std::string& file = scenario_.path.file;
    if (!file.empty() && std::string_view(e.what()).starts_with(file + ":")) throw;
    throw InputError(std::string("path.") + e.what());
  }
  std::shared_ptr<const geometry::SpeedProfile> speed;
  try {  // the checks that need the path (a closed path's stations): keys under speed.
    speed = std::make_shared<const geometry::SpeedProfile>(
        geometry::BuildSpeedProfile(scenario_.speed, *path));
  } catch (const InputError& e) {
    throw InputError(std::string("speed.") + e.what());
  }
  reference_ = std::make_unique<model::Reference>(
      path, speed,
      control::ModelParamsFor(scenario_.vehicle, scenario_.reference.sideslip_amendment,
                              scenario_.reference.cornering_stiffness));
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
  // The start as the run locates it (a global projection of the plant's
  // initial pose) must fall on an open path's stations: a start projected past
  // the end would end the run before its first step.
  if (!p.closed()) {
    const std::unique_ptr<Plant> plant = MakePlant(scenario_, *reference_, rates_);
    ResetToStart(*plant, scenario_, *reference_);
    const double s_start = reference_->LocateGlobal(plant->Measure(0.0).body).projection.s;
    if (!(s_start >= -kStartTolerance && s_start <= p.length())) {
      ThrowInputError({"", 0, "initial.s, initial.e"},
                      "a start that projects onto the path, at a station in [0, " +
                          NumberText(p.length()) + "] m",
                      "(s, e) = (" + NumberText(scenario_.initial.s) + ", " + NumberText(e0) +
                          ") m projecting to station " + NumberText(s_start) + " m");
    }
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

void ScenarioRunner::Check(std::string_view name, const char* key) const {
  if (name == kOpenLoop) {
    if (scenario_.sim.plant == PlantKind::kKinodynamic) {
      ThrowInputError({"", 0, "sim.plant"},
                      "twin_track for an open-loop run (the manoeuvre drives the actuators)",
                      "kinodynamic");
    }
    return;
  }
  if (control::FindController(name) == nullptr) {
    std::string names;
    for (const std::string_view n : RunNames())
      names += (names.empty() ? "" : ", ") + std::string(n);
    ThrowInputError({"", 0, key}, "one of " + names, Quoted(name));
  }
}

RunOutput ScenarioRunner::Run(std::string_view name, const ProgressFn& progress,
                              const std::atomic<bool>* stop) const {
  Check(name);
  const Scenario& sc = scenario_;
  const model::Reference& ref = *reference_;
  // Construction (allocates; throws InputError on bad options).
  const std::unique_ptr<control::Controller> controller =
      name == kOpenLoop
          ? nullptr
          : control::MakeController(name, sc.controller, ref, EstimatedMu(sc), CapabilityFor(sc));
  const std::unique_ptr<Plant> plant = MakePlant(sc, ref, rates_);
  Sensor sensor(sc.sim);
  const Disturbances disturbances(sc);
  EndCheck end(sc.sim, ref.path(), rates_.allocation_period, rates_.steps);
  RunOutput out{std::string(name), RunLabel(name), {}, {}};
  // Metrics see every step; the log keeps every log_every-th row and the last.
  const long log_every = LogEvery(sc.sim);
  out.rows.reserve(static_cast<std::size_t>(std::min(rates_.steps / log_every + 2, kReservedRows)));
  const control::CommonCostWeights cost = control::CommonWeights(sc.controller);
  ReferenceGap gap(sc, name, ref);
  MetricsAccumulator metrics(static_cast<std::size_t>(rates_.steps / rates_.mpc_every + 2));

  ResetToStart(*plant, sc, ref);
  if (controller) {
    const control::Measurement m0 = sensor.Noisy(plant->Measure(0.0));
    controller->Reset(m0);
    gap.Reset(m0);
  }
  double s_log = ref.LocateGlobal(plant->Measure(0.0).body).projection.s;
  model::Input u = model::Input::Zero();
  std::optional<Termination> ended;
  double next_progress = 0.0;

  const auto wall_start = std::chrono::steady_clock::now();
  for (long k = 0; !ended; ++k) {
    const double t = static_cast<double>(k) * rates_.allocation_period;
    const control::Measurement truth = plant->Measure(t);
    if (!Finite(truth)) {
      ended = Termination::kNonFinite;
      break;
    }
    const control::Measurement meas = sensor.Noisy(truth);
    LogRow row;
    if (controller) {
      if (k % rates_.mpc_every == 0) {
        const control::Measurement m = sensor.ForStep(meas);
        controller->Step(m);
        gap.Sample(*controller, m);
        row.mpc_step = 1;
      }
      u = controller->Force(meas);
    }
    plant->Command(u, !controller, t);

    // Log the state at t with the commands decided at t.
    const model::Location loc = ref.Locate(truth.body, s_log);
    s_log = loc.projection.s;
    const Environment env = disturbances.At(t, s_log, loc.ref.psi_p);
    FillRow(row, {t, &truth, &loc,
                  control::SoftLimits(sc.controller.limits, EstimatedMu(sc), truth.body.vx), u,
                  controller.get(), &env, cost});
    plant->Log(row, u);
    row.cost_gap = gap.value();

    metrics.Add(row);
    ended = end.After(row, k);
    if (!ended && stop != nullptr && stop->load(std::memory_order_relaxed)) {
      ended = Termination::kInterrupted;
    }
    if (ended || k % log_every == 0) out.rows.push_back(row);
    if (ended) break;
    if (progress && t >= next_progress) {
      progress(t, sc.sim.duration);
      next_progress = t + kProgressInterval;
    }
    // Continuous flat feedforward sees the state at every RK4 stage of the
    // model-exact plant; with measurement noise the force is held.
    if (!plant->Advance({controller.get(), u, controller && !sensor.noisy()}, env)) {
      ended = Termination::kNonFinite;
      if (k % log_every != 0) out.rows.push_back(row);  // the last row is always logged
    }
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  if (progress) progress(sc.sim.duration, sc.sim.duration);

  out.metrics = metrics.Finish();
  out.metrics.completed = Completed(*ended);
  out.metrics.termination = *ended;
  out.metrics.wall_time_s = wall;
  return out;
}

}  // namespace fmpc::sim
