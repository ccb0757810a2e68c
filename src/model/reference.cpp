#include "fmpc/model/reference.hpp"

#include "fmpc/common/demand.hpp"
#include "fmpc/common/options.hpp"

namespace fmpc::model {

Reference::Reference(std::shared_ptr<const geometry::Path> path,
                     std::shared_ptr<const geometry::SpeedProfile> speed, const ModelParams& params)
    : path_(std::move(path)), speed_(std::move(speed)), params_(params) {
  FMPC_DEMAND(path_ != nullptr && speed_ != nullptr);
  CheckOptions(params_);
}

ReferencePoint Reference::At(double s) const noexcept {
  const geometry::PathSample p = path_->Sample(s);
  const geometry::SpeedSample v = speed_->Sample(s);
  ReferencePoint r;
  r.s = s;
  r.x = p.x;
  r.y = p.y;
  r.psi_p = p.psi;
  r.kappa = p.kappa;
  r.dkappa = p.dkappa;
  r.ddkappa = p.ddkappa;
  r.v = v.v;
  r.dv = v.dv;
  r.ddv = v.ddv;
  return WithSideslip(r, params_);
}

Location Reference::FromProjection(const BodyMeasurement& m,
                                   const geometry::Projection& p) const noexcept {
  Location loc;
  loc.projection = p;
  loc.ref = At(p.s);
  loc.states = FromMeasurement(m, PathProjection{p.s, p.e, p.at.psi}, loc.ref);
  return loc;
}

Location Reference::Locate(const BodyMeasurement& m, double s_guess, double window) const noexcept {
  return FromProjection(m, path_->Project(m.x, m.y, s_guess, window > 0 ? window : window_));
}

Location Reference::LocateGlobal(const BodyMeasurement& m) const noexcept {
  return FromProjection(m, path_->ProjectGlobal(m.x, m.y));
}

}  // namespace fmpc::model
