#include "fmpc/control/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "fmpc/common/error.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"

namespace fmpc::control {

namespace {

std::vector<Family> EnabledFamilies(const LimitOptions& limits) {
  std::vector<Family> families;
  if (limits.lateral_velocity) families.push_back(Family::kLateralVelocity);
  if (limits.yaw_rate) families.push_back(Family::kYawRate);
  if (limits.max_lateral_error > 0) families.push_back(Family::kLateralError);
  if (limits.max_heading_error > 0) families.push_back(Family::kHeadingError);
  if (limits.max_speed_error > 0) families.push_back(Family::kSpeedError);
  return families;
}

int CountFamilies(const LimitOptions& limits) {
  return static_cast<int>(EnabledFamilies(limits).size());
}

template <class M>
std::size_t Bytes(const M& m) {
  return static_cast<std::size_t>(m.size()) * sizeof(typename M::Scalar);
}

constexpr int kRolloutSubsteps = 4;  // RK4 substeps per sample in the LTV cold-start roll-out

// The options after the same checks a scenario file gets (ranges, Validate).
const ControllerOptions& Checked(const ControllerOptions& options) {
  CheckOptions(options);
  return options;
}

}  // namespace

MpcController::MpcController(std::string name, const ControllerOptions& options,
                             model::Reference reference, double road_mu, std::array<int, 3> tracked,
                             const Eigen::Vector3d& q, const Eigen::Vector3d& r, bool flat)
    : options_(Checked(options)),
      reference_(std::move(reference)),
      mu_(road_mu),
      horizon_(options.horizon, tracked, CountFamilies(options.limits)),
      qp_(horizon_.num_variables(), horizon_.num_rows(), options.qp),
      q_(q),
      r_(r),
      xbar_(5, horizon_.hp() + 1),
      ubar_(3, horizon_.hp()),
      refs_(static_cast<std::size_t>(horizon_.hp() + 1)),
      name_(std::move(name)),
      flat_(flat),
      tracked_(tracked),
      families_(EnabledFamilies(options.limits)),
      rho_(Eigen::VectorXd::Constant(horizon_.families(), options.limits.slack_penalty)),
      u_ref_(Eigen::Matrix3Xd::Zero(3, horizon_.hp())),
      z_(Eigen::VectorXd::Zero(horizon_.num_variables())),
      z_prev_(Eigen::VectorXd::Zero(horizon_.num_variables())),
      predicted_(Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, horizon_.hp())),
      stations_next_(Eigen::VectorXd::Zero(horizon_.hp())) {
  if (!(road_mu > 0.0) || !std::isfinite(road_mu)) {
    ThrowInputError({"", 0, "road.mu"}, "a positive friction coefficient", NumberText(road_mu));
  }
  xbar_.setZero();
  ubar_.setZero();
}

std::array<double, 2> SoftLimits(const LimitOptions& limits, double mu, double vx) noexcept {
  const double v = std::max(std::abs(vx), limits.min_speed);
  const double mug = mu * kGravity;
  return {limits.vy_factor * v * mug, limits.yaw_rate_factor * mug / v};
}

std::array<double, 2> MpcController::Limits(double vx) const noexcept {
  return SoftLimits(options_.limits, mu_, vx);
}

void MpcController::Reset(const Measurement& m) noexcept {
  result_.force.setZero();
  result_.flat_input.setZero();
  result_.fallback = false;
  result_.qp = qp::QpSummary{};
  have_prev_ = false;
  z_prev_.setZero();
  qp_.ResetWarmStart();
  s_prev_ = reference_.LocateGlobal(m.body).projection.s;
}

