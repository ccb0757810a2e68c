#include <cmath>

#include "fmpc/common/error.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::model {
namespace {
void RequirePositive(const char* key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    ThrowInputError({"", 0, key}, "a finite number > 0", NumberText(value));
  }
}
}  // namespace

void ModelParams::Validate() const {
  RequirePositive("mass", mass);
  RequirePositive("yaw_inertia", yaw_inertia);
  RequirePositive("lf", lf);
  RequirePositive("lr", lr);
  RequirePositive("cornering_stiffness", cornering_stiffness);
}

}  // namespace fmpc::model
