#include "fmpc/control/factory.hpp"

#include <array>
#include <string>

#include "fmpc/common/demand.hpp"

#include "fmpc/common/error.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace fmpc::control {

namespace {

// The paper-faithful controllers run with every feature of the full ones off.
template <FlatApplication kApplication, bool kPaper>
std::unique_ptr<Controller> MakeFmpc(const char* name, const ControllerOptions& options,
                                     const model::Reference& reference, double road_mu,
                                     const VehicleCapability& capability) {
  ControllerOptions o = kPaper ? PaperOptions(options) : options;
  o.fmpc.application = kApplication;
  return std::make_unique<FmpcController>(o, reference, road_mu, capability, name);
}

template <bool kPaper>
std::unique_ptr<Controller> MakeLtv(const char* name, const ControllerOptions& options,
                                    const model::Reference& reference, double road_mu,
                                    const VehicleCapability& capability) {
  return std::make_unique<LtvController>(kPaper ? PaperOptions(options) : options, reference,
                                         road_mu, capability, name);
}

// The real-time iteration: the full LTV MPC's options, linearised along the
// nonlinear roll-out (LtvLinearisation::kRealTimeIteration).
std::unique_ptr<Controller> MakeNmpcRti(const char* name, const ControllerOptions& options,
                                        const model::Reference& reference, double road_mu,
                                        const VehicleCapability& capability) {
  ControllerOptions o = options;
  o.ltv.linearisation = LtvLinearisation::kRealTimeIteration;
  return std::make_unique<LtvController>(o, reference, road_mu, capability, name);
}

constexpr ControllerEntry kControllers[] = {
    {"fmpc", "FMPC", &MakeFmpc<FlatApplication::kContinuous, false>},
    {"ltv", "LTV MPC", &MakeLtv<false>},
    {"fmpc_paper", "FMPC (paper)", &MakeFmpc<FlatApplication::kContinuous, true>},
    {"fmpc_paper_held", "FMPC (paper, forces held for T_s)",
     &MakeFmpc<FlatApplication::kHeld, true>},
    {"ltv_paper", "LTV MPC (paper)", &MakeLtv<true>},
    {"nmpc_rti", "NMPC (real-time iteration)", &MakeNmpcRti},
};

// The built-in controllers, then the registered ones, in fixed storage (no
// heap: the loop's allocation tests count from the first MakeController).
constexpr std::size_t kMaxControllers = 16;
struct ControllerTable {
  std::array<ControllerEntry, kMaxControllers> entries{};
  std::size_t size = 0;
};
ControllerTable& Table() {
  static ControllerTable table = [] {
    ControllerTable t;
    for (const ControllerEntry& e : kControllers) t.entries[t.size++] = e;
    return t;
  }();
  return table;
}

}  // namespace

void RegisterController(const ControllerEntry& entry) {
  if (FindController(entry.name) != nullptr) return;
  ControllerTable& t = Table();
  FMPC_DEMAND(t.size < kMaxControllers);
  t.entries[t.size++] = entry;
}

std::span<const ControllerEntry> Controllers() noexcept {
  return {Table().entries.data(), Table().size};
}

const ControllerEntry* FindController(std::string_view name) noexcept {
  for (const ControllerEntry& e : Controllers()) {
    if (name == e.name) return &e;
  }
  return nullptr;
}

std::unique_ptr<Controller> MakeController(std::string_view name, const ControllerOptions& options,
                                           const model::Reference& reference, double road_mu,
                                           const VehicleCapability& capability, const char* key) {
  const ControllerEntry* entry = FindController(name);
  if (entry == nullptr) {
    std::string names;
    for (const ControllerEntry& e : Controllers())
      names += (names.empty() ? "" : ", ") + std::string(e.name);
    ThrowInputError({"", 0, key}, "one of " + names, Quoted(name));
  }
  return entry->make(entry->name, options, reference, road_mu, capability);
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
