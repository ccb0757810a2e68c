// Tyre models: one interface, per wheel (docs/vehicle.md §2).
//
// OUR CONVENTION (every function here except MagicFormulaCommonRoad):
//   wheel frame x along the wheel heading, y to its left (ISO 8855).
//   κ  slip ratio, ISO: positive when driving, κ = (R ω − u_w) / max(|u_w|, v_low).
//   α  slip angle, positive α gives positive (leftward) F_y:
//        α = −atan(v_w / max(|u_w|, v_low)),  (u_w, v_w) wheel-centre velocity in
//        the wheel frame; e.g. a wheel steered by δ on a car driving straight has α = δ.
//   μ  road friction coefficient; forces scale with λ_μ = μ / TyreParams::mu_nominal.
// Inputs: F_z [N] (≤ 0: no force), κ [-], α [rad], μ [-]. Outputs: F_x, F_y [N]
// in the wheel frame and the partials ∂F_x/∂κ [N], ∂F_y/∂α [N/rad] (other
// inputs held). Every Evaluate is noexcept, allocation-free and finite for
// finite inputs.
#pragma once

#include "fmpc/vehicle/params.hpp"

namespace fmpc::vehicle {

/// Force of one tyre in the wheel frame and its slip partials.
struct TyreForces {
  double fx = 0.0;          ///< longitudinal force [N]
  double fy = 0.0;          ///< lateral force [N]
  double dfx_dkappa = 0.0;  ///< ∂F_x/∂κ [N]
  double dfy_dalpha = 0.0;  ///< ∂F_y/∂α [N/rad]
};

/// The PAC2002 subset in CommonRoad vehiclemodels' OWN sign convention (their
/// tireModel.py equations, rewritten): s = 1 − R ω / u (positive in braking),
/// slip angle α_cr positive gives negative F_y (α_cr = −α), camber γ [rad].
/// Returns the pure-slip forces (formula_longitudinal / formula_lateral) and
/// the combined-slip forces (formula_*_comb). λ_μ scales the peaks D_x, D_y and
/// the vertical shifts. As in the reference: S_vx enters the sine's argument,
/// and the camber shifts S_hy, S_vy carry sign(γ) (zero at γ = 0).
struct CommonRoadTyreForces {
  double fx0 = 0.0;  ///< pure longitudinal force [N]
  double fy0 = 0.0;  ///< pure lateral force [N]
  double fx = 0.0;   ///< combined longitudinal force [N]
  double fy = 0.0;   ///< combined lateral force [N]
};
[[nodiscard]] CommonRoadTyreForces MagicFormulaCommonRoad(const MagicFormulaParams& p, double s,
                                                          double alpha_cr, double camber, double fz,
                                                          double lambda_mu = 1.0) noexcept;

/// Magic Formula (PAC2002 subset, combined slip), our convention. The mapping
/// from CommonRoad's convention is done here and only here: s = −κ, α_cr = −α,
/// forces unchanged (same wheel axes). Camber is zero. Partials are exact
/// (forward-mode automatic differentiation of the same formula).
class MagicFormulaTyre {
 public:
  MagicFormulaTyre(const MagicFormulaParams& params, double mu_nominal) noexcept
      : p_(params), inv_mu_nominal_(1.0 / mu_nominal) {}
  [[nodiscard]] TyreForces Evaluate(double fz, double kappa, double alpha,
                                    double mu) const noexcept;
  /// Forces only (partials left 0): the cheaper call the plant's integrator uses.
  [[nodiscard]] TyreForces EvaluateForces(double fz, double kappa, double alpha,
                                          double mu) const noexcept;