void MpcController::BuildLinearisationPoints(const Vector5d& x0,
                                             const model::ReferencePoint& r0) noexcept {
  const int hp = horizon_.hp();
  const double ts = options_.horizon.sample_time;
  xbar_.col(0) = x0;
  refs_[0] = r0;
  for (int i = 0; i < hp; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (have_prev_) {
      // The previous prediction shifted by one sample: its x_{i+1} is now x_i.
      ubar_.col(i) = z_prev_.segment<3>(3 * horizon_.Block(std::min(i + 1, hp - 1)));
      xbar_.col(i + 1) = predicted_.col(std::min(i + 1, hp - 1));
    } else {
      ubar_.col(i) = ReferenceInput(refs_[k]);
      xbar_.col(i + 1) = Propagate(xbar_.col(i), ubar_.col(i), refs_[k]);
    }
    const double speed = xbar_(tracked_[2], i) + refs_[k].v;
    refs_[k + 1] = reference_.At(refs_[k].s + ts * speed);
  }
}

void MpcController::SetConstraintRows() noexcept {
  const auto [vy_limit, yaw_limit] = Limits(vx_);
  horizon_.ClearConstraints();
  for (int f = 0; f < static_cast<int>(families_.size()); ++f) {
    const Family family = families_[static_cast<std::size_t>(f)];
    for (int i = 1; i <= horizon_.hp(); ++i) {
      StateRow row;
      double limit = 0.0;
      switch (family) {
        case Family::kLateralVelocity:
        case Family::kYawRate:
          row = LimitRow(family, xbar_.col(i), refs_[static_cast<std::size_t>(i)]);
          limit = family == Family::kYawRate ? yaw_limit : vy_limit;
          break;
        case Family::kLateralError:
          row.a(tracked_[0]) = 1.0;
          limit = options_.limits.max_lateral_error;
          break;
        case Family::kHeadingError:
          row.a(tracked_[1]) = 1.0;
          limit = options_.limits.max_heading_error;
          break;
        case Family::kSpeedError:
          row.a(tracked_[2]) = 1.0;
          limit = options_.limits.max_speed_error;
          break;
      }
      horizon_.SetConstraint(f, i, row.a, row.b, limit);
    }
  }
}

const StepResult& MpcController::Step(const Measurement& m) noexcept {
  const auto start = std::chrono::steady_clock::now();
  StepResult& res = result_;
  const model::Location loc = reference_.Locate(m.body, s_prev_);
  s_prev_ = loc.projection.s;
  const Vector5d x0 = PredictionState(loc);
  vx_ = m.body.vx;

  BuildLinearisationPoints(x0, loc.ref);
  bool ok = x0.allFinite() && UpdateModel();
  if (ok) {
    for (int i = 0; i < horizon_.hp(); ++i) {
      u_ref_.col(i) = ReferenceInput(refs_[static_cast<std::size_t>(i)]);
    }
    horizon_.BuildGradient(x0, u_ref_, q_, r_, rho_);
    SetConstraintRows();
    ok = qp_.UpdateConstraints(horizon_.C());  // false (solver unchanged) if not finite
  }
  qp::QpSummary summary;
  if (ok) {
    summary = qp_.Solve(horizon_.g(), horizon_.l(), horizon_.u());  // non-finite g, l, u: a status
  } else {
    summary.status = qp::QpStatus::kNumericalFailure;
  }
  bool fallback = summary.status != qp::QpStatus::kSolved || !qp_.x().allFinite();
  if (!fallback) {
    z_ = qp_.x();
  } else if (have_prev_) {
    // The previous solution shifted by one sample, the last move held.
    const int hc = horizon_.hc();
    for (int j = 0; j < hc; ++j)
      z_.segment<3>(3 * j) = z_prev_.segment<3>(3 * std::min(j + 1, hc - 1));
    z_.tail(horizon_.families()).setZero();
  } else {
    z_.setZero();
    for (int j = 0; j < horizon_.hc(); ++j) {
      z_.segment<3>(3 * j) = ReferenceInput(refs_[static_cast<std::size_t>(j)]);
    }
  }

  if (ok) {
    horizon_.Predict(z_, predicted_);
    for (std::size_t i = 0; i < static_cast<std::size_t>(horizon_.hp()); ++i) {
      stations_next_(static_cast<Eigen::Index>(i)) = refs_[i + 1].s;
    }
  }
  have_prev_ = ok && predicted_.allFinite() && z_.allFinite();
  z_prev_ = z_;

  model::Input force = ToForce(z_.head<3>(), loc);
  res.reference_force = model::ReferenceInput(loc.ref, reference_.params());
  if (!force.allFinite()) {
    force = res.reference_force.allFinite() ? res.reference_force : model::Input::Zero();
    fallback = true;
  }
  const auto [vy_limit, yaw_limit] = Limits(vx_);
  res.force = force;
  res.flat_input = flat_ ? Eigen::Vector3d(z_.head<3>()) : Eigen::Vector3d::Zero();
  res.location = loc;
  res.vx = vx_;
  res.vy_limit = vy_limit;
  res.yaw_rate_limit = yaw_limit;
  res.qp = summary;
  res.fallback = fallback;
  res.step_time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  return res;
}

