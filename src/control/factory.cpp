#include "fmpc/control/factory.hpp"

#include <string>

#include "fmpc/common/error.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace fmpc::control {

namespace {

template <FlatApplication kApplication>
std::unique_ptr<Controller> MakeFmpc(const ControllerOptions& options,
                                     const model::Reference& reference, double road_mu) {
  ControllerOptions o = options;
  o.fmpc.application = kApplication;
  return std::make_unique<FmpcController>(o, reference, road_mu);
}

std::unique_ptr<Controller> MakeLtv(const ControllerOptions& options,
                                    const model::Reference& reference, double road_mu) {
  return std::make_unique<LtvController>(options, reference, road_mu);
}

constexpr ControllerEntry kControllers[] = {
    {"fmpc", "FMPC (continuous flat feedforward)", &MakeFmpc<FlatApplication::kContinuous>},
    {"fmpc_held", "FMPC (forces held for T_s)", &MakeFmpc<FlatApplication::kHeld>},
    {"ltv", "LTV MPC", &MakeLtv},
};

}  // namespace

std::span<const ControllerEntry> Controllers() noexcept { return kControllers; }

const ControllerEntry* FindController(std::string_view name) noexcept {
  for (const ControllerEntry& e : kControllers) {
    if (name == e.name) return &e;
  }
  return nullptr;
}

std::unique_ptr<Controller> MakeController(std::string_view name, const ControllerOptions& options,
                                           const model::Reference& reference, double road_mu,
                                           const char* key) {
  const ControllerEntry* entry = FindController(name);
  if (entry == nullptr) {
    std::string names;
    for (const ControllerEntry& e : kControllers)
      names += (names.empty() ? "" : ", ") + std::string(e.name);
    ThrowInputError({"", 0, key}, "one of " + names, Quoted(name));
  }
  return entry->make(options, reference, road_mu);
}

model::ModelParams ModelParamsFor(const vehicle::VehicleParams& vehicle, bool sideslip_amendment,
                                  double cornering_stiffness) {
  model::ModelParams p;
  p.mass = vehicle.mass;
  p.yaw_inertia = vehicle.yaw_inertia;
  p.lf = vehicle.lf;
  p.lr = vehicle.lr;
  p.cornering_stiffness = cornering_stiffness > 0
                              ? cornering_stiffness
                              : 0.5 * vehicle::AxleCorneringStiffness(vehicle).rear;
  p.sideslip_amendment = sideslip_amendment;
  return p;
}

}  // namespace fmpc::control