 private:
  MagicFormulaParams p_;
  double inv_mu_nominal_;
};

/// Combined-slip brush model, parabolic pressure (Pacejka, Tyre and Vehicle
/// Dynamics §3.2; Svendenius). Theoretical slips σ_x = κ/(1+κ), σ_y = tan α/(1+κ);
/// with λ = |(C_x σ_x, C_y σ_y)| and F_max = μ_t F_z (μ_t = brush.mu λ_μ):
///   |F| = λ − λ²/(3 F_max) + λ³/(27 F_max²)  for λ < 3 F_max, else F_max,
///   (F_x, F_y) = |F| (C_x σ_x, C_y σ_y) / λ.
/// So |F| ≤ μ_t F_z always; pure slip reduces to Fiala's formula. C_x, C_y scale
/// with load as C0 (F_z/fz0)^load_exponent. A locked wheel (κ ≤ −1) slides:
/// |F| = F_max along (C_x κ, C_y tan α). Partials are analytic.
class BrushTyre {
 public:
  BrushTyre(const BrushParams& params, double mu_nominal) noexcept
      : p_(params), inv_mu_nominal_(1.0 / mu_nominal) {}
  [[nodiscard]] TyreForces Evaluate(double fz, double kappa, double alpha,
                                    double mu) const noexcept;
  [[nodiscard]] TyreForces EvaluateForces(double fz, double kappa, double alpha,
                                          double mu) const noexcept {
    return Evaluate(fz, kappa, alpha, mu);
  }
  /// Slip stiffnesses at load fz: C_x(F_z) [N], C_y(F_z) [N/rad].
  [[nodiscard]] double LongitudinalStiffness(double fz) const noexcept;
  [[nodiscard]] double CorneringStiffness(double fz) const noexcept;

 private:
  BrushParams p_;
  double inv_mu_nominal_;
};

/// The tyre model TyreParams::model selects (one object per vehicle, shared by
/// its four wheels).
class Tyre {
 public:
  explicit Tyre(const TyreParams& params) noexcept
      : model_(params.model),
        mf_(params.magic_formula, params.mu_nominal),
        brush_(params.brush, params.mu_nominal) {}
  [[nodiscard]] TyreForces Evaluate(double fz, double kappa, double alpha,
                                    double mu) const noexcept {
    return model_ == TyreModel::kBrush ? brush_.Evaluate(fz, kappa, alpha, mu)
                                       : mf_.Evaluate(fz, kappa, alpha, mu);
  }
  [[nodiscard]] TyreForces EvaluateForces(double fz, double kappa, double alpha,
                                          double mu) const noexcept {
    return model_ == TyreModel::kBrush ? brush_.EvaluateForces(fz, kappa, alpha, mu)
                                       : mf_.EvaluateForces(fz, kappa, alpha, mu);
  }
  [[nodiscard]] TyreModel model() const noexcept { return model_; }

 private:
  TyreModel model_;
  MagicFormulaTyre mf_;
  BrushTyre brush_;
};

/// `tyre` with its lateral slip stiffness scaled by `scale` (> 0) and its peak
/// forces unchanged: the pure lateral force curve is compressed along the slip
/// axis, so the cornering stiffness ∂F_y/∂α(0) scales by `scale` and the slip
/// angle of the peak by 1/scale, for every model kind:
///   Magic Formula: p_ky1 × scale (B_y ∝ K_y = p_ky1 F_z, so F_y0(α) becomes
///     F_y0(scale α) at zero camber; the combined-slip weights G_yκ, G_xα keep
///     their α dependence);
///   brush: cy × scale (F_y is a function of C_y tan α, the slide angle
///     tan α_sl = 3 μ F_z / C_y).
/// scale = 1 returns `tyre` unchanged, bit for bit.
[[nodiscard]] TyreParams WithCorneringStiffnessScale(const TyreParams& tyre, double scale) noexcept;

/// One tyre's cornering stiffness ∂F_y/∂α at α = κ = 0, load fz [N], road μ =
/// mu_nominal, from the selected model [N/rad]. (MF: −p_ky1 F_z; brush: C_y(F_z).)
[[nodiscard]] double CorneringStiffness(const TyreParams& tyre, double fz) noexcept;
/// One tyre's longitudinal slip stiffness ∂F_x/∂κ at α = κ = 0 [N].
[[nodiscard]] double LongitudinalStiffness(const TyreParams& tyre, double fz) noexcept;

/// Axle cornering stiffnesses of the single-track model: the sum of the two
/// tyres' CorneringStiffness at their static loads (StaticWheelLoads) [N/rad].
/// For the paper's sideslip amendment (9), C_y = rear / 2.
struct AxleStiffness {
  double front = 0.0;  ///< C_f [N/rad]
  double rear = 0.0;   ///< C_r [N/rad]
};
[[nodiscard]] AxleStiffness AxleCorneringStiffness(const VehicleParams& params) noexcept;

/// Understeer gradient K_us = m (l_r C_r − l_f C_f) / (L C_f C_r) [s²/m] from
/// AxleCorneringStiffness (single-track theory; yaw-rate gain v / (L + K_us v²)).
[[nodiscard]] double UndersteerGradient(const VehicleParams& params) noexcept;

}  // namespace fmpc::vehicle
