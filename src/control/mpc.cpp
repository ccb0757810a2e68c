#include "fmpc/control/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <type_traits>

#include "fmpc/common/error.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "fmpc/vehicle/params.hpp"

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

constexpr int kRolloutSubsteps = 4;  // RK4 substeps per sample in the LTV cold-start roll-out

// The options after the same checks a scenario file gets (ranges, Validate).
const ControllerOptions& Checked(const ControllerOptions& options) {
  CheckOptions(options);
  return options;
}

MpcModel MakeModel(std::string name, const ControllerOptions& options, model::Reference reference,
                   double road_mu, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
  const ControllerOptions& checked = Checked(options);
  std::vector<Family> families = EnabledFamilies(checked.limits);
  const auto n = static_cast<Eigen::Index>(families.size());
  return {std::move(name),
          checked,
          std::move(reference),
          road_mu,
          std::move(families),
          q,
          r,
          Eigen::VectorXd::Constant(n, checked.limits.slack_penalty)};
}

}  // namespace

// ---------------------------------------------------------------- shared

std::array<double, 2> SoftLimits(const LimitOptions& limits, double mu, double vx) noexcept {
  const double v = std::max(std::abs(vx), limits.min_speed);
  const double mug = mu * vehicle::kGravity;
  return {limits.vy_factor * v * mug, limits.yaw_rate_factor * mug / v};
}

MpcData::MpcData(const MpcModel& model, TrackedRows tracked)
    : horizon(model.options.horizon, tracked, static_cast<int>(model.families.size())),
      qp(horizon.num_variables(), horizon.num_rows(), model.options.qp),
      xbar(Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, horizon.hp() + 1)),
      ubar(Eigen::Matrix3Xd::Zero(3, horizon.hp())),
      refs(static_cast<std::size_t>(horizon.hp() + 1)),
      u_ref(Eigen::Matrix3Xd::Zero(3, horizon.hp())),
      z(Eigen::VectorXd::Zero(horizon.num_variables())),
      z_prev(Eigen::VectorXd::Zero(horizon.num_variables())),
      predicted(Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, horizon.hp())),
      stations_next(Eigen::VectorXd::Zero(horizon.hp())) {}

MpcController::MpcController(std::string name, const ControllerOptions& options,
                             model::Reference reference, double road_mu, TrackedRows tracked,
                             const Eigen::Vector3d& q, const Eigen::Vector3d& r)
    : model_(MakeModel(std::move(name), options, std::move(reference), road_mu, q, r)),
      data_(model_, tracked) {
  if (!(road_mu > 0.0) || !std::isfinite(road_mu)) {
    ThrowInputError({"", 0, "road.mu"}, "a positive friction coefficient", NumberText(road_mu));
  }
}

std::array<double, 2> MpcController::Limits(double vx) const noexcept {
  return SoftLimits(model_.options.limits, model_.mu, vx);
}

void MpcController::Reset(const Measurement& m) noexcept {
  result_.force.setZero();
  result_.flat_input.setZero();
  result_.fallback = false;
  result_.qp = qp::QpSummary{};
  data_.have_prev = false;
  data_.z_prev.setZero();
  data_.qp.ResetWarmStart();
  data_.s_prev = model_.reference.LocateGlobal(m.body).projection.s;
}

template <class X, class U>
Mpc<X, U>::Mpc(std::string name, const ControllerOptions& options, model::Reference reference,
               double road_mu, const Eigen::Vector3d& q, const Eigen::Vector3d& r)
    : MpcController(std::move(name), options, std::move(reference), road_mu, TrackedRows::Of<X>(),
                    q, r) {}

template <class X, class U>
PredictionSpace Mpc<X, U>::prediction_space() const noexcept {
  return std::is_same_v<X, model::FlatState> ? PredictionSpace::kFlat : PredictionSpace::kTracking;
}

