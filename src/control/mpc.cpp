#include "fmpc/control/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <type_traits>

#include "fmpc/common/demand.hpp"
#include "fmpc/common/error.hpp"
#include "fmpc/control/estimator.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "fmpc/vehicle/params.hpp"

namespace fmpc::control {

namespace {

constexpr int kRolloutSubsteps = 4;  // RK4 substeps per sample in the LTV cold-start roll-out

// The options after the same checks a scenario file gets (ranges, Validate).
const ControllerOptions& Checked(const ControllerOptions& options) {
  CheckOptions(options);
  return options;
}

bool RateLimited(const LimitOptions& limits) {
  return limits.forces && (limits.force_rate > 0 || limits.moment_rate > 0);
}

MpcModel MakeModel(std::string name, const ControllerOptions& options, model::Reference reference,
                   double road_mu, const VehicleCapability& capability, int force_steps,
                   const Eigen::Vector3d& q, const Eigen::Vector3d& r, const Matrix53d& dist_b,
                   const Eigen::Vector3d& dist_scale, const Eigen::Vector3d& lag_tau) {
  const ControllerOptions& checked = Checked(options);
  const LimitOptions& limits = checked.limits;
  std::vector<Family> families = EnabledFamilies(checked, reference);
  const auto n = static_cast<Eigen::Index>(families.size());
  const int hc = checked.horizon.control_steps;
  const int steps = limits.forces ? force_steps : 0;
  HorizonLayout layout{static_cast<int>(n), RateLimited(limits) ? 3 * hc : 0,
                       steps * (limits.polygon_sides / 2 + 2)};
  Eigen::VectorXd rho(layout.slacks());
  rho.head(n).setConstant(limits.slack_penalty);
  if (layout.rate_rows > 0) rho(n) = limits.rate_penalty;
  const double ts = checked.horizon.sample_time;
  const Eigen::Matrix<double, 3, 5> gain = OffsetFreeGain(checked, dist_b, dist_scale);
  return {
      std::move(name),
      checked,
      std::move(reference),
      road_mu,
      capability,
      std::move(families),
      steps,
      layout,
      q,
      r,
      std::move(rho),
      PolygonNormals(limits.polygon_sides),
      gain,
      kMaxDisturbance * dist_scale,
      checked.lag_model,
      lag_tau,
      checked.lag_model ? Eigen::Vector3d((-ts / lag_tau.array()).exp()) : Eigen::Vector3d::Zero(),
      checked.StageWiseHessian()};
}

template <class X>
model::Location LocationOf(const X& x, const model::ReferencePoint& ref) {
  model::Location loc;
  loc.projection.s = ref.s;
  loc.projection.e = x.e();
  loc.ref = ref;
  if constexpr (std::is_same_v<X, model::FlatState>) {
    loc.states.xp = x;
    loc.states.x = model::FlatToState(x, ref);
  } else {
    loc.states.x = x;
    loc.states.xp = model::StateToFlat(x, ref);
  }
  return loc;
}

// One sample of ẋ = A_c x + B_c a + c with the delivered input a lagging the
// command u, τ ȧ + a = u, per channel: the 8-state model [x; a] discretised
// (ZOH of u), split into x⁺ = A x + B0 u + B1 a + d and a⁺ = diag(α) a + ….
struct LaggedStep {
  Matrix5d a;
  Matrix53d b0, b1;
  Vector5d d;
};
LaggedStep Lagged(const Matrix5d& ac, const Matrix53d& bc, const Vector5d& c,
                  const Eigen::Vector3d& tau, double ts, Discretization method) {
  Eigen::Matrix<double, 8, 8> a8 = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 3> b8 = Eigen::Matrix<double, 8, 3>::Zero();
  Eigen::Matrix<double, 8, 1> c8 = Eigen::Matrix<double, 8, 1>::Zero();
  a8.topLeftCorner<5, 5>() = ac;
  a8.topRightCorner<5, 3>() = bc;
  a8.bottomRightCorner<3, 3>() = (-tau.cwiseInverse()).asDiagonal();
  b8.bottomRows<3>() = tau.cwiseInverse().asDiagonal();
  c8.head<5>() = c;
  const auto d = Discretize<8, 3>(a8, b8, c8, ts, method);
  return {d.A.topLeftCorner<5, 5>(), d.B.topRows<5>(), d.A.topRightCorner<5, 3>(), d.d.head<5>()};
}

}  // namespace

// ---------------------------------------------------------------- shared

std::vector<Family> EnabledFamilies(const ControllerOptions& options,
                                    const model::Reference& reference) {
  const LimitOptions& limits = options.limits;
  std::vector<Family> families;
  if (limits.lateral_velocity) families.push_back(Family::kLateralVelocity);
  if (limits.yaw_rate) families.push_back(Family::kYawRate);
  if (limits.max_lateral_error > 0) families.push_back(Family::kLateralError);
  if (limits.max_heading_error > 0) families.push_back(Family::kHeadingError);
  if (limits.max_speed_error > 0) families.push_back(Family::kSpeedError);
  if (limits.corridor && reference.path().corridor().bounded()) {
    families.push_back(Family::kCorridor);
  }
  return families;
}

Eigen::Vector3d MpcController::LagStep(const Eigen::Vector3d& lag,
                                       const Eigen::Vector3d& command) const noexcept {
  if (!model_.lag) return command;
  return model_.lag_alpha.cwiseProduct(lag) +
         (Eigen::Vector3d::Ones() - model_.lag_alpha).cwiseProduct(command);
}

model::Input FeedforwardLead(const model::Reference& reference, const model::ReferencePoint& ref,
                             const Eigen::Vector3d& tau) noexcept {
  const model::ModelParams& p = reference.params();
  const model::Input now = model::ReferenceInput(ref, p);
  const double v = std::max(ref.v, 0.0);
  model::Input lead;
  for (int k = 0; k < 3; ++k) {
    lead(k) = model::ReferenceInput(reference.At(ref.s + v * tau(k)), p)(k) - now(k);
  }
  return lead.allFinite() ? lead : model::Input::Zero();
}

model::Input MpcController::WithLead(const model::Input& force, const model::ReferencePoint& ref,
                                     double v) const noexcept {
  if (!model_.options.feedforward_lead) return force;
  const LagOptions& lag = model_.options.lag;
  const model::Input lead =
      control::FeedforwardLead(model_.reference, ref, Eigen::Vector3d(lag.fx, lag.fy, lag.mz));
  if (!model_.options.limits.forces) return force + lead;
  // The largest λ ∈ [0, 1] keeping every limit row a + λ·da within [lo, hi].
  double lambda = 1.0;
  auto keep = [&lambda](double a, double da, double lo, double hi) {
    if (a + da >= lo && a + da <= hi) return;
    if (a < lo || a > hi) {
      if ((a < lo) == (da < 0.0)) lambda = 0.0;  // out already, the lead pushes further
      return;
    }
    lambda = std::min(lambda, ((da > 0.0 ? hi : lo) - a) / da);
  };
  const VehicleCapability& cap = model_.capability;
  const double radius = model_.mu * model_.reference.params().mass * vehicle::kGravity;
  const double side = radius * std::cos(std::numbers::pi / model_.options.limits.polygon_sides);
  for (Eigen::Index q = 0; q < model_.polygon.rows(); ++q) {
    const double c = model_.polygon(q, 0), s = model_.polygon(q, 1);
    keep(c * force(0) + s * force(1), c * lead(0) + s * lead(1), -side, side);
  }
  const double mz_max = model_.mu * cap.yaw_moment_per_mu;
  keep(force(2), lead(2), -mz_max, mz_max);
  keep(force(0), lead(0), -cap.brake_force_max, cap.DriveForce(v));
  return force + lambda * lead;
}

void LimitOptions::Validate() const {
  if (polygon_sides % 2 != 0) {
    ThrowInputError({"", 0, "polygon_sides"}, "an even number of sides",
                    std::to_string(polygon_sides));
  }
}

void ControllerOptions::Validate() const {
  const bool applies = StageWiseApplies(horizon.control_steps, horizon.prediction_steps, lag_model);
  if (hessian_factor == HessianFactorization::kRiccati && !applies) {
    ThrowInputError({"", 0, "hessian_factor"},
                    "auto or dense unless horizon.control_steps = horizon.prediction_steps and "
                    "lag_model is off (riccati factorises stage by stage)",
                    "riccati");
  }
}

bool ControllerOptions::StageWiseHessian() const noexcept {
  const int hc = horizon.control_steps;
  const bool applies = StageWiseApplies(hc, horizon.prediction_steps, lag_model);
  switch (hessian_factor) {
    case HessianFactorization::kDense:
      return false;
    case HessianFactorization::kRiccati:
      return applies;
    case HessianFactorization::kAuto:
      break;
  }
  return applies && hc >= kStageWiseMinSteps;
}

bool MpcController::FactorHessian(MpcData& data) const noexcept {
  Horizon& h = data.horizon;
  if (model_.stage_wise) {
    h.BuildHessianFactored(model_.q, model_.r);
    return data.qp.UpdateHessianFactored(h.H(), h.Factor(), h.InverseFactor());
  }
  h.BuildHessian(model_.q, model_.r);
  return data.qp.UpdateHessian(h.H());  // false (solver unchanged) if not finite/symmetric
}

ControllerOptions PaperOptions(ControllerOptions options) noexcept {
  options.offset_free = false;
  options.resistance_feedforward = false;
  options.delay_compensation = false;
  options.lag_model = false;
  options.feedforward_lead = false;
  options.shifted_warm_start = false;
  options.limits.margin = 0.0;
  options.limits.forces = false;
  options.limits.corridor = false;
  return options;
}

std::array<double, 2> SoftLimits(const LimitOptions& limits, double mu, double vx) noexcept {
  const double v = std::max(std::abs(vx), limits.min_speed);
  const double mug = mu * vehicle::kGravity;
  return {limits.vy_factor * v * mug, limits.yaw_rate_factor * mug / v};
}

std::array<double, 2> RowLimits(const LimitOptions& limits, double mu, double vx) noexcept {
  const auto [vy, yaw] = SoftLimits(limits, mu, vx);
  return {(1.0 - limits.margin) * vy, (1.0 - limits.margin) * yaw};
}

MpcData::MpcData(const MpcModel& model, TrackedRows tracked)
    : horizon(model.options.horizon, tracked, model.layout),
      qp(horizon.num_variables(), horizon.num_rows(), model.options.qp),
      xbar(Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, horizon.hp() + 1)),
      ubar(Eigen::Matrix3Xd::Zero(3, horizon.hp())),
      refs(static_cast<std::size_t>(horizon.hp() + 1)),
      u_ref(Eigen::Matrix3Xd::Zero(3, horizon.hp())),
      z(Eigen::VectorXd::Zero(horizon.num_variables())),
      z_prev(Eigen::VectorXd::Zero(horizon.num_variables())),
      predicted(Eigen::Matrix<double, 5, Eigen::Dynamic>::Zero(5, horizon.hp())),
      stations_next(Eigen::VectorXd::Zero(horizon.hp())),
      force_maps(static_cast<std::size_t>(model.force_steps)),
      shifted_active(static_cast<std::size_t>(horizon.num_rows()), 0) {
  Reset();
}

