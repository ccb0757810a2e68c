#include <cmath>

#include "fmpc/common/error.hpp"
#include "fmpc/control/allocation.hpp"
#include "fmpc/sim/kinodynamic_plant.hpp"
#include "fmpc/sim/plant.hpp"
#include "fmpc/vehicle/maneuver.hpp"
#include "fmpc/vehicle/plant.hpp"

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

// The twin-track plant behind the control allocation (or the manoeuvre). The
// allocation works with the scenario's road.mu (the controller's estimate);
// the tyres see the environment's μ.
class TwinTrack final : public Plant {
 public:
  TwinTrack(const Scenario& sc, const Rates& rates)
      : vehicle_(sc.vehicle),
        mu_(sc.road.mu),
        steps_(rates.plant_steps),
        plant_(sc.vehicle, vehicle::PlantOptions{.step = sc.sim.dt}),
        allocator_(sc.vehicle, sc.allocation, rates.allocation_period),
        maneuver_(sc.maneuver) {}

  void Reset(const InitialOptions& initial, const model::ReferencePoint& r0, double vx0) override {
    const double x0 = r0.x - initial.e * std::sin(r0.psi_p);
    const double y0 = r0.y + initial.e * std::cos(r0.psi_p);
    const double psi0 = r0.psi_p + initial.heading_error;
    vehicle::PlantState ps = vehicle::RollingState(vehicle_, vx0, x0, y0, psi0);
    ps.vy = initial.vy;
    ps.yaw_rate = initial.yaw_rate;
    plant_.Reset(ps, mu_);
    allocator_.Reset();
  }

  control::Measurement Measure(double t) const noexcept override {
    const vehicle::PlantState& s = plant_.state();
    control::Measurement m;
    m.body = {s.x, s.y, s.psi, s.vx, s.vy, s.yaw_rate};
    m.t = t;
    return m;
  }

  void Command(const model::Input& u, bool open_loop, double t) noexcept override {
    command_ = open_loop
                   ? maneuver_.Command(t)
                   : allocator_.Allocate(u, control::FeedbackFrom(plant_.output()), mu_).command;
  }

  void Log(LogRow& row, const model::Input&) const noexcept override {
    const vehicle::PlantOutput& po = plant_.output();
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

  bool Advance(const ForceLaw&, const Environment& env) noexcept override {
    bool ok = true;
    for (int j = 0; j < steps_; ++j) {
      ok = plant_.Step(command_, env.mu) != vehicle::PlantStatus::kNonFinite && ok;
    }
    return ok;
  }

 private:
  vehicle::VehicleParams vehicle_;
  double mu_;
  int steps_;
  vehicle::Plant plant_;
  control::Allocator allocator_;
  vehicle::Maneuver maneuver_;
  vehicle::ActuatorCommand command_;
};

// The tracking model itself, driven by the forces (model-exact).
class ModelExact final : public Plant {
 public:
  ModelExact(const Scenario& sc, const model::Reference& reference, const Rates& rates)
      : dt_(sc.sim.dt), steps_(rates.plant_steps), plant_(reference) {}

  void Reset(const InitialOptions& initial, const model::ReferencePoint& r0, double vx0) override {
    const double theta = initial.heading_error;
    model::State x;
    x.e() = initial.e;
    x.psi() = theta - r0.psi_pv;
    x.v() = vx0 * std::cos(theta) - initial.vy * std::sin(theta) - r0.v;
    x.vy() = initial.vy;
    x.gamma() = initial.yaw_rate;
    plant_.Reset(initial.s, x);
  }

  control::Measurement Measure(double t) const noexcept override {
    control::Measurement m = plant_.measurement();
    m.t = t;
    return m;
  }

  void Command(const model::Input&, bool, double) noexcept override {}

  void Log(LogRow& row, const model::Input& u) const noexcept override {
    const Eigen::Vector2d a = plant_.Accelerometer(u);
    row.ax = a(0);
    row.ay = a(1);
    row.fx = u.fx();
    row.fy = u.fy();
    row.mz = u.mz();
  }

  bool Advance(const ForceLaw& force, const Environment&) noexcept override {
    for (int j = 0; j < steps_; ++j) plant_.Step(force, dt_);
    return true;  // a non-finite state is caught by the next Measure
  }

 private:
  double dt_;
  int steps_;
  KinodynamicPlant plant_;
};

}  // namespace

Rates RatesOf(const Scenario& sc) {
  Rates r;
  r.allocation_period = sc.sim.allocation_period;
  r.plant_steps = Ratio(sc.sim.allocation_period, sc.sim.dt, "sim.allocation_period", "sim.dt");
  r.mpc_every = Ratio(sc.controller.horizon.sample_time, sc.sim.allocation_period,
                      "controller.horizon.sample_time", "sim.allocation_period");
  r.steps = static_cast<long>(std::floor(sc.sim.duration / sc.sim.allocation_period + 1e-9));
  return r;
}

std::unique_ptr<Plant> MakePlant(const Scenario& scenario, const model::Reference& reference,
                                 const Rates& rates) {
  switch (scenario.sim.plant) {
    case PlantKind::kTwinTrack:
      return std::make_unique<TwinTrack>(scenario, rates);
    case PlantKind::kKinodynamic:
      return std::make_unique<ModelExact>(scenario, reference, rates);
  }
  return nullptr;
}

}  // namespace fmpc::sim
