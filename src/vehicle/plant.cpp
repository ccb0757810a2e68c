#include "fmpc/vehicle/plant.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "fmpc/common/error.hpp"

namespace fmpc::vehicle {
namespace {

// State vector layout.
constexpr int kX = 0, kY = 1, kPsi = 2, kVx = 3, kVy = 4, kGamma = 5;
constexpr int kOmega = 6, kSteer = 10, kTorque = 14, kLoadFx = 18, kLoadFy = 19;

// Classical RK4 is stable for real eigenvalues λ with λ dt ≥ −2.785; keep a margin.
constexpr double kRk4RealLimit = 2.7;
// Worst wheel load the stability checks assume, relative to the largest static load
// (hard braking or cornering; docs/vehicle.md §3.5).
constexpr double kLoadMargin = 1.5;
// Road μ accepted by Step (larger values are clamped).
constexpr double kMuMax = 5.0;

Plant::StateVector Pack(const PlantState& s) noexcept {
  Plant::StateVector x;
  x << s.x, s.y, s.psi, s.vx, s.vy, s.yaw_rate, s.omega[0], s.omega[1], s.omega[2], s.omega[3],
      s.steer[0], s.steer[1], s.steer[2], s.steer[3], s.torque[0], s.torque[1], s.torque[2],
      s.torque[3], s.load_fx, s.load_fy;
  return x;
}

PlantState Unpack(const Plant::StateVector& x) noexcept {
  PlantState s;
  s.x = x[kX];
  s.y = x[kY];
  s.psi = x[kPsi];
  s.vx = x[kVx];
  s.vy = x[kVy];
  s.yaw_rate = x[kGamma];
  for (int i = 0; i < kNumWheels; ++i) {
    s.omega[i] = x[kOmega + i];
    s.steer[i] = x[kSteer + i];
    s.torque[i] = x[kTorque + i];
  }
  s.load_fx = x[kLoadFx];
  s.load_fy = x[kLoadFy];
  return s;
}

// First-order lag with a rate limit: clamp((target − value) / tau, ±rate).
double LagRate(double target, double value, double tau, double rate) noexcept {
  return std::clamp((target - value) / tau, -rate, rate);
}

void CheckStable(double lambda, double step, const char* key, const std::string& expected) {
  if (lambda * step > kRk4RealLimit) {
    ThrowInputError({"", 0, key},
                    expected + " for RK4 stability at step " + NumberText(step) + " s",
                    "a fast mode with |lambda| dt = " + NumberText(lambda * step) + " > " +
                        NumberText(kRk4RealLimit));
  }
}

}  // namespace

PlantState RollingState(const VehicleParams& params, double vx, double x, double y,
                        double psi) noexcept {
  PlantState s;
  s.x = x;
  s.y = y;
  s.psi = psi;
  s.vx = vx;
  s.omega.fill(vx / params.wheel_radius);
  return s;
}

namespace {

// The plant's fast modes (docs/vehicle.md §3.5), the slip-damped ones at a
// slip floor of 1 m/s (their rate scales with 1 / floor).
struct FastModes {
  double cx = 0.0;                // C_x at the worst load [N]
  double wheel_v = 0.0;           // wheel spin against the damped slip, λ v_low_long [m/s²]
  double lateral_v = 0.0;         // lateral/yaw against the damped slip angle, λ v_low_lat [m/s²]
  std::array<double, 2> brake{};  // fading brake at standstill, front and rear, λ [1/s]
};

FastModes FastModesOf(const VehicleParams& p) {
  const std::array<double, kNumWheels> fz = StaticWheelLoads(p);
  const double fz_max = kLoadMargin * *std::max_element(fz.begin(), fz.end());
  const double r = p.wheel_radius;
  FastModes f;
  // Wheel spin: λ = (R²/I_w + 4/m) C_x(F_z) / v_low; the brake: λ = T_brake / (I_w ω_fade).
  f.cx = LongitudinalStiffness(p.tyre, fz_max);
  f.wheel_v = (r * r / p.wheel_inertia + 4.0 / p.mass) * f.cx;
  for (const int axle : {0, 1}) {
    const TorqueActuatorParams& t = axle == 0 ? p.torque_front : p.torque_rear;
    f.brake[axle] = t.brake_torque_max / (p.wheel_inertia * t.brake_fade_speed);
  }
  // Lateral/yaw: λ = Σ C_y(F_z) (1/m + x_i²/I_z) / v_low_lat.
  const double cy_max = CorneringStiffness(p.tyre, fz_max);
  for (int i = 0; i < kNumWheels; ++i) {
    f.lateral_v += cy_max * (1.0 / p.mass + p.WheelX(i) * p.WheelX(i) / p.yaw_inertia);
  }
  return f;
}

}  // namespace

VehicleParams WithStableSlipFloors(const VehicleParams& params, double step) {
  const FastModes f = FastModesOf(params);
  const double rate_limit = kRk4RealLimit / step;
  constexpr double kMargin = 1.0 + 1e-9;  // strictly inside the limit after rounding
  VehicleParams p = params;
  for (const double brake : f.brake) {
    if (brake < rate_limit) {  // else no floor helps (the constructor says what does)
      p.slip.v_low_long = std::max(p.slip.v_low_long, kMargin * f.wheel_v / (rate_limit - brake));
    }
  }
  p.slip.v_low_lat = std::max(p.slip.v_low_lat, kMargin * f.lateral_v / rate_limit);
  return p;
}

Plant::Plant(const VehicleParams& params, const PlantOptions& options)
    : params_(params), options_(options), tyre_(params.tyre) {
  CheckOptions(params_);
  CheckOptions(options_);
  const double dt = options_.step;
  fz_static_ = StaticWheelLoads(params_);
  for (int i = 0; i < kNumWheels; ++i) {
    wheel_x_[i] = params_.WheelX(i);
    wheel_y_[i] = params_.WheelY(i);
  }

  // Fast modes of the plant and the step they allow (docs/vehicle.md §3.5).
  const FastModes modes = FastModesOf(params_);
  const double r = params_.wheel_radius;
  for (const bool front : {true, false}) {
    const TorqueActuatorParams& t = front ? params_.torque_front : params_.torque_rear;
    const char* axle = front ? "torque_front" : "torque_rear";
    const double wheel = modes.wheel_v / params_.slip.v_low_long;
    const double cx_v = modes.cx / params_.slip.v_low_long;
    const double brake = modes.brake[front ? 0 : 1];
    const double rate_limit = kRk4RealLimit / dt;
    if (brake < rate_limit) {  // a larger v_low_long damps the wheel mode enough
      CheckStable(wheel + brake, dt, "slip.v_low_long",
                  "slip.v_low_long >= " +
                      NumberText(wheel * params_.slip.v_low_long / (rate_limit - brake)) +
                      " m/s (or a larger " + std::string(axle) + ".brake_fade_speed)");
    } else {  // the brake alone is too fast: only a heavier wheel (or slower fade) helps
      const double need_inertia = (r * r * cx_v + t.brake_torque_max / t.brake_fade_speed) /
                                  std::max(rate_limit - 4.0 / params_.mass * cx_v, 1e-9);
      CheckStable(wheel + brake, dt, "wheel_inertia",
                  "wheel_inertia >= " + NumberText(need_inertia) + " kg m^2 (or a larger " +
                      std::string(axle) + ".brake_fade_speed)");
    }
    CheckStable(1.0 / t.time_constant, dt,
                front ? "torque_front.time_constant" : "torque_rear.time_constant",
                "a time constant >= " + NumberText(dt / kRk4RealLimit) + " s");
    const SteerActuatorParams& s = front ? params_.steer_front : params_.steer_rear;
    CheckStable(1.0 / s.time_constant, dt,
                front ? "steer_front.time_constant" : "steer_rear.time_constant",
                "a time constant >= " + NumberText(dt / kRk4RealLimit) + " s");
  }
  // Lateral/yaw motion against the damped slip angle at standstill.
  const double lateral = modes.lateral_v / params_.slip.v_low_lat;
  CheckStable(lateral, dt, "slip.v_low_lat",
              "slip.v_low_lat >= " +
                  NumberText(lateral * params_.slip.v_low_lat * dt / kRk4RealLimit) + " m/s");
  CheckStable(1.0 / params_.load_transfer_time_constant, dt, "load_transfer_time_constant",
              "a time constant >= " + NumberText(dt / kRk4RealLimit) + " s");

  Reset(PlantState{}, 1.0);
}

void Plant::Reset(const PlantState& state, const Environment& environment) {
  const StateVector x = Pack(state);
  if (!x.allFinite())
    ThrowInputError({"", 0, "initial state"}, "finite values", "a non-finite value");
  const double mu = environment.mu;
  if (!(mu >= 0.0 && mu <= kMuMax)) {
    ThrowInputError({"", 0, "mu"}, "a number in [0, " + NumberText(kMuMax) + "]", NumberText(mu));
  }
  const Environment& e = environment;
  if (!(std::isfinite(e.side_force) && std::isfinite(e.yaw_moment) && std::isfinite(e.grade) &&
        std::isfinite(e.bank) && std::isfinite(e.road_heading))) {
    ThrowInputError({"", 0, "environment"}, "finite values", "a non-finite value");
  }
  x_ = x;
  state_ = state;
  env_ = environment;
  forcing_ = ForcingOf(env_);
  time_ = 0.0;
  for (int i = 0; i < kNumWheels; ++i) {
    steer_cmd_[i] = state.steer[i];
    torque_cmd_[i] = state.torque[i];
  }
  Evaluate(x_, forcing_, true, kin_);
  UpdateOutput();
}

Plant::Forcing Plant::ForcingOf(const Environment& env) noexcept {
  return {env.mu,
          env.side_force,
          env.yaw_moment,
          GravityOnSlope(env.grade, env.bank),
          std::cos(env.road_heading),
          std::sin(env.road_heading)};
}

void Plant::Evaluate(const StateVector& x, const Forcing& forcing, bool partials,
                     Kinetics& k) const noexcept {
  const VehicleParams& p = params_;
  const double vx = x[kVx], vy = x[kVy], gamma = x[kGamma];
  const double length = p.wheelbase();
  const double mu = forcing.mu;
  const double load_factor = forcing.gravity.load_factor;  // the weight's share normal to the road

  // Quasi-static load transfer from the (lagged) ground forces; aero drag acts at
  // the CG height and pitches nothing.
  const double d_long = p.cg_height * x[kLoadFx] / (2.0 * length);
  const double d_lat_f = p.roll_stiffness_front * p.cg_height * x[kLoadFy] / p.track_front;
  const double d_lat_r = (1.0 - p.roll_stiffness_front) * p.cg_height * x[kLoadFy] / p.track_rear;
  const std::array<double, kNumWheels> dfz = {-d_long - d_lat_f, -d_long + d_lat_f,
                                              d_long - d_lat_r, d_long + d_lat_r};

  k.fx = k.fy = k.mz = 0.0;
  for (int i = 0; i < kNumWheels; ++i) {
    const double fz = std::max(fz_static_[i] * load_factor + dfz[i], 0.0);
    // Wheel-centre velocity in the body frame, then in the wheel frame.
    const double ub = vx - gamma * wheel_y_[i];
    const double vb = vy + gamma * wheel_x_[i];
    const double delta = x[kSteer + i];
    const double c = std::cos(delta), s = std::sin(delta);
    const double u = ub * c + vb * s;
    const double v = -ub * s + vb * c;
    const double omega = x[kOmega + i];
    const double kappa = (p.wheel_radius * omega - u) / std::max(std::abs(u), p.slip.v_low_long);
    const double alpha = -std::atan(v / std::max(std::abs(u), p.slip.v_low_lat));
    const TyreForces f = partials ? tyre_.Evaluate(fz, kappa, alpha, mu)
                                  : tyre_.EvaluateForces(fz, kappa, alpha, mu);
    const double fxb = f.fx * c - f.fy * s;
    const double fyb = f.fx * s + f.fy * c;
    k.fx += fxb;
    k.fy += fyb;
    k.mz += wheel_x_[i] * fyb - wheel_y_[i] * fxb;

    // Torque on the wheel: motor envelope when driving, fading brake when braking.
    const TorqueActuatorParams& ta = p.Torque(i);
    const double t = x[kTorque + i];
    double tw;
    if (t >= 0.0) {
      tw = (t * std::abs(omega) > ta.drive_power_max) ? ta.drive_power_max / std::abs(omega) : t;
    } else {
      tw = t * std::clamp(omega / ta.brake_fade_speed, -1.0, 1.0);
    }
    k.tyre[i] = f;
    k.fz[i] = fz;
    k.kappa[i] = kappa;
    k.alpha[i] = alpha;
    k.u[i] = u;
    k.v[i] = v;
    k.wheel_torque[i] = tw;
  }
  k.drag = 0.5 * p.air_density * p.drag_area * vx * std::abs(vx);
  // Smooth sign of v_x: z / sqrt(1 + z²), z = v_x / rolling_speed.
  const double z = vx / p.slip.rolling_speed;
  k.rolling = p.rolling_resistance * p.mass * kGravity * load_factor * z / std::sqrt(1.0 + z * z);
}

void Plant::Derivative(const StateVector& x, const Kinetics& k, const Forcing& f,
                       StateVector& dx) const noexcept {
  const VehicleParams& p = params_;
  const double psi = x[kPsi], vx = x[kVx], vy = x[kVy], gamma = x[kGamma];
  const double cpsi = std::cos(psi), spsi = std::sin(psi);
  // Gravity in the body, yawed by Δψ = ψ − ψ_road from the road's direction.
  const BodyGravity g = f.gravity.InBody(cpsi * f.cos_road + spsi * f.sin_road,
                                         spsi * f.cos_road - cpsi * f.sin_road);
  dx[kX] = vx * cpsi - vy * spsi;
  dx[kY] = vx * spsi + vy * cpsi;
  dx[kPsi] = gamma;
  dx[kVx] = (k.fx - k.drag - k.rolling) / p.mass + g.ax + vy * gamma;
  dx[kVy] = (k.fy + f.side_force) / p.mass + g.ay - vx * gamma;
  dx[kGamma] = (k.mz + f.yaw_moment) / p.yaw_inertia;
  for (int i = 0; i < kNumWheels; ++i) {
    dx[kOmega + i] = (k.wheel_torque[i] - p.wheel_radius * k.tyre[i].fx) / p.wheel_inertia;
    const SteerActuatorParams& sa = p.Steer(i);
    dx[kSteer + i] = LagRate(steer_cmd_[i], x[kSteer + i], sa.time_constant, sa.rate_max);
    const TorqueActuatorParams& ta = p.Torque(i);
    dx[kTorque + i] = LagRate(torque_cmd_[i], x[kTorque + i], ta.time_constant, ta.rate_max);
  }
  const double tau = p.load_transfer_time_constant;
  dx[kLoadFx] = (k.fx - k.rolling - x[kLoadFx]) / tau;  // ground forces (rolling resistance too)
  dx[kLoadFy] = (k.fy - x[kLoadFy]) / tau;
}

Environment Plant::Sanitized(const Environment& in, PlantStatus& status) const noexcept {
  Environment env = in;
  if (!(env.mu >= 0.0)) {  // NaN or negative: keep the previous μ
    env.mu = env_.mu;
    status = PlantStatus::kInvalidInput;
  }
  env.mu = std::min(env.mu, kMuMax);
  for (auto field : {&Environment::side_force, &Environment::yaw_moment, &Environment::grade,
                     &Environment::bank, &Environment::road_heading}) {
    if (!std::isfinite(env.*field)) {
      env.*field = env_.*field;
      status = PlantStatus::kInvalidInput;
    }
  }
  return env;
}

PlantStatus Plant::Step(const ActuatorCommand& cmd, const Environment& environment) noexcept {
  PlantStatus status = PlantStatus::kOk;
  const Environment env = Sanitized(environment, status);
  const Forcing forcing = ForcingOf(env);
  for (int i = 0; i < kNumWheels; ++i) {
    const SteerActuatorParams& sa = params_.Steer(i);
    const TorqueActuatorParams& ta = params_.Torque(i);
    double steer = cmd.steer[i];
    double torque = cmd.torque[i];
    if (!std::isfinite(steer)) {
      steer = x_[kSteer + i];
      status = PlantStatus::kInvalidInput;
    }
    if (!std::isfinite(torque)) {
      torque = x_[kTorque + i];
      status = PlantStatus::kInvalidInput;
    }
    steer_cmd_[i] = sa.steered ? std::clamp(steer, -sa.angle_max, sa.angle_max) : 0.0;
    torque_cmd_[i] =
        std::clamp(torque, -ta.brake_torque_max, ta.driven ? ta.drive_torque_max : 0.0);
  }
  // The cached first stage used the old μ and slope.
  if (env.mu != env_.mu || env.grade != env_.grade || env.bank != env_.bank) {
    Evaluate(x_, forcing, false, kin_);
  }

  const double h = options_.step;
  StateVector k1, k2, k3, k4, xs;
  Derivative(x_, kin_, forcing, k1);
  xs = x_ + 0.5 * h * k1;
  Evaluate(xs, forcing, false, stage_kin_);
  Derivative(xs, stage_kin_, forcing, k2);
  xs = x_ + 0.5 * h * k2;
  Evaluate(xs, forcing, false, stage_kin_);
  Derivative(xs, stage_kin_, forcing, k3);
  xs = x_ + h * k3;
  Evaluate(xs, forcing, false, stage_kin_);
  Derivative(xs, stage_kin_, forcing, k4);
  xs = x_ + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);