void MpcData::Reset() {
  have_prev = false;
  z_prev.setZero();
  qp.ResetWarmStart();
  d_hat.setZero();
  history = InputHistory{};
  have_y_prev = false;
  have_sample = false;
}

MpcController::MpcController(std::string name, const ControllerOptions& options,
                             model::Reference reference, double road_mu,
                             const VehicleCapability& capability, TrackedRows tracked,
                             int force_steps, const Eigen::Vector3d& q, const Eigen::Vector3d& r,
                             const Matrix53d& disturbance_b,
                             const Eigen::Vector3d& disturbance_scale,
                             const Eigen::Vector3d& lag_tau)
    : model_(MakeModel(std::move(name), options, std::move(reference), road_mu, capability,
                       force_steps, q, r, disturbance_b, disturbance_scale, lag_tau)),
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
  result_.disturbance.setZero();
  result_.fallback = false;
  result_.qp = qp::QpSummary{};
  data_.Reset();
  data_.s_prev = model_.reference.LocateGlobal(m.body).projection.s;
}

template <class X, class U>
void Mpc<X, U>::Reset(const Measurement& m) noexcept {
  MpcController::Reset(m);
  // The input applied and delivered before the start: the one that keeps the
  // reference (what delay compensation and the estimator read before the
  // first samples' own inputs fill the history).
  data_.history = InputHistory::Held(NominalDecisionInput(model_.reference.At(data_.s_prev)));
}

