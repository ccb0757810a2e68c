#include "fmpc/control/controller.hpp"

namespace fmpc::control {

model::Input Controller::Force(const Measurement&) noexcept { return result_.force; }

}  // namespace fmpc::control
