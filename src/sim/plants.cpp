#include <cmath>

#include "fmpc/common/error.hpp"
#include "fmpc/control/allocation.hpp"
#include "fmpc/sim/kinodynamic_plant.hpp"
#include "fmpc/sim/plant.hpp"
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

// The twin-track plant (of PlantVehicle) behind the control allocation (or
// the manoeuvre). The allocation works with the nominal vehicle and the
// estimated μ; the tyres see the environment's μ.
class TwinTrack final : public Plant {
 public:
  TwinTrack(const Scenario& sc, const Rates& rates)
      : vehicle_(PlantVehicle(sc)),
        mu_(EstimatedMu(sc)),
        disturbances_(sc),
        steps_(rates.plant_steps),
        plant_(vehicle_, vehicle::PlantOptions{.step = sc.sim.dt}),
        allocator_(sc.vehicle, sc.allocation, rates.allocation_period),
        maneuver_(sc.maneuver) {}

  void Reset(const InitialOptions& initial, const model::ReferencePoint& r0, double vx0) override {
    const double x0 = r0.x - initial.e * std::sin(r0.psi_p);
    const double y0 = r0.y + initial.e * std::cos(r0.psi_p);
    const double psi0 = r0.psi_p + initial.heading_error;
    vehicle::PlantState ps = vehicle::RollingState(vehicle_, vx0, x0, y0, psi0);
    ps.vy = initial.vy;
    ps.yaw_rate = initial.yaw_rate;
    plant_.Reset(ps, disturbances_.At(0.0, initial.s, r0.psi_p));  // the start's surroundings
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
      ok = plant_.Step(command_, env) != vehicle::PlantStatus::kNonFinite && ok;
    }
    return ok;
  }

 private:
  vehicle::VehicleParams vehicle_;  // the plant's (PlantVehicle)
  double mu_;                       // the allocation's estimate
  Disturbances disturbances_;       // for the environment at the start
  int steps_;
  vehicle::Plant plant_;
  control::Allocator allocator_;
  vehicle::Maneuver maneuver_;
  vehicle::ActuatorCommand command_;
};

// The tracking model itself, driven by the forces (model-exact).
class ModelExact final : public Plant {
 public:
  ModelExact(const Scenario& sc, const model::Reference& reference, const Rates& rates,
             const vehicle::VehicleParams& vehicle)
      : dt_(sc.sim.dt),
        steps_(rates.plant_steps),
        plant_(reference, vehicle.mass, vehicle.yaw_inertia) {}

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

  bool Advance(const ForceLaw& force, const Environment& env) noexcept override {
    plant_.set_environment(env);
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

vehicle::VehicleParams PlantVehicle(const Scenario& sc) {
  const PlantOptions& p = sc.plant;
  vehicle::VehicleParams v = sc.vehicle;
  if (!(v.lf + p.cg_shift > 0.0 && v.lr - p.cg_shift > 0.0)) {
    ThrowInputError({"", 0, "plant.cg_shift"},
                    "a shift that keeps the CG between the axles, in (" + NumberText(-v.lf) + ", " +
                        NumberText(v.lr) + ") m",
                    NumberText(p.cg_shift));
  }
  v.mass *= p.mass_scale;
  v.yaw_inertia *= p.yaw_inertia_scale;
  v.lf += p.cg_shift;
  v.lr -= p.cg_shift;
  v.tyre = vehicle::WithCorneringStiffnessScale(v.tyre, p.cornering_stiffness_scale);
  const bool differs = p.mass_scale != 1.0 || p.yaw_inertia_scale != 1.0 ||
                       p.cornering_stiffness_scale != 1.0 || p.cg_shift != 0.0;
  // Heavier or stiffer: the low-speed slip floors grow with the fast modes so
  // that RK4 at sim.dt stays stable (they act only below those speeds).
  return differs ? vehicle::WithStableSlipFloors(v, sc.sim.dt) : v;
}

std::unique_ptr<Plant> MakePlant(const Scenario& scenario, const model::Reference& reference,
                                 const Rates& rates) {
  switch (scenario.sim.plant) {
    case PlantKind::kTwinTrack:
      return std::make_unique<TwinTrack>(scenario, rates);
    case PlantKind::kKinodynamic:
      return std::make_unique<ModelExact>(scenario, reference, rates, PlantVehicle(scenario));
  }
  return nullptr;
}

}  // namespace fmpc::sim