template <class X, class U>
Mpc<X, U>::Mpc(std::string name, const ControllerOptions& options, model::Reference reference,
               double road_mu, const VehicleCapability& capability, int force_steps,
               const Eigen::Vector3d& q, const Eigen::Vector3d& r, const Matrix53d& disturbance_b,
               const Eigen::Vector3d& disturbance_scale, const Eigen::Vector3d& lag_tau)
    : MpcController(std::move(name), options, std::move(reference), road_mu, capability,
                    TrackedRows::Of<X>(), force_steps, q, r, disturbance_b, disturbance_scale,
                    lag_tau) {
  if (model_.lag) data_.horizon.SetLag(model_.lag_alpha);
}

template <class X, class U>
PredictionSpace Mpc<X, U>::prediction_space() const noexcept {
  return std::is_same_v<X, model::FlatState> ? PredictionSpace::kFlat : PredictionSpace::kTracking;
}

template <class X, class U>
bool Mpc<X, U>::PlannedForces(Eigen::Matrix3Xd& forces) const {
  const int hp = data_.horizon.hp();
  forces.resize(3, hp);
  for (int i = 0; i < hp; ++i) {
    // The step's prediction state: x_0, then the applied solution's x_i.
    const X x(i == 0 ? Vector5d(data_.xbar.col(0)) : Vector5d(data_.predicted.col(i - 1)));
    const ForceMap fm = ForceMapAt(x, data_.refs[static_cast<std::size_t>(i)]);
    forces.col(i) = fm.w * data_.z.segment<3>(3 * data_.horizon.Block(i)) + fm.n;
  }
  return data_.have_prev;
}

template <class X, class U>
void Mpc<X, U>::UpdateDisturbance(const Measurement& m, const X& y,
                                  const model::ReferencePoint& ref, int delay,
                                  MpcData& data) const noexcept {
  const double ts = model_.options.horizon.sample_time;
  // One sample between the two measurements: the residual of the input that
  // acted between them (decided `delay` samples before the last one). Not
  // over a jump of the reference's curvature: both predictions assume a
  // reference whose κ is differentiable (the flat map (15)-(17) reads κ',
  // the LTV MPC holds κ over the sample), so the residual there is an
  // artefact of the coordinates, not a disturbance (docs/theory.md §10.1).
  if (data.have_y_prev && std::abs(m.t - data.t_prev - ts) < 1e-6 * ts &&
      !CurvatureJumps(data.ref_prev, ref)) {
    const auto k = static_cast<std::size_t>(delay);
    const AppliedInput in{data.history.applied[k], data.history.lag_applied[k], data.d_hat};
    const X predicted = Propagate(X(data.y_prev), in, data.ref_prev, data.vx_prev);
    const Vector5d residual = y - predicted;
    if (residual.allFinite()) {
      data.d_hat += model_.disturbance_gain * residual;
      data.d_hat = data.d_hat.cwiseMax(-model_.disturbance_max).cwiseMin(model_.disturbance_max);
    }
  }
  data.y_prev = y;
  data.ref_prev = ref;
  data.vx_prev = m.body.vx;
  data.t_prev = m.t;
  data.have_y_prev = true;
}