template <class X, class U>
void Mpc<X, U>::BuildLinearisationPoints(const X& x0, const model::ReferencePoint& r0,
                                         MpcData& data) const noexcept {
  const int hp = data.horizon.hp();
  const double ts = model_.options.horizon.sample_time;
  data.xbar.col(0) = x0;
  data.refs[0] = r0;
  for (int i = 0; i < hp; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (data.have_prev) {
      // The previous prediction shifted by one sample: its x_{i+1} is now x_i.
      data.ubar.col(i) = data.z_prev.segment<3>(3 * data.horizon.Block(std::min(i + 1, hp - 1)));
      data.xbar.col(i + 1) = data.predicted.col(std::min(i + 1, hp - 1));
    } else {
      data.ubar.col(i) = NominalDecisionInput(data.refs[k]);
      data.xbar.col(i + 1) =
          Propagate(X(data.xbar.col(i)), U(data.ubar.col(i)), data.refs[k], data.vx);
    }
    const double speed = X(data.xbar.col(i)).v() + data.refs[k].v;
    data.refs[k + 1] = model_.reference.At(data.refs[k].s + ts * speed);
  }
}

template <class X, class U>
void Mpc<X, U>::SetConstraintRows(MpcData& data) const noexcept {
  const auto [vy_limit, yaw_limit] = Limits(data.vx);
  const LimitOptions& limits = model_.options.limits;
  data.horizon.ClearConstraints();
  for (int f = 0; f < static_cast<int>(model_.families.size()); ++f) {
    const Family family = model_.families[static_cast<std::size_t>(f)];
    for (int i = 1; i <= data.horizon.hp(); ++i) {
      StateRow row;
      double limit = 0.0;
      switch (family) {
        case Family::kLateralVelocity:
        case Family::kYawRate:
          row = LimitRow(family, X(data.xbar.col(i)), data.refs[static_cast<std::size_t>(i)]);
          limit = family == Family::kYawRate ? yaw_limit : vy_limit;
          break;
        case Family::kLateralError:
          row.a(X::kE) = 1.0;
          limit = limits.max_lateral_error;
          break;
        case Family::kHeadingError:
          row.a(X::kPsi) = 1.0;
          limit = limits.max_heading_error;
          break;
        case Family::kSpeedError:
          row.a(X::kV) = 1.0;
          limit = limits.max_speed_error;
          break;
      }
      data.horizon.SetConstraint(f, i, row.a, row.b, limit);
    }
  }
}

template <class X, class U>
const StepResult& Mpc<X, U>::Step(const Measurement& m) noexcept {
  Sample(m, data_, result_);
  return result_;
}

