#include "fmpc/sim/kinodynamic_plant.hpp"

#include <cmath>

#include "fmpc/model/tracking_model.hpp"

namespace fmpc::sim {

void KinodynamicPlant::Reset(double s, const model::State& x) noexcept {
  y_(0) = s;
  y_.tail<5>() = x;
  time_ = 0.0;
}

control::Measurement KinodynamicPlant::MeasurementOf(const Vec6& y, double t) const noexcept {
  const model::ReferencePoint ref = reference_.At(y(0));
  const model::State x = y.tail<5>();
  control::Measurement m;
  m.t = t;
  m.body.x = ref.x - x(model::kE) * std::sin(ref.psi_p);
  m.body.y = ref.y + x(model::kE) * std::cos(ref.psi_p);
  m.body.psi = ref.psi_p + ref.psi_pv + x(model::kPsi);
  m.body.vx = model::ConsistentVx(x, ref);
  m.body.vy = x(model::kVy);
  m.body.yaw_rate = x(model::kGamma);
  return m;
}

void KinodynamicPlant::Derivative(const Vec6& y, const model::Input& u, Vec6& dy) const noexcept {
  const model::ReferencePoint ref = reference_.At(y(0));
  const model::State x = y.tail<5>();
  dy(0) = model::StationRate(x, ref);
  dy.tail<5>() = model::Derivative(x, u, ref, reference_.params());
}

Eigen::Vector2d KinodynamicPlant::Accelerometer(const model::Input& u) const noexcept {
  const double m = reference_.params().mass;
  return {u(model::kFx) / m, u(model::kFy) / m};
}

}  // namespace fmpc::sim