template <class X, class U>
model::Location Mpc<X, U>::Present(const model::Location& loc, int delay,
                                   const MpcData& data) const noexcept {
  const double ts = model_.options.horizon.sample_time;
  X x = PredictionState(loc);
  model::ReferencePoint ref = loc.ref;
  for (int j = delay - 1; j >= 0; --j) {
    const auto k = static_cast<std::size_t>(j);
    const double s_next = ref.s + ts * (x.v() + ref.v);
    x = Propagate(x, {data.history.applied[k], data.history.lag_applied[k], data.d_hat}, ref,
                  data.vx);
    ref = model_.reference.At(s_next);
  }
  return LocationOf(x, ref);
}

template <class X, class U>
void Mpc<X, U>::BuildLinearisationPoints(const X& x0, const model::ReferencePoint& r0, int shift,
                                         MpcData& data) const noexcept {
  const int hp = data.horizon.hp();
  const double ts = model_.options.horizon.sample_time;
  data.xbar.col(0) = x0;
  data.refs[0] = r0;
  Eigen::Vector3d lag = data.history.lag_state;
  for (int i = 0; i < hp; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (data.have_prev && !RealTimeIteration()) {
      // The previous prediction shifted by one sample: its x_{i+1} is now x_i.
      data.ubar.col(i) = data.z_prev.segment<3>(3 * data.horizon.Block(std::min(i + 1, hp - 1)));
      data.xbar.col(i + 1) = data.predicted.col(std::min(i + 1, hp - 1));
    } else {
      // The roll-out of the previous inputs, shifted (none: the nominal ones).
      data.ubar.col(i) = data.have_prev
                             ? Eigen::Vector3d(data.z_prev.segment<3>(
                                   3 * data.horizon.Block(std::min(i + shift, hp - 1))))
                             : Eigen::Vector3d(NominalDecisionInput(data.refs[k]) - data.d_hat);
      const AppliedInput in{data.ubar.col(i), lag, data.d_hat};
      data.xbar.col(i + 1) = Propagate(X(data.xbar.col(i)), in, data.refs[k], data.vx);
      lag = LagStep(lag, in.command);
    }
    const double speed = X(data.xbar.col(i)).v() + data.refs[k].v;
    data.refs[k + 1] = model_.reference.At(data.refs[k].s + ts * speed);
  }
}

template <class X, class U>
bool Mpc<X, U>::RealTimeIteration() const noexcept {
  if constexpr (std::is_same_v<X, model::State>) {
    return model_.options.ltv.linearisation == LtvLinearisation::kRealTimeIteration;
  } else {
    return false;
  }
}

template <class X, class U>
bool Mpc<X, U>::StartSample(const Measurement& m, MpcData& data) const noexcept {
  const bool repeat =
      RealTimeIteration() && data.have_sample && m.t == data.t_sample && m.age == data.age_sample;
  if (repeat) {
    data.history = data.sample_start;
  } else {
    data.sample_start = data.history;
  }
  data.t_sample = m.t;
  data.age_sample = m.age;
  data.have_sample = true;
  return repeat;
}

template <class X, class U>
void Mpc<X, U>::RecordApplied(const U& u0, const model::Input& force,
                              MpcData& data) const noexcept {
  InputHistory& h = data.history;
  for (std::size_t j = h.applied.size() - 1; j > 0; --j) {
    h.applied[j] = h.applied[j - 1];
    h.lag_applied[j] = h.lag_applied[j - 1];
  }
  h.applied[0] = u0;
  h.lag_applied[0] = h.lag_state;
  h.lag_state = LagStep(h.lag_state, u0);
  h.force_prev = force;
  h.have_force_prev = true;
}

template <class X, class U>
void Mpc<X, U>::SetConstraintRows(MpcData& data) const noexcept {
  const LimitOptions& limits = model_.options.limits;
  const auto [vy_limit, yaw_limit] = RowLimits(limits, model_.mu, data.vx);
  const geometry::Corridor& corridor = model_.reference.path().corridor();
  const double half_width = model_.capability.half_width;
  data.horizon.ClearConstraints();
  // Step by step, every family at a step in turn: their rows a·Γ_i read the
  // same Γ_i, which the second one then finds in cache.
  for (int i = 1; i <= data.horizon.hp(); ++i) {
    const model::ReferencePoint& ref = data.refs[static_cast<std::size_t>(i)];
    for (int f = 0; f < static_cast<int>(model_.families.size()); ++f) {
      const Family family = model_.families[static_cast<std::size_t>(f)];
      StateRow row;
      double limit = 0.0;
      switch (family) {
        case Family::kLateralVelocity:
        case Family::kYawRate:
          row = LimitRow(family, X(data.xbar.col(i)), ref);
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
        case Family::kCorridor: {
          row.a(X::kE) = 1.0;
          const double s = model_.reference.path().Wrap(ref.s);
          const double hi = std::max(corridor.width_left(s) - half_width, 0.0);
          const double lo = std::min(half_width - corridor.width_right(s), 0.0);
          data.horizon.SetConstraint(f, i, row.a, row.b, lo, hi);
          continue;
        }
      }
      data.horizon.SetConstraint(f, i, row.a, row.b, -limit, limit);
    }
  }
  SetForceRows(data);
}