// ---------------------------------------------------------------- FMPC

DiscreteAffine<5, 3> FmpcController::BrunovskyModel(double sample_time) noexcept {
  // (23): ė, ψ̃̇ integrate; ë = ν_e, ψ̃̈ = ν_ψ, ṽ̇ = ν_v. Nilpotent, so the ZOH
  // series terminates: A = blkdiag([1 T; 0 1], [1 T; 0 1], 1), B = [T²/2; T] ...
  Matrix5d a = Matrix5d::Zero();
  a(model::kFlatE, model::kFlatDe) = 1.0;
  a(model::kFlatPsi, model::kFlatDpsi) = 1.0;
  Matrix53d b = Matrix53d::Zero();
  b(model::kFlatDe, model::kNuE) = 1.0;
  b(model::kFlatDpsi, model::kNuPsi) = 1.0;
  b(model::kFlatV, model::kNuV) = 1.0;
  return Discretize<5, 3>(a, b, Vector5d::Zero(), sample_time);
}

FmpcController::FmpcController(const ControllerOptions& options, model::Reference reference,
                               double road_mu)
    : MpcController(options.fmpc.application == FlatApplication::kHeld ? "fmpc_held" : "fmpc",
                    options, std::move(reference), road_mu,
                    {static_cast<int>(model::kFlatE), static_cast<int>(model::kFlatPsi),
                     static_cast<int>(model::kFlatV)},
                    Eigen::Vector3d(options.fmpc.q_e, options.fmpc.q_psi, options.fmpc.q_v),
                    Eigen::Vector3d(options.fmpc.r_e, options.fmpc.r_psi, options.fmpc.r_v),
                    /*flat=*/true),
      model_(BrunovskyModel(options.horizon.sample_time)) {
  // The prediction model is LTI: condense, build H and factorise it once.
  horizon_.SetConstantModel(model_.A, model_.B, model_.d);
  horizon_.BuildHessian(q_, r_);
  qp_.SetHessian(horizon_.H());
}

Vector5d FmpcController::PredictionState(const model::Location& loc) const noexcept {
  return loc.states.xp;
}

Eigen::Vector3d FmpcController::ReferenceInput(const model::ReferencePoint&) const noexcept {
  return Eigen::Vector3d::Zero();  // ν = 0 follows the feedforward
}

Vector5d FmpcController::Propagate(const Vector5d& x, const Eigen::Vector3d& u,
                                   const model::ReferencePoint&) const noexcept {
  return model_.A * x + model_.B * u;
}

StateRow FmpcController::LimitRow(Family family, const Vector5d& xbar,
                                  const model::ReferencePoint& ref) const noexcept {
  // γ(x_p) is affine in x_p (exact); v_y = g(x_p) is linearised at x̄.
  const model::FlatRow f = family == Family::kYawRate ? model::YawRateRow(xbar, ref)
                                                      : model::LateralVelocityRow(xbar, ref);
  return {f.gradient, f.value - f.gradient.dot(xbar)};
}

