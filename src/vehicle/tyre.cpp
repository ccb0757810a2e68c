#include "fmpc/vehicle/tyre.hpp"

#include <algorithm>
#include <cmath>

#include "dual.hpp"

namespace fmpc::vehicle {
namespace {

using internal::Dual;

// Magic-formula shape angle: atan(B x − E (B x − atan(B x))).
template <class B, class X>
auto ShapeAngle(B b, double e, X x) noexcept {
  using internal::atan;
  using std::atan;
  const auto bx = b * x;
  return atan(bx - e * (bx - atan(bx)));
}

// cos(atan(x)) = 1 / sqrt(1 + x²).
template <class T>
T CosAtan(T x) noexcept {
  using internal::sqrt;
  using std::sqrt;
  return 1.0 / sqrt(1.0 + x * x);
}

// CommonRoad's PAC2002 subset (tireModel.py, all λ = 1 except λ_μ, no turn
// slip), in CommonRoad's convention: s > 0 braking, α > 0 gives F_y < 0.
// Split into the longitudinal and the lateral chain so that each can carry the
// derivative it needs (Fx along s, Fy along α) as a Dual; the other slip is a
// plain double there. Precondition: fz > 0, lambda_mu > 0.
template <class T>
struct Pair {
  T pure, combined;
};

// Pure longitudinal force (formula_longitudinal) and combined F_x = G_xα F_x0
// (formula_longitudinal_comb; G_xα = 1 at α = 0).
template <class T>
Pair<T> CommonRoadFx(const MagicFormulaParams& p, T s, double alpha, double gamma, double fz,
                     double lambda_mu) noexcept {
  using internal::cos;
  using internal::sin;
  using std::cos;
  using std::sin;
  // CommonRoad negates its slip first (kappa = −s) and adds S_vx inside the sine.
  const T kappa_x = -s + p.p_hx1;
  const double mu_x = p.p_dx1 * (1.0 - p.p_dx3 * gamma * gamma) * lambda_mu;
  const double d_x = mu_x * fz;
  const double b_x = p.p_kx1 * fz / (p.p_cx1 * d_x);
  const double s_vx = p.p_vx1 * fz * lambda_mu;
  const T fx0 = d_x * sin(p.p_cx1 * ShapeAngle(b_x, p.p_ex1, kappa_x) + s_vx);

  const double alpha_s = alpha + p.r_hx1;
  const T b_xa = p.r_bx1 * CosAtan(p.r_bx2 * s);
  T g_xa = cos(p.r_cx1 * ShapeAngle(b_xa, p.r_ex1, alpha_s));
  if (p.r_hx1 != 0.0) g_xa = g_xa / cos(p.r_cx1 * ShapeAngle(b_xa, p.r_ex1, p.r_hx1));
  return {fx0, g_xa * fx0};
}

// Pure lateral force (formula_lateral; the camber shifts carry sign(γ)) and
// combined F_y = G_yκ F_y0 + S_vyκ (formula_lateral_comb; G_yκ = 1 at s = 0).
template <class T>
Pair<T> CommonRoadFy(const MagicFormulaParams& p, double s, T alpha, double gamma, double fz,
                     double lambda_mu) noexcept {
  using internal::cos;
  using internal::sin;
  using std::cos;
  using std::sin;
  const double sign_gamma = static_cast<double>((gamma > 0.0) - (gamma < 0.0));
  const double s_hy = sign_gamma * (p.p_hy1 + p.p_hy3 * std::abs(gamma));
  const double s_vy = sign_gamma * fz * (p.p_vy1 + p.p_vy3 * std::abs(gamma)) * lambda_mu;
  const T alpha_y = alpha + s_hy;
  const double mu_y = p.p_dy1 * (1.0 - p.p_dy3 * gamma * gamma) * lambda_mu;
  const double d_y = mu_y * fz;
  const double b_y = p.p_ky1 * fz / (p.p_cy1 * d_y);
  const T fy0 = d_y * sin(p.p_cy1 * ShapeAngle(b_y, p.p_ey1, alpha_y)) + s_vy;

  const double kappa_s = s + p.r_hy1;
  const T b_yk = p.r_by1 * CosAtan(p.r_by2 * (alpha - p.r_by3));
  T g_yk = cos(p.r_cy1 * ShapeAngle(b_yk, p.r_ey1, kappa_s));
  if (p.r_hy1 != 0.0) g_yk = g_yk / cos(p.r_cy1 * ShapeAngle(b_yk, p.r_ey1, p.r_hy1));
  T fy = g_yk * fy0;
  const double dv_scale = mu_y * fz * (p.r_vy1 + p.r_vy3 * gamma);
  if (dv_scale != 0.0) {
    fy = fy + dv_scale * CosAtan(p.r_vy4 * alpha) * std::sin(p.r_vy5 * std::atan(p.r_vy6 * s));
  }
  return {fy0, fy};
}

}  // namespace

CommonRoadTyreForces MagicFormulaCommonRoad(const MagicFormulaParams& p, double s, double alpha_cr,
                                            double camber, double fz, double lambda_mu) noexcept {
  if (!(fz > 0.0) || !(lambda_mu > 0.0)) return {};
  const Pair<double> fx = CommonRoadFx(p, s, alpha_cr, camber, fz, lambda_mu);
  const Pair<double> fy = CommonRoadFy(p, s, alpha_cr, camber, fz, lambda_mu);
  return {fx.pure, fy.pure, fx.combined, fy.combined};
}

// The one place where CommonRoad's convention meets ours: s = −κ, α_cr = −α,
// forces unchanged; hence ∂F_x/∂κ = −∂F_x/∂s and ∂F_y/∂α = −∂F_y/∂α_cr.
TyreForces MagicFormulaTyre::Evaluate(double fz, double kappa, double alpha,
                                      double mu) const noexcept {
  const double lambda_mu = mu * inv_mu_nominal_;
  if (!(fz > 0.0) || !(lambda_mu > 0.0)) return {};
  const Dual fx = CommonRoadFx(p_, Dual{-kappa, -1.0}, -alpha, 0.0, fz, lambda_mu).combined;
  const Dual fy = CommonRoadFy(p_, -kappa, Dual{-alpha, -1.0}, 0.0, fz, lambda_mu).combined;
  return {fx.v, fy.v, fx.d, fy.d};
}

TyreForces MagicFormulaTyre::EvaluateForces(double fz, double kappa, double alpha,
                                            double mu) const noexcept {
  const double lambda_mu = mu * inv_mu_nominal_;
  if (!(fz > 0.0) || !(lambda_mu > 0.0)) return {};
  return {CommonRoadFx(p_, -kappa, -alpha, 0.0, fz, lambda_mu).combined,
          CommonRoadFy(p_, -kappa, -alpha, 0.0, fz, lambda_mu).combined, 0.0, 0.0};
}

double BrushTyre::LongitudinalStiffness(double fz) const noexcept {
  if (!(fz > 0.0)) return 0.0;
  if (p_.load_exponent == 1.0) return p_.cx * fz / p_.fz0;
  if (p_.load_exponent == 0.0) return p_.cx;
  return p_.cx * std::pow(fz / p_.fz0, p_.load_exponent);
}

double BrushTyre::CorneringStiffness(double fz) const noexcept {
  return LongitudinalStiffness(fz) * (p_.cy / p_.cx);
}

TyreForces BrushTyre::Evaluate(double fz, double kappa, double alpha, double mu) const noexcept {
  const double f_max = p_.mu * mu * inv_mu_nominal_ * fz;
  if (!(fz > 0.0) || !(f_max > 0.0)) return {};
  const double cx = LongitudinalStiffness(fz);
  const double cy = cx * (p_.cy / p_.cx);
  const double t = std::tan(alpha);
  const double dt_dalpha = 1.0 + t * t;
  const double a = cx * kappa;  // C_x σ_x (1 + κ)
  const double b = cy * t;      // C_y σ_y (1 + κ)
  const double rho = std::sqrt(a * a + b * b);
  const double q = 1.0 + kappa;
  const double lambda_sat = 3.0 * f_max;
  if (rho == 0.0) return {0.0, 0.0, cx, cy};  // κ = α = 0 (then q = 1)
  if (rho >= lambda_sat * q) {
    // Full sliding (also a locked or backward-spinning wheel, q ≤ 0).
    const double inv_rho = 1.0 / rho;
    const double inv_rho3 = inv_rho * inv_rho * inv_rho;
    return {f_max * a * inv_rho, f_max * b * inv_rho, f_max * cx * b * b * inv_rho3,
            f_max * cy * dt_dalpha * a * a * inv_rho3};
  }
  // Adhesion and sliding: |F| = g(λ) λ, g = 1 − λ/λs + λ²/(3 λs²), λs = 3 F_max.
  const double inv_q = 1.0 / q;
  const double lambda = rho * inv_q;
  const double inv_ls = 1.0 / lambda_sat;
  const double g = 1.0 - lambda * inv_ls + lambda * lambda * inv_ls * inv_ls / 3.0;
  const double dg = -inv_ls + 2.0 * lambda * inv_ls * inv_ls / 3.0;
  const double fx = g * a * inv_q;
  const double fy = g * b * inv_q;
  // ∂λ/∂κ = (a C_x / ρ − λ) / q,  ∂λ/∂α = b C_y (1 + t²) / (ρ q).
  const double dlambda_dkappa = (a * cx / rho - lambda) * inv_q;
  const double dlambda_dalpha = b * cy * dt_dalpha / rho * inv_q;
  const double dfx_dkappa = dg * dlambda_dkappa * a * inv_q + g * (cx - a * inv_q) * inv_q;
  const double dfy_dalpha = dg * dlambda_dalpha * b * inv_q + g * cy * dt_dalpha * inv_q;
  return {fx, fy, dfx_dkappa, dfy_dalpha};
}

TyreParams WithCorneringStiffnessScale(const TyreParams& tyre, double scale) noexcept {
  TyreParams scaled = tyre;
  scaled.magic_formula.p_ky1 *= scale;
  scaled.brush.cy *= scale;
  return scaled;
}

double CorneringStiffness(const TyreParams& tyre, double fz) noexcept {
  return Tyre(tyre).Evaluate(fz, 0.0, 0.0, tyre.mu_nominal).dfy_dalpha;
}

double LongitudinalStiffness(const TyreParams& tyre, double fz) noexcept {
  return Tyre(tyre).Evaluate(fz, 0.0, 0.0, tyre.mu_nominal).dfx_dkappa;
}

AxleStiffness AxleCorneringStiffness(const VehicleParams& params) noexcept {
  const auto fz = StaticWheelLoads(params);
  return {CorneringStiffness(params.tyre, fz[kFL]) + CorneringStiffness(params.tyre, fz[kFR]),
          CorneringStiffness(params.tyre, fz[kRL]) + CorneringStiffness(params.tyre, fz[kRR])};
}

double UndersteerGradient(const VehicleParams& params) noexcept {
  const AxleStiffness c = AxleCorneringStiffness(params);
  const double l = params.wheelbase();
  return params.mass * (params.lr * c.rear - params.lf * c.front) / (l * c.front * c.rear);
}

}  // namespace fmpc::vehicle