template <class X, class U>
void Mpc<X, U>::ShiftWarmStart(MpcData& data) const noexcept {
  const ControllerOptions& o = model_.options;
  if (!o.shifted_warm_start || !o.qp.warm_start || data.horizon.hc() < 2 || !data.have_prev) {
    return;
  }
  const int per_step = model_.force_steps > 0 ? model_.layout.input_rows / model_.force_steps : 0;
  data.horizon.ShiftActiveSet(data.qp.active_set(), per_step, data.shifted_active);
  data.qp.WarmStart(data.shifted_active);  // valid sides and size: does not throw
}

template <class X, class U>
bool Mpc<X, U>::SendConstraints(MpcData& data) const noexcept {
  Horizon& h = data.horizon;
  h.FinishConstraints();
  // Only the changed rows (the FMPC: those that depend on the state or the
  // reference; all of them after a new model), each a contiguous column of
  // Cᵀ. The Horizon checked every row it wrote: a non-finite one sends
  // nothing and leaves the solver unchanged. (UpdateConstraintRow checks
  // again; were it to refuse a row, the next step sends every row.) Every
  // row whole after a new model, else a changed row's head only (RowHead:
  // the solver holds the rest from that whole send; a state pair's two rows
  // read one head).
  bool ok = h.RowsFinite();
  if (ok) {
    const Eigen::MatrixXd& ct = h.CT();
    if (h.AllRowsChanged()) {
      for (int row = 0; row < ct.cols(); ++row) {
        ok = data.qp.UpdateConstraintRow(row, ct.col(row)) && ok;
      }
    } else {
      for (int row : h.ChangedRows()) {
        ok = data.qp.UpdateConstraintRowHead(row, h.RowHead(row)) && ok;
      }
    }
  }
  h.AcknowledgeRows(ok);
  return ok;
}

template <class X, class U>
void Mpc<X, U>::SetForceRows(MpcData& data) const noexcept {
  if (model_.force_steps == 0) return;
  const LimitOptions& limits = model_.options.limits;
  const VehicleCapability& cap = model_.capability;
  const model::ModelParams& p = model_.reference.params();
  const double radius = model_.mu * p.mass * vehicle::kGravity;
  const double side = radius * std::cos(std::numbers::pi / limits.polygon_sides);
  const double mz_max = model_.mu * cap.yaw_moment_per_mu;
  Horizon& h = data.horizon;
  int k = 0;
  for (int i = 0; i < model_.force_steps; ++i) {
    const auto step = static_cast<std::size_t>(i);
    const X xb(data.xbar.col(i));
    ForceMap& fm = data.force_maps[step];
    fm = ForceMapAt(xb, data.refs[step]);
    const double speed = xb.v() + data.refs[step].v;
    // Tyre force = net force + the resistance feedforward.
    const double fres = model_.options.resistance_feedforward ? cap.Resistance(speed) : 0.0;
    const Eigen::Vector3d n{fm.n(0) + fres, fm.n(1), fm.n(2)};
    const int b = h.Block(i);
    for (Eigen::Index q = 0; q < model_.polygon.rows(); ++q) {
      const Eigen::RowVector3d w =
          model_.polygon(q, 0) * fm.w.row(0) + model_.polygon(q, 1) * fm.w.row(1);
      const double offset = model_.polygon(q, 0) * n(0) + model_.polygon(q, 1) * n(1);
      h.SetInputRow(k++, b, w, -side - offset, side - offset);
    }
    h.SetInputRow(k++, b, fm.w.row(2), -mz_max - n(2), mz_max - n(2));
    h.SetInputRow(k++, b, fm.w.row(0), -cap.brake_force_max - n(0), cap.DriveForce(speed) - n(0));
  }
  if (h.layout().rate_rows == 0) return;
  const double ts = model_.options.horizon.sample_time;
  const Eigen::Vector3d rate{limits.force_rate * ts, limits.force_rate * ts,
                             limits.moment_rate * ts};
  int r = 0;
  for (int j = 0; j < h.hc(); ++j) {
    const ForceMap& now =
        data.force_maps[static_cast<std::size_t>(std::min(j, model_.force_steps - 1))];
    for (int c = 0; c < 3; ++c, ++r) {
      if (rate(c) <= 0 || (j == 0 && !data.history.have_force_prev)) continue;  // inactive row
      const ForceMap& before = data.force_maps[static_cast<std::size_t>(
          std::min(std::max(j - 1, 0), model_.force_steps - 1))];
      const double shift = j == 0 ? data.history.force_prev(c) - now.n(c) : before.n(c) - now.n(c);
      h.SetRateRow(r, j, now.w.row(c), before.w.row(c), shift - rate(c), shift + rate(c));
    }
  }
}

template <class X, class U>
const StepResult& Mpc<X, U>::Step(const Measurement& m) noexcept {
  Sample(m, data_, result_);
  return result_;
}

