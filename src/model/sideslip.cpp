#include "fmpc/model/sideslip.hpp"

namespace fmpc::model {

ReferencePoint WithSideslip(ReferencePoint ref, const ModelParams& params) noexcept {
  if (!params.sideslip_amendment) {
    ref.psi_pv = 0.0;
    ref.dpsi_pv = 0.0;
    ref.ddpsi_pv = 0.0;
    return ref;
  }
  // ψ_pv = −l_r κ + k w κ with w = v_r² (paper (9)); derivatives by the chain rule.
  const double k =
      params.mass * params.lf / (2.0 * params.cornering_stiffness * (params.lf + params.lr));
  const double w = ref.v * ref.v;
  const double dw = 2.0 * ref.v * ref.dv;
  const double ddw = 2.0 * (ref.dv * ref.dv + ref.v * ref.ddv);
  ref.psi_pv = -params.lr * ref.kappa + k * w * ref.kappa;
  ref.dpsi_pv = -params.lr * ref.dkappa + k * (dw * ref.kappa + w * ref.dkappa);
  ref.ddpsi_pv =
      -params.lr * ref.ddkappa + k * (ddw * ref.kappa + 2.0 * dw * ref.dkappa + w * ref.ddkappa);
  return ref;
}

}  // namespace fmpc::model
