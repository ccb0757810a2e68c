#include "fmpc/control/allocation.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <string>

#include "fmpc/common/error.hpp"

namespace fmpc::control {
namespace {

using vehicle::kNumWheels;

// Loads below this share of F_z,ref count as this in the load scaling of W
// (an unloaded wheel then gets W = w_max anyway: its stiffness is 0).
constexpr double kMinLoadRatio = 1e-3;

// Inverse-tyre law: Newton steps on F̂_y(α) = target, safeguarded by bisection
// on the bracket [0, α_sl]; tolerance relative to the peak force.
constexpr int kInverseIterations = 60;
constexpr double kInverseTolerance = 1e-12;

// Onset of full sliding of the brush model at longitudinal slip κ, load fz and
// road μ: the slip angle α_sl ≥ 0 and the lateral force there (the largest
// lateral force of the adhesion range). With λ_s = 3 μ_t F_z, sliding starts at
// |(C_x κ, C_y tan α)| = λ_s (1 + κ); there |F| = F_max. A wheel already sliding
// at α = 0 (spinning or locked) gives {0, 0}.
struct LateralPeak {
  double alpha = 0.0;  // [rad]
  double fy = 0.0;     // [N]
};
LateralPeak PeakOf(const vehicle::BrushTyre& tyre, const vehicle::BrushParams& p, double mu_nominal,
                   double fz, double kappa, double mu) noexcept {
  const double f_max = p.mu * (mu / mu_nominal) * fz;
  if (!(fz > 0.0) || !(f_max > 0.0)) return {};
  const double q = 1.0 + kappa;
  const double rho_sl = 3.0 * f_max * q;
  const double a = tyre.LongitudinalStiffness(fz) * kappa;
  const double b2 = rho_sl * rho_sl - a * a;
  if (!(q > 0.0) || !(b2 > 0.0)) return {};
  const double b = std::sqrt(b2);
  return {std::atan(b / tyre.CorneringStiffness(fz)), f_max * b / rho_sl};
}

// α in [0, peak.alpha] with F̂_y(α) = target, 0 ≤ target ≤ peak.fy.
double InverseLateral(const vehicle::BrushTyre& tyre, const LateralPeak& peak, double fz,
                      double kappa, double mu, double target) noexcept {
  if (!(peak.fy > 0.0) || !(target > 0.0)) return 0.0;
  if (target >= peak.fy) return peak.alpha;
  double lo = 0.0, hi = peak.alpha;
  double alpha = std::min(target / tyre.CorneringStiffness(fz), hi);  // linear-tyre guess
  for (int it = 0; it < kInverseIterations; ++it) {
    const vehicle::TyreForces f = tyre.Evaluate(fz, kappa, alpha, mu);
    const double g = f.fy - target;
    if (std::abs(g) <= kInverseTolerance * peak.fy) break;
    (g > 0.0 ? hi : lo) = alpha;
    const double newton = (f.dfy_dalpha > 0.0) ? alpha - g / f.dfy_dalpha : -1.0;
    alpha = (newton > lo && newton < hi) ? newton : 0.5 * (lo + hi);
    if (hi - lo <= 1e-15) break;
  }
  return alpha;
}

bool Finite(const WheelFeedback& w) noexcept {
  return std::isfinite(w.steer) && std::isfinite(w.fz) && std::isfinite(w.kappa) &&
         std::isfinite(w.alpha) && std::isfinite(w.u) && std::isfinite(w.v) &&
         std::isfinite(w.omega) && std::isfinite(w.fy);
}

}  // namespace

AllocationFeedback FeedbackFrom(const vehicle::PlantOutput& plant) noexcept {
  AllocationFeedback feedback;
  for (int i = 0; i < kNumWheels; ++i) {
    const vehicle::WheelOutput& w = plant.wheels[i];
    feedback.wheels[i] = {.steer = w.steer,
                          .omega = w.omega,
                          .fz = w.fz,
                          .kappa = w.kappa,
                          .alpha = w.alpha,
                          .fy = w.fy,
                          .u = w.u,
                          .v = w.v};
  }
  return feedback;
}

void AllocationOptions::Validate() const {
  if (!(w_min <= w_max)) {
    ThrowInputError({"", 0, "w_max"}, "w_max >= w_min = " + NumberText(w_min), NumberText(w_max));
  }
}

bool IntegralSteerLaw::Step(double e, double fade) noexcept {
  const double h = dt_;
  // Exact integral over the period of a held e, δ̇ = K_1 e + K_2 z, ż = e.
  fade = std::clamp(fade, 0.0, 1.0);
  const double step = fade * (h * (k1_ * e + k2_ * z_) + 0.5 * k2_ * h * h * e);
  const double rate = rate_max_ * h;
  const double next = std::clamp(delta_ + std::clamp(step, -rate, rate), -angle_max_, angle_max_);
  const double removed = (delta_ + step) - next;  // motion the limits took away
  const bool limited = removed != 0.0;
  delta_ = next;
  if (!(limited && e * removed > 0.0)) z_ += fade * h * e;
  if (k2_ > 0.0) z_ = std::clamp(z_, -rate_max_ / k2_, rate_max_ / k2_);
  return limited;
}

vehicle::BrushParams EstimatorBrush(const vehicle::TyreParams& tyre) noexcept {
  if (tyre.model == vehicle::TyreModel::kBrush) return tyre.brush;
  vehicle::BrushParams p = tyre.brush;
  p.cx = vehicle::LongitudinalStiffness(tyre, p.fz0);
  p.cy = vehicle::CorneringStiffness(tyre, p.fz0);
  p.load_exponent = 1.0;
  p.mu = std::min(tyre.magic_formula.p_dx1, tyre.magic_formula.p_dy1);
  return p;
}

AllocationMatrix AllocationMatrixAt(const vehicle::VehicleParams& params,
                                    const std::array<double, kNumWheels>& steer) noexcept {
  AllocationMatrix b;
  for (int i = 0; i < kNumWheels; ++i) {
    const double c = std::cos(steer[i]), s = std::sin(steer[i]);
    const double x = params.WheelX(i), y = params.WheelY(i);
    b.col(FxIndex(i)) << c, s, x * s - y * c;
    b.col(FyIndex(i)) << -s, c, x * c + y * s;
  }
  return b;
}

double SaturationWeight(double slope, double stiffness, double w_min, double w_max) noexcept {
  if (!(stiffness > 0.0)) return w_max;
  const double r = std::clamp(slope / stiffness, 0.0, 1.0);  // NaN slope → NaN → w_max below
  const double w = std::tan(0.5 * std::numbers::pi * (1.0 - r));
  return std::isfinite(w) ? std::clamp(w, w_min, w_max) : w_max;
}

Allocator::Allocator(const vehicle::VehicleParams& params, const AllocationOptions& options,
                     double dt)
    : params_(params),
      options_(options),
      dt_(dt),
      brush_params_(EstimatorBrush(params.tyre)),
      brush_(brush_params_, params.tyre.mu_nominal),
      mu_nominal_(params.tyre.mu_nominal) {
  CheckOptions(params_);  // ranges and Validate(), as for a file
  CheckOptions(options_);
  if (!(std::isfinite(dt) && dt > 0.0 && dt <= 1.0)) {
    ThrowInputError({"", 0, "dt"}, "an allocation period in (0, 1] s", NumberText(dt));
  }
  const double arm = options_.moment_arm > 0.0 ? options_.moment_arm
                                               : std::sqrt(params_.yaw_inertia / params_.mass);
  q_ = options_.q_force * Eigen::Vector3d(1.0, 1.0, 1.0 / (arm * arm));
  q_inv_ = q_.cwiseInverse();
  fz_ref_ = 0.25 * params_.mass * vehicle::kGravity;
  Reset();
}

void Allocator::Reset() noexcept {
  started_ = false;
  for (int i = 0; i < kNumWheels; ++i) {
    const vehicle::SteerActuatorParams& sa = params_.Steer(i);
    laws_[i] = IntegralSteerLaw(options_.k1, options_.k2, sa.angle_max, sa.rate_max, dt_);
  }
  result_ = AllocationResult{};
}

bool Allocator::Solve(const AllocationMatrix& b, const TyreForceVector& w_inv,
                      const TyreForceVector& fixed, const Eigen::Vector3d& u_star,
                      TyreForceVector& f) const noexcept {
  // Free variables have w_inv > 0; fixed ones w_inv = 0 and value `fixed`.
  const Eigen::Vector3d r = u_star - b * fixed;
  Eigen::Matrix3d m = q_inv_.asDiagonal();
  m.noalias() += b * w_inv.asDiagonal() * b.transpose();
  const Eigen::LLT<Eigen::Matrix3d> llt(m);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Vector3d y = llt.solve(r);
  f = fixed + w_inv.cwiseProduct(b.transpose() * y);
  return f.allFinite();
}

void Allocator::Estimate(const AllocationFeedback& measured, double mu, WheelBounds& wb) noexcept {
  AllocationResult& r = result_;
  wb.fixed = TyreForceVector::Zero();
  for (int i = 0; i < kNumWheels; ++i) {
    const WheelFeedback& m = measured.wheels[i];
    wb.steer[i] = m.steer;
    const double fz = std::max(m.fz, 0.0);
    const vehicle::TyreForces f = brush_.Evaluate(fz, m.kappa, m.alpha, mu);
    r.estimated[FxIndex(i)] = f.fx;
    r.estimated[FyIndex(i)] = f.fy;
    // (32), scaled by the wheel's load: s = (F_z,ref / F_z)^n.
    const double ratio = fz_ref_ / std::max(fz, kMinLoadRatio * fz_ref_);
    const double n = options_.load_scaling;
    const double s = n == 2.0 ? ratio * ratio : (n == 0.0 ? 1.0 : std::pow(ratio, n));
    const double wx = SaturationWeight(f.dfx_dkappa, brush_.LongitudinalStiffness(fz),
                                       options_.w_min, options_.w_max);
    const double wy = SaturationWeight(f.dfy_dalpha, brush_.CorneringStiffness(fz), options_.w_min,
                                       options_.w_max);
    r.weights[FxIndex(i)] = std::min(s * wx, options_.w_max);
    r.weights[FyIndex(i)] = std::min(s * wy, options_.w_max);
    wb.w_inv[FxIndex(i)] = 1.0 / r.weights[FxIndex(i)];
    wb.w_inv[FyIndex(i)] = 1.0 / r.weights[FyIndex(i)];
    if (!params_.Steer(i).steered) {  // its F_y acts but is not commanded: fixed at F̂_y
      wb.w_inv[FyIndex(i)] = 0.0;
      wb.fixed[FyIndex(i)] = f.fy;
    }
    const vehicle::TorqueActuatorParams& ta = params_.Torque(i);
    const double drive =
        ta.driven
            ? std::min(ta.drive_torque_max, ta.drive_power_max / std::max(std::abs(m.omega), 1e-9))
            : 0.0;
    wb.fx_lo[i] = -ta.brake_torque_max / params_.wheel_radius;
    wb.fx_hi[i] = drive / params_.wheel_radius;
    r.torque_limited[i] = false;
  }
}

bool Allocator::Distribute(const AllocationMatrix& b, const Eigen::Vector3d& u_star,
                           WheelBounds& wb, TyreForceVector& f) noexcept {
  AllocationResult& r = result_;
  TyreForceVector& w_inv = wb.w_inv;
  TyreForceVector& fixed = wb.fixed;
  r.solves = 0;
  for (int pass = 0; pass <= kNumWheels; ++pass) {
    ++r.solves;
    if (!Solve(b, w_inv, fixed, u_star, f)) return false;
    if (!options_.redistribute) break;
    bool beyond = false;
    for (int i = 0; i < kNumWheels; ++i) {
      const int j = FxIndex(i);
      beyond = beyond || (w_inv[j] != 0.0 && (f[j] > wb.fx_hi[i] || f[j] < wb.fx_lo[i]));
    }
    if (!beyond) break;
    // Re-allocate the longitudinal forces only: the lateral ones keep their
    // first-pass values (else the least squares would chase the lost F_x
    // through weak levers such as opposed lateral forces at small δ).
    for (int i = 0; i < kNumWheels; ++i) {
      const int j = FyIndex(i);
      if (w_inv[j] != 0.0) {
        fixed[j] = f[j];
        w_inv[j] = 0.0;
      }
    }
    for (int i = 0; i < kNumWheels; ++i) {
      const int j = FxIndex(i);
      if (w_inv[j] != 0.0 && (f[j] > wb.fx_hi[i] || f[j] < wb.fx_lo[i])) {
        fixed[j] = std::clamp(f[j], wb.fx_lo[i], wb.fx_hi[i]);
        w_inv[j] = 0.0;
        r.torque_limited[i] = true;
      }
    }
  }
  return true;
}

void Allocator::Command(const AllocationFeedback& measured, const TyreForceVector& f,
                        double mu) noexcept {
  AllocationResult& r = result_;
  for (int i = 0; i < kNumWheels; ++i) {
    const WheelFeedback& m = measured.wheels[i];
    const vehicle::TorqueActuatorParams& ta = params_.Torque(i);
    const double t = params_.wheel_radius * f[FxIndex(i)];
    const double t_hi = ta.driven ? ta.drive_torque_max : 0.0;
    r.command.torque[i] = std::clamp(t, -ta.brake_torque_max, t_hi);
    if (r.command.torque[i] != t) r.torque_limited[i] = true;

    const vehicle::SteerActuatorParams& sa = params_.Steer(i);
    if (!sa.steered) {
      r.command.steer[i] = 0.0;
      r.steer_limited[i] = false;
      continue;
    }
    const double fz = std::max(m.fz, 0.0);
    const LateralPeak peak = PeakOf(brush_, brush_params_, mu_nominal_, fz, m.kappa, mu);
    const double cap = options_.peak_fraction * peak.fy;
    const double target = std::clamp(f[FyIndex(i)], -cap, cap);
    if (options_.steer_law == SteerLaw::kIntegral) {
      // The error fades out at low wheel speed (slip angles ill-defined there).
      const double fade = std::hypot(m.u, m.v) / options_.fade_speed;
      const double fy_hat =
          options_.force_feedback == ForceFeedback::kMeasured ? m.fy : r.estimated[FyIndex(i)];
      r.steer_limited[i] = laws_[i].Step(target - fy_hat, fade);
      r.command.steer[i] = laws_[i].delta();
    } else {
      const double alpha =
          std::copysign(InverseLateral(brush_, peak, fz, m.kappa, mu, std::abs(target)), target);
      // Wheel-centre velocity in the body frame, from the wheel-frame (u, v) at δ.
      const double c = std::cos(m.steer), s = std::sin(m.steer);
      const double ub = m.u * c - m.v * s;
      const double vb = m.u * s + m.v * c;
      const double heading = std::atan(vb / std::max(std::abs(ub), params_.slip.v_low_lat));
      const double delta = heading + alpha;
      r.command.steer[i] = std::clamp(delta, -sa.angle_max, sa.angle_max);
      r.steer_limited[i] = r.command.steer[i] != delta;
    }
  }
}

const AllocationResult& Allocator::Allocate(const Eigen::Vector3d& u_star,
                                            const AllocationFeedback& measured,
                                            double mu) noexcept {
  bool finite = u_star.allFinite() && std::isfinite(mu) && mu >= 0.0;
  for (const WheelFeedback& w : measured.wheels) finite = finite && Finite(w);
  if (!finite) {
    result_.status = AllocationStatus::kInvalidInput;
    return result_;
  }
  if (!started_) {  // bumpless start from the measured angles
    for (int i = 0; i < kNumWheels; ++i) {
      laws_[i].Reset(params_.Steer(i).steered ? measured.wheels[i].steer : 0.0);
    }
    started_ = true;
  }
  // Estimates, weights (32), actuator bounds of F_x.
  WheelBounds wb;
  Estimate(measured, mu, wb);
  const AllocationMatrix b = AllocationMatrixAt(params_, wb.steer);
  // (31), with redistribution around longitudinal forces beyond their bounds.
  TyreForceVector f;
  if (!Distribute(b, u_star, wb, f)) {
    result_.status = AllocationStatus::kSolveFailed;
    return result_;
  }
  result_.forces = f;
  result_.residual = b * f - u_star;
  // (33): torques, and the steering law.
  Command(measured, f, mu);
  result_.status = AllocationStatus::kOk;
  return result_;
}

}  // namespace fmpc::control