template <class X, class U>
bool Mpc<X, U>::Decide(const qp::QpSummary& summary, MpcData& data) const noexcept {
  const Horizon& horizon = data.horizon;
  const bool fallback = summary.status != qp::QpStatus::kSolved || !data.qp.x().allFinite();
  if (!fallback) {
    data.z = data.qp.x();
  } else if (data.have_prev) {
    // The previous solution shifted by one sample, the last move held.
    const int hc = horizon.hc();
    for (int j = 0; j < hc; ++j)
      data.z.segment<3>(3 * j) = data.z_prev.segment<3>(3 * std::min(j + 1, hc - 1));
    data.z.tail(horizon.slacks()).setZero();
  } else {
    data.z.setZero();
    for (int j = 0; j < horizon.hc(); ++j) {
      data.z.segment<3>(3 * j) = NominalDecisionInput(data.refs[static_cast<std::size_t>(j)]);
    }
  }
  return fallback;
}

template <class X, class U>
void Mpc<X, U>::Sample(const Measurement& m, MpcData& data, StepResult& res) const noexcept {
  const auto start = std::chrono::steady_clock::now();
  const ControllerOptions& o = model_.options;
  const model::Location measured = model_.reference.Locate(m.body, data.s_prev);
  data.s_prev = measured.projection.s;
  const bool repeat = StartSample(m, data);
  data.vx = m.body.vx;
  const double ts = o.horizon.sample_time;
  const int delay = static_cast<int>(
      std::clamp(std::round(m.age / ts), 0.0, static_cast<double>(kMaxDelaySteps)));
  if (o.offset_free) UpdateDisturbance(m, PredictionState(measured), measured.ref, delay, data);
  const model::Location loc =
      o.delay_compensation && delay > 0 ? Present(measured, delay, data) : measured;
  const X x0 = PredictionState(loc);
  Horizon& horizon = data.horizon;
  const std::vector<model::ReferencePoint>& refs = data.refs;

  BuildLinearisationPoints(x0, loc.ref, repeat ? 0 : 1, data);
  bool ok = x0.allFinite() && UpdateModel(data);
  if (ok) {
    // Target correction: the R term pulls towards the input that cancels d̂.
    for (int i = 0; i < horizon.hp(); ++i) {
      data.u_ref.col(i) = NominalDecisionInput(refs[static_cast<std::size_t>(i)]) - data.d_hat;
    }
    horizon.BuildGradient(x0, data.u_ref, model_.q, model_.r, model_.rho, data.d_hat,
                          data.history.lag_state);
    SetConstraintRows(data);
    ok = SendConstraints(data);
  }
  qp::QpSummary summary;
  if (ok && !repeat) ShiftWarmStart(data);
  if (ok) {
    summary = data.qp.Solve(horizon.g(), horizon.l(), horizon.u());  // non-finite: a status
  } else {
    summary.status = qp::QpStatus::kNumericalFailure;
  }
  bool fallback = Decide(summary, data);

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
  RecordApplied(u0, force, data);
  res.model_force = force;
  if (o.resistance_feedforward) force.fx() += model_.capability.Resistance(data.vx);
  const auto [vy_limit, yaw_limit] = Limits(data.vx);
  res.force = force;
  if constexpr (std::is_same_v<U, model::FlatInput>) {
    res.flat_input = u0;
  } else {
    res.flat_input.setZero();
  }
  res.disturbance = data.d_hat;
  res.location = measured;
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
                               double road_mu, const VehicleCapability& capability,
                               std::string name)
    : Mpc(name.empty()
              ? (options.fmpc.application == FlatApplication::kHeld ? "fmpc_paper_held" : "fmpc")
              : std::move(name),
          options, std::move(reference), road_mu, capability, options.horizon.control_steps,
          Eigen::Vector3d(options.fmpc.q_e, options.fmpc.q_psi, options.fmpc.q_v),
          Eigen::Vector3d(options.fmpc.r_e, options.fmpc.r_psi, options.fmpc.r_v),
          BrunovskyModel(options.horizon.sample_time).B, Eigen::Vector3d::Ones(),
          // The flat channels (ν_e, ν_ψ, ν_v) lag like F_y, M_z, F_x.
          Eigen::Vector3d(options.lag.fy, options.lag.mz, options.lag.fx)),
      brunovsky_(BrunovskyModel(options.horizon.sample_time)),
      b0_(brunovsky_.B),
      b1_(Matrix53d::Zero()) {
  if (model_.lag) {  // the chains stay LTI with the lag states
    Matrix5d ac = Matrix5d::Zero();
    ac(model::FlatState::kE, model::FlatState::kDe) = 1.0;
    ac(model::FlatState::kPsi, model::FlatState::kDpsi) = 1.0;
    Matrix53d bc = Matrix53d::Zero();
    bc(model::FlatState::kDe, model::FlatInput::kDde) = 1.0;
    bc(model::FlatState::kDpsi, model::FlatInput::kDdpsi) = 1.0;
    bc(model::FlatState::kV, model::FlatInput::kDv) = 1.0;
    const LaggedStep l = Lagged(ac, bc, Vector5d::Zero(), model_.lag_tau,
                                options.horizon.sample_time, Discretization::kExact);
    b0_ = l.b0;
    b1_ = l.b1;
  }
  // The prediction model is LTI: condense, build H and factorise it once.
  data_.horizon.SetConstantModel(brunovsky_.A, b0_, brunovsky_.d, b1_);
  if (model_.stage_wise) {
    const bool ok = FactorHessian(data_);  // finite: a constant model from checked options
    FMPC_DEMAND(ok);
  } else {
    data_.horizon.BuildHessian(model_.q, model_.r);
    data_.qp.SetHessian(data_.horizon.H());
  }
}

