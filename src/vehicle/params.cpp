#include "fmpc/vehicle/params.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "fmpc/common/error.hpp"

namespace fmpc::vehicle {

namespace {

// The combined-slip factors G = cos(C atan(B x − E (B x − atan(B x)))) at the
// shift x = S_h divide the force; require |C atan(.)| < π/2 − margin at the
// largest slope B = |r_b1| so that G(S_h) stays clearly positive.
void CheckCombinedShift(double b, double c, double e, double shift, const char* key) {
  const double bx = std::abs(b) * shift;
  const double angle = std::abs(c * std::atan(bx - e * (bx - std::atan(bx))));
  if (!(angle < 0.45 * std::numbers::pi)) {
    ThrowInputError({"", 0, key}, "a shift with cos(C atan(B shift ...)) > 0.15",
                    NumberText(shift));
  }
}

}  // namespace

void MagicFormulaParams::Validate() const {
  CheckCombinedShift(r_bx1, r_cx1, r_ex1, r_hx1, "r_hx1");
  CheckCombinedShift(r_by1, r_cy1, r_ey1, r_hy1, "r_hy1");
}

void VehicleParams::Validate() const {
  if (!(lf + lr > 0.1)) {
    ThrowInputError({"", 0, "lr"}, "a wheelbase lf + lr > 0.1 m", NumberText(lf + lr));
  }
  if (!(cg_height < 0.5 * std::min(track_front, track_rear) + lf + lr)) {
    ThrowInputError({"", 0, "cg_height"}, "a CG height below the track and wheelbase",
                    NumberText(cg_height));
  }
}

std::array<double, kNumWheels> StaticWheelLoads(const VehicleParams& p) noexcept {
  const double weight = p.mass * kGravity;
  const double front = 0.5 * weight * p.lr / p.wheelbase();
  const double rear = 0.5 * weight * p.lf / p.wheelbase();
  return {front, front, rear, rear};
}

}  // namespace fmpc::vehicle
