#include "fmpc/nmpc/nmpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "fmpc/common/error.hpp"
#include "fmpc/control/common_cost.hpp"
#include "fmpc/control/estimator.hpp"
#include "fmpc/control/factory.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/vehicle/params.hpp"
#include "jet_scalar.hpp"
#include "transcription.hpp"

namespace fmpc::nmpc {

namespace {

using Vector5 = Eigen::Matrix<double, 5, 1>;
using Vector3 = Eigen::Matrix<double, 3, 1>;

}  // namespace

ShootingDerivatives DifferentiateShooting(const model::State& x, const model::Input& u,
                                          const model::ReferencePoint& ref,
                                          const model::ModelParams& params, double sample_time,
                                          const Eigen::Matrix<double, 5, 1>& lambda) {
  using Inner = ceres::Jet<double, 8>;
  using Outer = ceres::Jet<Inner, 8>;
  Eigen::Matrix<Outer, 5, 1> xj;
  Eigen::Matrix<Outer, 3, 1> uj;
  for (int k = 0; k < 5; ++k) xj(k) = Outer(Inner(x(k), k), k);
  for (int k = 0; k < 3; ++k) uj(k) = Outer(Inner(u(k), 5 + k), 5 + k);
  const Eigen::Matrix<Outer, 5, 1> r = ShootingStep<Outer>(xj, uj, ref, params, sample_time);
  ShootingDerivatives d;
  d.weighted_hessian.setZero();
  for (int m = 0; m < 5; ++m) {
    d.value(m) = r(m).a.a;
    d.jacobian.row(m) = r(m).a.v.transpose();
    for (int k = 0; k < 8; ++k) d.weighted_hessian.row(k) += lambda(m) * r(m).v[k].v.transpose();
  }
  return d;
}

Eigen::Matrix<double, 5, 8> ShootingJacobian(const model::State& x, const model::Input& u,
                                             const model::ReferencePoint& ref,
                                             const model::ModelParams& params, double sample_time) {
  using J = ceres::Jet<double, 8>;
  Eigen::Matrix<J, 5, 1> xj;
  Eigen::Matrix<J, 3, 1> uj;
  for (int k = 0; k < 5; ++k) xj(k) = J(x(k), k);
  for (int k = 0; k < 3; ++k) uj(k) = J(u(k), 5 + k);
  const Eigen::Matrix<J, 5, 1> r = ShootingStep<J>(xj, uj, ref, params, sample_time);
  Eigen::Matrix<double, 5, 8> jacobian;
  for (int m = 0; m < 5; ++m) jacobian.row(m) = r(m).v.transpose();
  return jacobian;
}

model::ModelJacobians AutodiffJacobians(const model::State& x, const model::Input& u,
                                        const model::ReferencePoint& ref,
                                        const model::ModelParams& params, const double* vx) {
  using J = ceres::Jet<double, 8>;
  Eigen::Matrix<J, 5, 1> xj;
  Eigen::Matrix<J, 3, 1> uj;
  for (int k = 0; k < 5; ++k) xj(k) = J(x(k), k);
  for (int k = 0; k < 3; ++k) uj(k) = J(u(k), 5 + k);
  const Eigen::Matrix<J, 5, 1> f = vx != nullptr
                                       ? model::DerivativeOf<J>(xj, uj, ref, params, J(*vx))
                                       : model::DerivativeOf<J>(xj, uj, ref, params);
  model::ModelJacobians j;
  for (int m = 0; m < 5; ++m) {
    j.df_dx.row(m) = f(m).v.head<5>().transpose();
    j.df_du.row(m) = f(m).v.tail<3>().transpose();
  }
  return j;
}

// ---------------------------------------------------------------- controller

struct NmpcController::Impl {
  Impl(std::string name_, const control::ControllerOptions& options_, model::Reference reference_,
       double mu_, const control::VehicleCapability& capability_)
      : name(std::move(name_)),
        options(options_),
        reference(std::move(reference_)),
        mu(mu_),
        capability(capability_) {}

  std::string name;
  control::ControllerOptions options;
  model::Reference reference;
  double mu;
  control::VehicleCapability capability;
  std::vector<control::Family> families;
  internal::Problem problem;
  NmpcSolution solution;
  Eigen::VectorXd w;  ///< the last decision vector
  bool have_prev = false;
  double s_prev = 0.0;
  Eigen::Matrix<double, 5, Eigen::Dynamic> predicted;
  Eigen::VectorXd stations;
  // The offset-free estimator (controller.offset_free; the LTV MPC's design,
  // control::OffsetFreeGain, on the residual of Φ): L, the bound on |d̂|, and
  // the last measured state, its reference, the move applied and its time.
  Eigen::Matrix<double, 3, 5> gain = Eigen::Matrix<double, 3, 5>::Zero();
  Vector3 d_max = Vector3::Zero();
  Vector5 y_prev = Vector5::Zero();
  model::ReferencePoint ref_prev;
  Vector3 u_prev = Vector3::Zero();
  double t_prev = 0.0;
  bool have_y_prev = false;