  if (!xs.allFinite()) {
    Evaluate(x_, forcing_, true, kin_);  // restore the cache for the unchanged state
    return PlantStatus::kNonFinite;
  }
  x_ = xs;
  env_ = env;
  forcing_ = forcing;
  time_ += h;
  state_ = Unpack(x_);
  Evaluate(x_, forcing_, true, kin_);
  UpdateOutput();
  return status;
}

void Plant::UpdateOutput() noexcept {
  PlantOutput& o = output_;
  for (int i = 0; i < kNumWheels; ++i) {
    WheelOutput& w = o.wheels[i];
    w.steer = x_[kSteer + i];
    w.torque = x_[kTorque + i];
    w.wheel_torque = kin_.wheel_torque[i];
    w.omega = x_[kOmega + i];
    w.fz = kin_.fz[i];
    w.kappa = kin_.kappa[i];
    w.alpha = kin_.alpha[i];
    w.fx = kin_.tyre[i].fx;
    w.fy = kin_.tyre[i].fy;
    w.dfx_dkappa = kin_.tyre[i].dfx_dkappa;
    w.dfy_dalpha = kin_.tyre[i].dfy_dalpha;
    w.u = kin_.u[i];
    w.v = kin_.v[i];
  }
  o.resultant = Eigen::Vector3d(kin_.fx, kin_.fy, kin_.mz);
  o.ax = (kin_.fx - kin_.drag - kin_.rolling) / params_.mass;
  o.ay = (kin_.fy + env_.side_force) / params_.mass;  // gravity is not sensed
  o.yaw_accel = (kin_.mz + env_.yaw_moment) / params_.yaw_inertia;
  o.drag = kin_.drag;
  o.rolling = kin_.rolling;
  o.mu = env_.mu;
}

}  // namespace fmpc::vehicle
