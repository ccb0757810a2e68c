// Sideslip amendment of the desired yaw, paper eq. (9) (docs/theory.md §4.2):
//
//   ψ_pv(s)   = −l_r κ + k v_r² κ,        k = m l_f / (2 C_y (l_f + l_r))
//   ψ_pv'(s)  = −l_r κ' + k (w' κ + w κ')
//   ψ_pv''(s) = −l_r κ'' + k (w'' κ + 2 w' κ' + w κ'')
//
// with w = v_r², w' = 2 v_r v_r', w'' = 2 (v_r'² + v_r v_r''). ψ_pv is minus the
// steady-state sideslip angle of a single-track car on a circle of curvature κ
// at speed v_r (linear tyres, rear axle stiffness 2 C_y).
#pragma once

#include "fmpc/model/types.hpp"

namespace fmpc::model {

/// Returns `ref` with psi_pv, dpsi_pv, ddpsi_pv computed from its kappa,
/// dkappa, ddkappa, v, dv, ddv and `params` (all three zero when
/// params.sideslip_amendment is false). Other fields are copied unchanged.
/// Precondition: CheckOptions(params) passed.
[[nodiscard]] ReferencePoint WithSideslip(ReferencePoint ref, const ModelParams& params) noexcept;

}  // namespace fmpc::model