  void WarmStart(const model::Location& loc, Eigen::VectorXd& w0);
  void UpdateDisturbance(const control::Measurement& m, const model::Location& loc);
  void SetRows(double vx, const Eigen::VectorXd& w0);
  void Solve(const control::Measurement& m, control::StepResult& res);
};

// The warm start and the stations along it: the previous solution shifted
// one sample (its last move held, its last state advanced by Φ), or a
// roll-out under u* from the measured state.
void NmpcController::Impl::WarmStart(const model::Location& loc, Eigen::VectorXd& w0) {
  internal::Problem& p = problem;
  const double ts = p.sample_time;
  const model::ModelParams& params = reference.params();
  w0 = Eigen::VectorXd::Zero(p.num_variables());
  p.x0 = loc.states.x;
  p.refs[0] = loc.ref;
  Vector5 x = p.x0;
  for (int i = 0; i < p.hp; ++i) {
    const model::ReferencePoint& ref = p.refs[static_cast<std::size_t>(i)];
    p.u_ref.col(i) = model::ReferenceInput(ref, params) - p.d_hat;
    const int j = p.Block(i);
    if (i == j) {
      w0.segment<3>(p.U(j)) = have_prev ? Vector3(w.segment<3>(p.U(std::min(j + 1, p.hc - 1))))
                                        : Vector3(p.u_ref.col(i));
    }
    Vector5 next;
    if (have_prev && i + 1 < p.hp) {
      next = w.segment<5>(p.X(i + 2));
    } else {
      const Vector3 u = w0.segment<3>(p.U(j)) + p.d_hat;
      const Vector5 from = have_prev ? Vector5(w.segment<5>(p.X(p.hp))) : x;
      next = ShootingStep<double>(from, u, have_prev ? p.refs[static_cast<std::size_t>(i)] : ref,
                                  params, ts);
    }
    if (!next.allFinite()) next = x;
    w0.segment<5>(p.X(i + 1)) = next;
    p.refs[static_cast<std::size_t>(i) + 1] =
        reference.At(ref.s + ts * (x(model::State::kV) + ref.v));
    x = next;
  }
}

// d̂ ← d̂ + L (y − Φ(y_prev, u_prev + d̂)) when the last measurement is one
// sample old and the curvature does not jump between them (the LTV MPC's
// estimator with its residual taken on Φ), bounded per channel; then the
// measurement becomes y_prev.
void NmpcController::Impl::UpdateDisturbance(const control::Measurement& m,
                                             const model::Location& loc) {
  internal::Problem& p = problem;
  const double ts = p.sample_time;
  if (options.offset_free && have_y_prev && std::abs(m.t - t_prev - ts) < 1e-6 * ts &&
      !control::CurvatureJumps(ref_prev, loc.ref)) {
    const Vector5 expected =
        ShootingStep<double>(y_prev, Vector3(u_prev + p.d_hat), ref_prev, reference.params(), ts);
    const Vector5 residual = Vector5(loc.states.x) - expected;
    if (residual.allFinite()) {
      p.d_hat = (p.d_hat + gain * residual).cwiseMax(-d_max).cwiseMin(d_max);
    }
  }
  y_prev = loc.states.x;
  ref_prev = loc.ref;
  t_prev = m.t;
  have_y_prev = true;
}

// The soft families (the LTV MPC's, control::EnabledFamilies) and the force
// limits (the LTV MPC's rows on the tyre forces, force_limits.hpp).
void NmpcController::Impl::SetRows(double vx, const Eigen::VectorXd& w0) {
  internal::Problem& p = problem;
  const control::LimitOptions& limits = options.limits;
  const auto [vy_limit, yaw_limit] = control::RowLimits(limits, mu, vx);  // backed off
  const geometry::Corridor& corridor = reference.path().corridor();
  for (std::size_t f = 0; f < families.size(); ++f) {
    internal::SoftFamily& fam = p.families[f];
    for (int i = 1; i <= p.hp; ++i) {
      const auto k = static_cast<std::size_t>(i - 1);
      double lim = 0.0;
      switch (families[f]) {
        case control::Family::kLateralVelocity:
          fam.state = model::State::kVy, lim = vy_limit;
          break;
        case control::Family::kYawRate:
          fam.state = model::State::kGamma, lim = yaw_limit;
          break;
        case control::Family::kLateralError:
          fam.state = model::State::kE, lim = limits.max_lateral_error;
          break;
        case control::Family::kHeadingError:
          fam.state = model::State::kPsi, lim = limits.max_heading_error;
          break;
        case control::Family::kSpeedError:
          fam.state = model::State::kV, lim = limits.max_speed_error;
          break;
        case control::Family::kCorridor: {
          fam.state = model::State::kE;
          const double s = reference.path().Wrap(p.refs[k + 1].s);
          fam.hi[k] = std::max(corridor.width_left(s) - capability.half_width, 0.0);
          fam.lo[k] = std::min(capability.half_width - corridor.width_right(s), 0.0);
          continue;
        }
      }
      fam.lo[k] = -lim;
      fam.hi[k] = lim;
    }
  }
  p.input_rows.clear();
  if (!limits.forces) return;
  const model::ModelParams& params = reference.params();
  const Eigen::Matrix<double, Eigen::Dynamic, 2> normals =
      control::PolygonNormals(limits.polygon_sides);
  const double side =
      mu * params.mass * vehicle::kGravity * std::cos(std::numbers::pi / limits.polygon_sides);
  const double mz_max = mu * capability.yaw_moment_per_mu;
  for (int j = 0; j < p.hc; ++j) {
    const Vector5 xj = j == 0 ? Vector5(p.x0) : Vector5(w0.segment<5>(p.X(j)));
    const double speed = xj(model::State::kV) + p.refs[static_cast<std::size_t>(j)].v;
    const double fres = options.resistance_feedforward ? capability.Resistance(speed) : 0.0;
    for (Eigen::Index q = 0; q < normals.rows(); ++q) {
      const double offset = normals(q, 0) * fres;
      p.input_rows.push_back(
          {j, {normals(q, 0), normals(q, 1), 0.0}, -side - offset, side - offset});
    }
    p.input_rows.push_back({j, {0.0, 0.0, 1.0}, -mz_max, mz_max});
    p.input_rows.push_back({j,
                            {1.0, 0.0, 0.0},
                            -capability.brake_force_max - fres,
                            capability.DriveForce(speed) - fres});
  }
}

void NmpcController::Impl::Solve(const control::Measurement& m, control::StepResult& res) {
  const model::Location loc = reference.Locate(m.body, s_prev);
  s_prev = loc.projection.s;
  internal::Problem& p = problem;
  Eigen::VectorXd w0;
  UpdateDisturbance(m, loc);
  WarmStart(loc, w0);
  SetRows(m.body.vx, w0);
  // Slacks start at the violation of the warm start (feasible rows).
  for (std::size_t f = 0; f < p.families.size(); ++f) {
    double xi = 0.0;
    for (int i = 1; i <= p.hp; ++i) {
      const double g = w0(p.X(i) + p.families[f].state);
      const auto k = static_cast<std::size_t>(i - 1);
      xi = std::max({xi, p.families[f].lo[k] - g, g - p.families[f].hi[k]});
    }
    w0(p.Slack(static_cast<int>(f))) = xi;
  }
  const internal::SolveOutcome out = internal::Solve(p, w0);
  const bool fallback = !out.converged;
  w = fallback ? w0 : out.w;
  have_prev = w.allFinite();
  if (!have_prev) w = w0;

  solution.states.col(0) = p.x0;
  for (int i = 1; i <= p.hp; ++i) solution.states.col(i) = w.segment<5>(p.X(i));
  for (int j = 0; j < p.hc; ++j) solution.inputs.col(j) = w.segment<3>(p.U(j));
  for (std::size_t f = 0; f < p.families.size(); ++f) {
    solution.slacks(static_cast<Eigen::Index>(f)) = w(p.Slack(static_cast<int>(f)));
  }
  solution.refs = p.refs;
  solution.u_ref = p.u_ref;
  solution.objective = internal::Objective(p, w);
  solution.iterations = out.iterations;
  solution.converged = out.converged;
  predicted = solution.states.rightCols(p.hp);
  for (int i = 0; i < p.hp; ++i) stations(i) = p.refs[static_cast<std::size_t>(i) + 1].s;

  model::Input force = solution.inputs.col(0);
  res.reference_force = model::ReferenceInput(loc.ref, reference.params());
  if (!force.allFinite()) force = res.reference_force;
  res.model_force = force;
  res.disturbance = p.d_hat;
  u_prev = force;
  if (options.resistance_feedforward) force.fx() += capability.Resistance(m.body.vx);
  const auto [vy_limit, yaw_limit] = control::SoftLimits(options.limits, mu, m.body.vx);
  res.force = force;
  res.flat_input.setZero();
  res.location = loc;
  res.vx = m.body.vx;
  res.vy_limit = vy_limit;
  res.yaw_rate_limit = yaw_limit;
  res.qp = qp::QpSummary{};
  res.qp.status = out.converged                      ? qp::QpStatus::kSolved
                  : out.iterations >= kMaxIterations ? qp::QpStatus::kMaxIterations
                                                     : qp::QpStatus::kNumericalFailure;
  res.qp.iterations = out.iterations;
  res.qp.objective = solution.objective;
  res.fallback = fallback;
}

NmpcController::NmpcController(const control::ControllerOptions& options,
                               const model::Reference& reference, double road_mu,
                               const control::VehicleCapability& capability, std::string name)
    : impl_(std::make_unique<Impl>(std::move(name), options, reference, road_mu, capability)) {
  CheckOptions(options);
  if (!(road_mu > 0.0) || !std::isfinite(road_mu)) {
    ThrowInputError({"", 0, "road.mu"}, "a positive friction coefficient", NumberText(road_mu));
  }
  Impl& d = *impl_;
  d.families = control::EnabledFamilies(options, reference);
  const model::ModelParams& params = reference.params();
  const Eigen::Vector3d scale(params.mass, params.mass, params.yaw_inertia);
  d.gain = control::OffsetFreeGain(
      options, control::LtvController::DesignModel(options, reference).B, scale);
  d.d_max = control::kMaxDisturbance * scale;
  internal::Problem& p = d.problem;
  p.hp = options.horizon.prediction_steps;
  p.hc = options.horizon.control_steps;
  p.sample_time = options.horizon.sample_time;
  p.input_cost_prediction = options.horizon.input_cost == control::InputCostHorizon::kPrediction;
  p.params = reference.params();
  p.weights = control::CommonWeights(options);
  p.refs.resize(static_cast<std::size_t>(p.hp) + 1);
  p.u_ref = Eigen::Matrix3Xd::Zero(3, p.hp);
  p.families.resize(d.families.size());
  for (internal::SoftFamily& f : p.families) {
    f.lo.assign(static_cast<std::size_t>(p.hp), 0.0);
    f.hi.assign(static_cast<std::size_t>(p.hp), 0.0);
  }
  d.w = Eigen::VectorXd::Zero(p.num_variables());
  d.solution.states = Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, p.hp + 1);
  d.solution.inputs = Eigen::Matrix3Xd::Zero(3, p.hc);
  d.solution.slacks = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(d.families.size()));
  d.predicted = Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, p.hp);
  d.stations = Eigen::VectorXd::Zero(p.hp);
}