model::Input FmpcController::ToForce(const Eigen::Vector3d& u0,
                                     const model::Location& loc) const noexcept {
  return model::FlatToInput(loc.states.xp, u0, loc.ref, reference_.params());
}

void FmpcController::Reset(const Measurement& m) noexcept {
  MpcController::Reset(m);
  s_force_ = reference_.LocateGlobal(m.body).projection.s;
}

model::Input FmpcController::Force(const Measurement& m) noexcept {
  if (options_.fmpc.application == FlatApplication::kHeld) return result_.force;
  const model::Location loc = reference_.Locate(m.body, s_force_);
  s_force_ = loc.projection.s;
  const model::Input u =
      model::FlatToInput(loc.states.xp, result_.flat_input, loc.ref, reference_.params());
  return u.allFinite() ? u : result_.force;
}

// ---------------------------------------------------------------- LTV MPC

LtvController::LtvController(const ControllerOptions& options, model::Reference reference,
                             double road_mu)
    : MpcController(
          "ltv", options, std::move(reference), road_mu,
          {static_cast<int>(model::kE), static_cast<int>(model::kPsi), static_cast<int>(model::kV)},
          Eigen::Vector3d(options.ltv.q_e, options.ltv.q_psi, options.ltv.q_v),
          Eigen::Vector3d(options.ltv.r_fx, options.ltv.r_fy, options.ltv.r_mz),
          /*flat=*/false) {}

Vector5d LtvController::PredictionState(const model::Location& loc) const noexcept {
  return loc.states.x;
}

Eigen::Vector3d LtvController::ReferenceInput(const model::ReferencePoint& ref) const noexcept {
  return model::ReferenceInput(ref, reference_.params());
}

Vector5d LtvController::Propagate(const Vector5d& x, const Eigen::Vector3d& u,
                                  const model::ReferencePoint& ref) const noexcept {
  const double h = options_.horizon.sample_time / kRolloutSubsteps;
  const auto& p = reference_.params();
  Vector5d xs = x;
  for (int k = 0; k < kRolloutSubsteps; ++k) {
    const Vector5d k1 = model::Derivative(xs, u, ref, p, vx_);
    const Vector5d k2 = model::Derivative(xs + 0.5 * h * k1, u, ref, p, vx_);
    const Vector5d k3 = model::Derivative(xs + 0.5 * h * k2, u, ref, p, vx_);
    const Vector5d k4 = model::Derivative(xs + h * k3, u, ref, p, vx_);
    xs += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return xs;
}

bool LtvController::UpdateModel() noexcept {
  const auto& p = reference_.params();
  for (int i = 0; i < horizon_.hp(); ++i) {
    const auto& ref = refs_[static_cast<std::size_t>(i)];
    const Vector5d xb = xbar_.col(i);
    const Eigen::Vector3d ub = ubar_.col(i);
    const model::ModelJacobians j = model::Jacobians(xb, ub, ref, p, vx_);
    // Affine term so that the linear model is exact at the linearisation point.
    const Vector5d c = model::Derivative(xb, ub, ref, p, vx_) - j.df_dx * xb - j.df_du * ub;
    const auto d = Discretize<5, 3>(j.df_dx, j.df_du, c, options_.horizon.sample_time,
                                    options_.ltv.discretization);
    horizon_.SetStepModel(i, d.A, d.B, d.d);
  }
  horizon_.Condense();
  horizon_.BuildHessian(q_, r_);
  return qp_.UpdateHessian(horizon_.H());  // false (solver unchanged) if not finite/symmetric
}

StateRow LtvController::LimitRow(Family family, const Vector5d&,
                                 const model::ReferencePoint&) const noexcept {
  StateRow row;
  row.a(family == Family::kYawRate ? model::kGamma : model::kVy) = 1.0;
  return row;
}

model::Input LtvController::ToForce(const Eigen::Vector3d& u0,
                                    const model::Location&) const noexcept {
  return u0;
}

}  // namespace fmpc::control
