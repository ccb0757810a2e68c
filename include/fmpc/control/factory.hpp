// Controllers by name: the one table a controller is added to.
//
//   auto c = control::MakeController("fmpc", options, reference, mu, CapabilityOf(vehicle));
//   c->Reset(m0);  every T_s: c->Step(m);  every allocation step: c->Force(m);
//
// Names are the `--controller` names of the CLI and the `controller` field of
// the results (DESIGN.md §12). A new controller is one entry in kControllers
// (src/control/factory.cpp) and its own source files.
#pragma once

#include <memory>
#include <span>
#include <string_view>

#include "fmpc/control/controller.hpp"
#include "fmpc/control/force_limits.hpp"
#include "fmpc/control/options.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/model/types.hpp"
#include "fmpc/vehicle/params.hpp"

namespace fmpc::control {

/// One buildable controller.
struct ControllerEntry {
  const char* name;  ///< "fmpc", "ltv", "fmpc_paper", "fmpc_paper_held", "ltv_paper", "nmpc_rti", …
  const char* label;  ///< human-readable, e.g. "LTV MPC"
  /// Builds it named `name` (throws InputError for invalid options or road_mu ≤ 0).
  std::unique_ptr<Controller> (*make)(const char* name, const ControllerOptions& options,
                                      const model::Reference& reference, double road_mu,
                                      const VehicleCapability& capability);
};

/// Adds a controller built outside the core library to the table (the
/// `nmpc` of fmpc::nmpc: nmpc::RegisterNmpc() calls this, so the core never
/// links IPOPT). Programs that offer it call the hook once at start-up, before
/// any other thread reads the table. A name already in the table is ignored.
/// `entry`'s strings must outlive the program (string literals).
void RegisterController(const ControllerEntry& entry);

/// Every controller, in the order the CLI lists them (built-in, then
/// registered).
[[nodiscard]] std::span<const ControllerEntry> Controllers() noexcept;

/// The entry called `name`, or nullptr.
[[nodiscard]] const ControllerEntry* FindController(std::string_view name) noexcept;

/// Builds the controller called `name` on `reference` for the friction it
/// assumes, road_mu [-] (the estimate), and the vehicle's capability (force
/// limits, resistances; CapabilityOf). Throws InputError naming `key` (the
/// option that gave the name) and the valid names when `name` is unknown, or
/// naming the bad option.
[[nodiscard]] std::unique_ptr<Controller> MakeController(
    std::string_view name, const ControllerOptions& options, const model::Reference& reference,
    double road_mu, const VehicleCapability& capability, const char* key = "controller");

/// The tracking model's parameters for a vehicle: mass, yaw inertia and axle
/// distances from `vehicle`; C_y = cornering_stiffness [N/rad] when > 0, else
/// half the rear axle's tyre-model cornering stiffness at static load.
[[nodiscard]] model::ModelParams ModelParamsFor(const vehicle::VehicleParams& vehicle,
                                                bool sideslip_amendment,
                                                double cornering_stiffness);

}  // namespace fmpc::control