NmpcController::~NmpcController() = default;

std::string_view NmpcController::name() const noexcept { return impl_->name; }

void NmpcController::Reset(const control::Measurement& m) noexcept {
  result_ = control::StepResult{};
  impl_->have_prev = false;
  impl_->have_y_prev = false;
  impl_->problem.d_hat.setZero();
  impl_->s_prev = impl_->reference.LocateGlobal(m.body).projection.s;
}

const control::StepResult& NmpcController::Step(const control::Measurement& m) noexcept {
  const auto start = std::chrono::steady_clock::now();
  try {
    impl_->Solve(m, result_);
  } catch (...) {  // bad_alloc inside the solve: the last force stays
    result_.fallback = true;
    result_.qp.status = qp::QpStatus::kNumericalFailure;
    impl_->have_prev = false;
  }
  result_.step_time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  result_.qp.solve_time_us = result_.step_time_us;
  return result_;
}

const Eigen::Matrix<double, 5, Eigen::Dynamic>& NmpcController::predicted() const noexcept {
  return impl_->predicted;
}

const Eigen::VectorXd& NmpcController::predicted_stations() const noexcept {
  return impl_->stations;
}

const NmpcSolution& NmpcController::solution() const noexcept { return impl_->solution; }

namespace {

std::unique_ptr<control::Controller> MakeNmpc(const char* name,
                                              const control::ControllerOptions& options,
                                              const model::Reference& reference, double road_mu,
                                              const control::VehicleCapability& capability) {
  return std::make_unique<NmpcController>(options, reference, road_mu, capability, name);
}

}  // namespace

void RegisterNmpc() { control::RegisterController({"nmpc", "NMPC (IPOPT reference)", &MakeNmpc}); }

}  // namespace fmpc::nmpc
