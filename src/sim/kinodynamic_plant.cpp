#include "fmpc/sim/kinodynamic_plant.hpp"

#include <cmath>

#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"

namespace fmpc::sim {

void KinodynamicPlant::Reset(double s, const model::State& x) noexcept {
  y_(0) = s;
  y_.tail<5>() = x;
  time_ = 0.0;
}

control::Measurement KinodynamicPlant::MeasurementOf(const Vec6& y, double t) const noexcept {
  return {t, model::MeasurementFromState(y.tail<5>(), reference_.At(y(0)))};
}

void KinodynamicPlant::Derivative(const Vec6& y, const model::Input& u, Vec6& dy) const noexcept {
  const model::ReferencePoint ref = reference_.At(y(0));
  const model::State x = y.tail<5>();
  dy(0) = model::StationRate(x, ref);
  dy.tail<5>() = model::Derivative(x, u, ref, reference_.params());
}

Eigen::Vector2d KinodynamicPlant::Accelerometer(const model::Input& u) const noexcept {
  const double m = reference_.params().mass;
  return {u.fx() / m, u.fy() / m};
}

}  // namespace fmpc::sim