template <class X, class U>
void Mpc<X, U>::Sample(const Measurement& m, MpcData& data, StepResult& res) const noexcept {
  const auto start = std::chrono::steady_clock::now();
  const model::Location loc = model_.reference.Locate(m.body, data.s_prev);
  data.s_prev = loc.projection.s;
  const X x0 = PredictionState(loc);
  data.vx = m.body.vx;
  Horizon& horizon = data.horizon;
  const std::vector<model::ReferencePoint>& refs = data.refs;

  BuildLinearisationPoints(x0, loc.ref, data);
  bool ok = x0.allFinite() && UpdateModel(data);
  if (ok) {
    for (int i = 0; i < horizon.hp(); ++i) {
      data.u_ref.col(i) = NominalDecisionInput(refs[static_cast<std::size_t>(i)]);
    }
    horizon.BuildGradient(x0, data.u_ref, model_.q, model_.r, model_.rho);
    SetConstraintRows(data);
    ok = data.qp.UpdateConstraints(horizon.C());  // false (solver unchanged) if not finite
  }
  qp::QpSummary summary;
  if (ok) {
    summary = data.qp.Solve(horizon.g(), horizon.l(), horizon.u());  // non-finite: a status
  } else {
    summary.status = qp::QpStatus::kNumericalFailure;
  }
  bool fallback = summary.status != qp::QpStatus::kSolved || !data.qp.x().allFinite();
  if (!fallback) {
    data.z = data.qp.x();
  } else if (data.have_prev) {
    // The previous solution shifted by one sample, the last move held.
    const int hc = horizon.hc();
    for (int j = 0; j < hc; ++j)
      data.z.segment<3>(3 * j) = data.z_prev.segment<3>(3 * std::min(j + 1, hc - 1));
    data.z.tail(horizon.families()).setZero();
  } else {
    data.z.setZero();
    for (int j = 0; j < horizon.hc(); ++j) {
      data.z.segment<3>(3 * j) = NominalDecisionInput(refs[static_cast<std::size_t>(j)]);
    }
  }

  if (ok) {
    horizon.Predict(data.z, data.predicted);
    for (std::size_t i = 0; i < static_cast<std::size_t>(horizon.hp()); ++i) {
      data.stations_next(static_cast<Eigen::Index>(i)) = refs[i + 1].s;
    }
  }
  data.have_prev = ok && data.predicted.allFinite() && data.z.allFinite();
  data.z_prev = data.z;

  const U u0 = data.z.head<3>();
  model::Input force = ToForce(u0, loc);
  res.reference_force = model::ReferenceInput(loc.ref, model_.reference.params());
  if (!force.allFinite()) {
    force = res.reference_force.allFinite() ? res.reference_force : model::Input::Zero();
    fallback = true;
  }
  const auto [vy_limit, yaw_limit] = Limits(data.vx);
  res.force = force;
  if constexpr (std::is_same_v<U, model::FlatInput>) {
    res.flat_input = u0;
  } else {
    res.flat_input.setZero();
  }
  res.location = loc;
  res.vx = data.vx;
  res.vy_limit = vy_limit;
  res.yaw_rate_limit = yaw_limit;
  res.qp = summary;
  res.fallback = fallback;
  res.step_time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

template class Mpc<model::FlatState, model::FlatInput>;
template class Mpc<model::State, model::Input>;

// ---------------------------------------------------------------- FMPC

DiscreteAffine<5, 3> FmpcController::BrunovskyModel(double sample_time) noexcept {
  // (23): ė, ψ̃̇ integrate; ë = ν_e, ψ̃̈ = ν_ψ, ṽ̇ = ν_v. Nilpotent, so the ZOH
  // series terminates: A = blkdiag([1 T; 0 1], [1 T; 0 1], 1), B = [T²/2; T] ...
  using model::FlatInput;
  using model::FlatState;
  Matrix5d a = Matrix5d::Zero();
  a(FlatState::kE, FlatState::kDe) = 1.0;
  a(FlatState::kPsi, FlatState::kDpsi) = 1.0;
  Matrix53d b = Matrix53d::Zero();
  b(FlatState::kDe, FlatInput::kDde) = 1.0;
  b(FlatState::kDpsi, FlatInput::kDdpsi) = 1.0;
  b(FlatState::kV, FlatInput::kDv) = 1.0;
  return Discretize<5, 3>(a, b, Vector5d::Zero(), sample_time);
}

FmpcController::FmpcController(const ControllerOptions& options, model::Reference reference,
                               double road_mu)
    : Mpc(options.fmpc.application == FlatApplication::kHeld ? "fmpc_held" : "fmpc", options,
          std::move(reference), road_mu,
          Eigen::Vector3d(options.fmpc.q_e, options.fmpc.q_psi, options.fmpc.q_v),
          Eigen::Vector3d(options.fmpc.r_e, options.fmpc.r_psi, options.fmpc.r_v)),
      brunovsky_(BrunovskyModel(options.horizon.sample_time)) {
  // The prediction model is LTI: condense, build H and factorise it once.
  data_.horizon.SetConstantModel(brunovsky_.A, brunovsky_.B, brunovsky_.d);
  data_.horizon.BuildHessian(model_.q, model_.r);
  data_.qp.SetHessian(data_.horizon.H());
}

model::FlatState FmpcController::PredictionState(const model::Location& loc) const noexcept {
  return loc.states.xp;
}

model::FlatInput FmpcController::NominalDecisionInput(const model::ReferencePoint&) const noexcept {
  return model::FlatInput::Zero();  // ν = 0 follows the feedforward
}

model::FlatState FmpcController::Propagate(const model::FlatState& x, const model::FlatInput& u,
                                           const model::ReferencePoint&, double) const noexcept {
  return brunovsky_.A * x + brunovsky_.B * u;
}

StateRow FmpcController::LimitRow(Family family, const model::FlatState& xbar,
                                  const model::ReferencePoint& ref) const noexcept {
  // γ(x_p) is affine in x_p (exact); v_y = g(x_p) is linearised at x̄.
  const model::FlatRow f = family == Family::kYawRate ? model::YawRateRow(xbar, ref)
                                                      : model::LateralVelocityRow(xbar, ref);
  return {f.gradient, f.value - f.gradient.dot(xbar)};
}

model::Input FmpcController::ToForce(const model::FlatInput& u0,
                                     const model::Location& loc) const noexcept {
  return model::FlatToInput(loc.states.xp, u0, loc.ref, model_.reference.params());
}

void FmpcController::Reset(const Measurement& m) noexcept {
  MpcController::Reset(m);
  s_force_ = model_.reference.LocateGlobal(m.body).projection.s;
}

model::Input FmpcController::Force(const Measurement& m) noexcept {
  if (model_.options.fmpc.application == FlatApplication::kHeld) return result_.force;
  const model::Location loc = model_.reference.Locate(m.body, s_force_);
  s_force_ = loc.projection.s;
  const model::Input u =
      model::FlatToInput(loc.states.xp, result_.flat_input, loc.ref, model_.reference.params());
  return u.allFinite() ? u : result_.force;
}

// ---------------------------------------------------------------- LTV MPC

LtvController::LtvController(const ControllerOptions& options, model::Reference reference,
                             double road_mu)
    : Mpc("ltv", options, std::move(reference), road_mu,
          Eigen::Vector3d(options.ltv.q_e, options.ltv.q_psi, options.ltv.q_v),
          Eigen::Vector3d(options.ltv.r_fx, options.ltv.r_fy, options.ltv.r_mz)) {}

model::State LtvController::PredictionState(const model::Location& loc) const noexcept {
  return loc.states.x;
}

model::Input LtvController::NominalDecisionInput(const model::ReferencePoint& ref) const noexcept {
  return model::ReferenceInput(ref, model_.reference.params());
}

model::State LtvController::Propagate(const model::State& x, const model::Input& u,
                                      const model::ReferencePoint& ref, double vx) const noexcept {
  const double h = model_.options.horizon.sample_time / kRolloutSubsteps;
  const auto& p = model_.reference.params();
  model::State xs = x;
  for (int k = 0; k < kRolloutSubsteps; ++k) {
    const model::State k1 = model::Derivative(xs, u, ref, p, vx);
    const model::State k2 = model::Derivative(xs + 0.5 * h * k1, u, ref, p, vx);
    const model::State k3 = model::Derivative(xs + 0.5 * h * k2, u, ref, p, vx);
    const model::State k4 = model::Derivative(xs + h * k3, u, ref, p, vx);
    xs += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return xs;
}

bool LtvController::UpdateModel(MpcData& data) const noexcept {
  const auto& p = model_.reference.params();
  for (int i = 0; i < data.horizon.hp(); ++i) {
    const auto& ref = data.refs[static_cast<std::size_t>(i)];
    const model::State xb = data.xbar.col(i);
    const model::Input ub = data.ubar.col(i);
    const model::ModelJacobians j = model::Jacobians(xb, ub, ref, p, data.vx);
    // Affine term so that the linear model is exact at the linearisation point.
    const Vector5d c = model::Derivative(xb, ub, ref, p, data.vx) - j.df_dx * xb - j.df_du * ub;
    const auto d = Discretize<5, 3>(j.df_dx, j.df_du, c, model_.options.horizon.sample_time,
                                    model_.options.ltv.discretization);
    data.horizon.SetStepModel(i, d.A, d.B, d.d);
  }
  data.horizon.Condense();
  data.horizon.BuildHessian(model_.q, model_.r);
  return data.qp.UpdateHessian(
      data.horizon.H());  // false (solver unchanged) if not finite/symmetric
}

StateRow LtvController::LimitRow(Family family, const model::State&,
                                 const model::ReferencePoint&) const noexcept {
  StateRow row;
  row.a(family == Family::kYawRate ? model::State::kGamma : model::State::kVy) = 1.0;
  return row;
}

model::Input LtvController::ToForce(const model::Input& u0, const model::Location&) const noexcept {
  return u0;
}

}  // namespace fmpc::control