model::FlatState FmpcController::PredictionState(const model::Location& loc) const noexcept {
  return loc.states.xp;
}

model::FlatInput FmpcController::NominalDecisionInput(const model::ReferencePoint&) const noexcept {
  return model::FlatInput::Zero();  // ν = 0 follows the feedforward
}

model::FlatState FmpcController::Propagate(const model::FlatState& x, const AppliedInput& in,
                                           const model::ReferencePoint&, double) const noexcept {
  if (!model_.lag) return brunovsky_.A * x + brunovsky_.B * (in.command + in.disturbance);
  return brunovsky_.A * x + b0_ * in.command + b1_ * in.lag + brunovsky_.B * in.disturbance;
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

ForceMap FmpcController::ForceMapAt(const model::FlatState& xbar,
                                    const model::ReferencePoint& ref) const noexcept {
  // (15)-(17) are affine in ν at a given flat state: n = u(x̄, 0), column k
  // of w = u(x̄, e_k) − n (exact).
  const model::ModelParams& p = model_.reference.params();
  ForceMap fm;
  fm.n = model::FlatToInput(xbar, model::FlatInput::Zero(), ref, p);
  for (int k = 0; k < 3; ++k) {
    model::FlatInput e = model::FlatInput::Zero();
    e(k) = 1.0;
    fm.w.col(k) = model::FlatToInput(xbar, e, ref, p) - fm.n;
  }
  return fm;
}

void FmpcController::Reset(const Measurement& m) noexcept {
  Mpc::Reset(m);
  s_force_ = model_.reference.LocateGlobal(m.body).projection.s;
}

model::Input FmpcController::Force(const Measurement& m) noexcept {
  if (model_.options.fmpc.application == FlatApplication::kHeld) return result_.force;
  const model::Location loc = model_.reference.Locate(m.body, s_force_);
  s_force_ = loc.projection.s;
  model::Input u =
      model::FlatToInput(loc.states.xp, result_.flat_input, loc.ref, model_.reference.params());
  if (model_.options.resistance_feedforward) u.fx() += model_.capability.Resistance(m.body.vx);
  u = WithLead(u, loc.ref, m.body.vx);
  return u.allFinite() ? u : result_.force;
}

// ---------------------------------------------------------------- LTV MPC

DiscreteAffine<5, 3> LtvController::DesignModel(const ControllerOptions& options,
                                                const model::Reference& reference) {
  const model::ReferencePoint ref = reference.At(0.0);
  const model::ModelParams& p = reference.params();
  const model::State x = model::State::Zero();
  const model::Input u = model::ReferenceInput(ref, p);
  const model::ModelJacobians j = model::Jacobians(x, u, ref, p, ref.v);
  return Discretize<5, 3>(j.df_dx, j.df_du, Vector5d::Zero(), options.horizon.sample_time,
                          options.ltv.discretization);
}

LtvController::LtvController(const ControllerOptions& options, const model::Reference& reference,
                             double road_mu, const VehicleCapability& capability, std::string name)
    : Mpc(std::move(name), options, reference, road_mu, capability, options.horizon.control_steps,
          Eigen::Vector3d(options.ltv.q_e, options.ltv.q_psi, options.ltv.q_v),
          Eigen::Vector3d(options.ltv.r_fx, options.ltv.r_fy, options.ltv.r_mz),
          DesignModel(options, reference).B,
          Eigen::Vector3d(reference.params().mass, reference.params().mass,
                          reference.params().yaw_inertia),
          Eigen::Vector3d(options.lag.fx, options.lag.fy, options.lag.mz)) {}

model::State LtvController::PredictionState(const model::Location& loc) const noexcept {
  return loc.states.x;
}

model::Input LtvController::NominalDecisionInput(const model::ReferencePoint& ref) const noexcept {
  return model::ReferenceInput(ref, model_.reference.params());
}

model::State LtvController::Propagate(const model::State& x, const AppliedInput& in,
                                      const model::ReferencePoint& ref, double vx) const noexcept {
  return Rollout(x, in, ref, vx);
}

model::State LtvController::Rollout(const model::State& x, const AppliedInput& in,
                                    const model::ReferencePoint& ref, double vx,
                                    StepSensitivity* sensitivity) const noexcept {
  const double h = model_.options.horizon.sample_time / kRolloutSubsteps;
  const auto& p = model_.reference.params();
  // The real-time iteration rolls out the full model (3)-(7), v_x consistent
  // with the state (the NMPC's model); the LTV MPC holds the measured v_x.
  const bool full = model_.options.ltv.linearisation == LtvLinearisation::kRealTimeIteration;
  auto derivative = [&](const model::State& xk, const model::Input& uk) {
    return full ? model::Derivative(xk, uk, ref, p) : model::Derivative(xk, uk, ref, p, vx);
  };
  // The delivered force at time t into the sample: the command (with the
  // lag model: approached from the lag state, τ ȧ + a = u), plus d̂.
  const Eigen::Array3d rate = model_.lag_tau.cwiseInverse().array();
  auto force = [&](double t) -> model::Input {
    if (!model_.lag) return in.command + in.disturbance;
    const Eigen::Vector3d decay = (-rate * t).exp().matrix();
    return in.command + decay.cwiseProduct(in.lag - in.command) + in.disturbance;
  };
  // Sensitivities: S = ∂x/∂[x_0, command, lag] (5 × 11); the delivered
  // force's derivative is ∂u(t)/∂[x_0, command, lag] = [0, I − D(t), D(t)],
  // D(t) = diag(e^{−t/τ}) with the lag model, 0 without.
  using Sens = Eigen::Matrix<double, 5, 11>;
  auto stage = [&](const model::State& xk, const model::Input& uk, const Sens& dxk, double t) {
    const model::ModelJacobians j =
        full ? model::Jacobians(xk, uk, ref, p) : model::Jacobians(xk, uk, ref, p, vx);
    Sens ds;
    ds.noalias() = j.df_dx * dxk;
    if (!model_.lag) {
      ds.middleCols<3>(5) += j.df_du;
      return ds;
    }
    const Eigen::Vector3d decay = (-rate * t).exp().matrix();
    ds.middleCols<3>(5) += j.df_du * (Eigen::Vector3d::Ones() - decay).asDiagonal();
    ds.rightCols<3>() += j.df_du * decay.asDiagonal();
    return ds;
  };
  Sens s = Sens::Zero();
  s.leftCols<5>().setIdentity();
  model::State xs = x;
  for (int k = 0; k < kRolloutSubsteps; ++k) {
    const double t = k * h;
    const model::Input u0 = force(t), u1 = force(t + 0.5 * h), u2 = force(t + h);
    const model::State k1 = derivative(xs, u0);
    const model::State x2 = xs + 0.5 * h * k1;
    const model::State k2 = derivative(x2, u1);
    const model::State x3 = xs + 0.5 * h * k2;
    const model::State k3 = derivative(x3, u1);
    const model::State x4 = xs + h * k3;
    const model::State k4 = derivative(x4, u2);
    if (sensitivity != nullptr) {
      const Sens s1 = stage(xs, u0, s, t);
      const Sens s2 = stage(x2, u1, s + 0.5 * h * s1, t + 0.5 * h);
      const Sens s3 = stage(x3, u1, s + 0.5 * h * s2, t + 0.5 * h);
      const Sens s4 = stage(x4, u2, s + h * s3, t + h);
      s += h / 6.0 * (s1 + 2.0 * s2 + 2.0 * s3 + s4);
    }
    xs += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  if (sensitivity != nullptr) {
    sensitivity->dx = s.leftCols<5>();
    sensitivity->dcommand = s.middleCols<3>(5);
    sensitivity->dlag = s.rightCols<3>();
  }
  return xs;
}

void LtvController::SetRolloutModels(MpcData& data) const noexcept {
  // x_{i+1} = A x_i + B0 (U + d̂) + B1 (a_i + d̂) + d_i with A, B0, B1 the
  // sensitivities of the roll-out at (x̄_i, ū_i, ā_i) and d_i making it
  // exact there (Horizon adds d̂ through B0 + B1 = ∂x⁺/∂d̂).
  Eigen::Vector3d lag = data.history.lag_state;
  for (int i = 0; i < data.horizon.hp(); ++i) {
    const model::State xb = data.xbar.col(i);
    const AppliedInput in{data.ubar.col(i), lag, data.d_hat};
    StepSensitivity sens;
    const model::State next =
        Rollout(xb, in, data.refs[static_cast<std::size_t>(i)], data.vx, &sens);
    const Vector5d d = next - sens.dx * xb - sens.dcommand * (in.command + in.disturbance) -
                       sens.dlag * (in.lag + in.disturbance);
    data.horizon.SetStepModel(i, sens.dx, sens.dcommand, d, sens.dlag);
    lag = LagStep(lag, in.command);
  }
}

bool LtvController::UpdateModel(MpcData& data) const noexcept {
  if (model_.options.ltv.linearisation == LtvLinearisation::kRealTimeIteration) {
    SetRolloutModels(data);
  } else {
    SetLinearisedModels(data);
  }
  data.horizon.Condense();
  return FactorHessian(data);
}

void LtvController::SetLinearisedModels(MpcData& data) const noexcept {
  const auto& p = model_.reference.params();
  for (int i = 0; i < data.horizon.hp(); ++i) {
    const auto& ref = data.refs[static_cast<std::size_t>(i)];
    const model::State xb = data.xbar.col(i);
    const model::Input ub = data.ubar.col(i) + data.d_hat;  // what the model sees
    const model::ModelJacobians j = model::Jacobians(xb, ub, ref, p, data.vx);
    // Affine term so that the linear model is exact at the linearisation point.
    const Vector5d c = model::Derivative(xb, ub, ref, p, data.vx) - j.df_dx * xb - j.df_du * ub;
    const double ts = model_.options.horizon.sample_time;
    if (model_.lag) {
      const LaggedStep l =
          Lagged(j.df_dx, j.df_du, c, model_.lag_tau, ts, model_.options.ltv.discretization);
      data.horizon.SetStepModel(i, l.a, l.b0, l.d, l.b1);
    } else {
      const auto d = Discretize<5, 3>(j.df_dx, j.df_du, c, ts, model_.options.ltv.discretization);
      data.horizon.SetStepModel(i, d.A, d.B, d.d);
    }
  }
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

ForceMap LtvController::ForceMapAt(const model::State&,
                                   const model::ReferencePoint&) const noexcept {
  return {};  // the decision input is the force
}

}  // namespace fmpc::control
