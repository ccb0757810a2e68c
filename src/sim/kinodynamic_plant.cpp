#include "fmpc/sim/kinodynamic_plant.hpp"

#include <cmath>

#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"

namespace fmpc::sim {

KinodynamicPlant::KinodynamicPlant(const model::Reference& reference, double mass,
                                   double yaw_inertia) noexcept
    : reference_(reference), params_(reference.params()) {
  params_.mass = mass;
  params_.yaw_inertia = yaw_inertia;
}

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
  // The environment's wrench on the body, gravity rotated by the heading
  // relative to the path tangent θ = ψ̃ + ψ_pv.
  const double m = params_.mass;
  const vehicle::BodyGravity g = gravity_.InBody(x.psi() + ref.psi_pv);
  model::Input total;
  total.fx() = u.fx() + m * g.ax;
  total.fy() = u.fy() + env_.side_force + m * g.ay;
  total.mz() = u.mz() + env_.yaw_moment;
  dy(0) = model::StationRate(x, ref);
  dy.tail<5>() = model::Derivative(x, total, ref, params_);
}

Eigen::Vector2d KinodynamicPlant::Accelerometer(const model::Input& u) const noexcept {
  const double m = params_.mass;
  return {u.fx() / m, (u.fy() + env_.side_force) / m};
}

}  // namespace fmpc::sim
