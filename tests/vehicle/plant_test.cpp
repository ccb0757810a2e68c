// Twin-track plant against analytic truth: single-track theory in the linear
// range, the friction limit on a skid pad, straight-line acceleration from
// torque, coasting and braking to rest, mirror symmetry, RK4 order, and the
// real-time contract (no heap use, no NaN).
#include "fmpc/vehicle/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <functional>
#include <numbers>

#include "fmpc/common/error.hpp"
#include "support/heap_counter.hpp"

namespace fmpc::vehicle {
namespace {

VehicleParams FrontSteerOnly(VehicleParams p = {}) {
  p.steer_rear.steered = false;
  return p;
}

ActuatorCommand Uniform(double front_steer, double rear_steer, double torque) {
  ActuatorCommand c;
  c.steer = {front_steer, front_steer, rear_steer, rear_steer};
  c.torque = {torque, torque, torque, torque};
  return c;
}

// Equal torque on all wheels holding v_x at v_ref(t): feedforward for drag and
// rolling resistance plus a PI loop.
class SpeedHold {
 public:
  explicit SpeedHold(const Plant& plant) : p_(plant.params()) {}
  double Torque(const Plant& plant, double v_ref, double dv_ref) {
    const PlantOutput& o = plant.output();
    const double m_eff = p_.mass + 4 * p_.wheel_inertia / (p_.wheel_radius * p_.wheel_radius);
    const double error = v_ref - plant.state().vx;
    integral_ += error * plant.step_size();
    const double force = o.drag + o.rolling + m_eff * dv_ref + 4000.0 * error + 2000.0 * integral_;
    return force * p_.wheel_radius / 4.0;
  }

 private:
  const VehicleParams& p_;
  double integral_ = 0.0;
};

// ---------------------------------------------------------------------------
// Linear range: steady-state yaw rate γ = v δ / (L + K_us v²), K_us from the
// axle stiffnesses of the tyre model (sum of the two tyres' ∂F_y/∂α at α = κ = 0).
// Small δ (a_y ≈ 0.5 m/s²) keeps the tyres linear and the lateral load
// transfer small. `static_loads`: stiffnesses at the static loads
// (AxleCorneringStiffness); the car has no aero drag, so holding speed needs
// no drive force and the axle loads stay static. Otherwise: stiffnesses at the
// axle loads the plant reports in the steady state (the drive force against
// drag shifts load rearwards, ≈ 1.5 % of the front axle load at 30 m/s).
void ExpectSingleTrackYawRate(VehicleParams params, bool static_loads) {
  if (static_loads) params.drag_area = 0.0;
  const double length = params.wheelbase();
  for (const double v : {10.0, 20.0, 30.0}) {
    Plant plant(params);
    plant.Reset(RollingState(params, v));
    const double delta = 0.5 * length / (v * v);
    SpeedHold hold(plant);
    for (int k = 0; k < 8000; ++k) {
      ASSERT_EQ(plant.Step(Uniform(delta, 0.0, hold.Torque(plant, v, 0.0)), 1.0), PlantStatus::kOk);
    }
    AxleStiffness c = AxleCorneringStiffness(params);
    if (!static_loads) {
      const auto& w = plant.output().wheels;
      c.front =
          CorneringStiffness(params.tyre, w[kFL].fz) + CorneringStiffness(params.tyre, w[kFR].fz);
      c.rear =
          CorneringStiffness(params.tyre, w[kRL].fz) + CorneringStiffness(params.tyre, w[kRR].fz);
    }
    const double k_us =
        params.mass * (params.lr * c.rear - params.lf * c.front) / (length * c.front * c.rear);
    const PlantState& s = plant.state();
    const double expected = s.vx * delta / (length + k_us * s.vx * s.vx);
    EXPECT_NEAR(s.yaw_rate, expected, 0.02 * expected) << "v = " << v << " K_us = " << k_us;
    EXPECT_NEAR(s.vx, v, 0.01);
    EXPECT_EQ(plant.state().steer[kRL], 0.0);  // rear locked straight
  }
}

TEST(PlantLinearRange, MagicFormulaMatchesSingleTrackTheory) {
  ExpectSingleTrackYawRate(FrontSteerOnly(), true);
  ExpectSingleTrackYawRate(FrontSteerOnly(), false);
}

TEST(PlantLinearRange, UndersteeringBrushCarMatchesSingleTrackTheory) {
  VehicleParams p = FrontSteerOnly();
  p.tyre.model = TyreModel::kBrush;
  p.tyre.brush.load_exponent = 0.0;  // constant stiffness: understeer, K_us > 0
  ASSERT_GT(UndersteerGradient(p) * 30.0 * 30.0, 0.3 * p.wheelbase());
  ExpectSingleTrackYawRate(p, true);
  ExpectSingleTrackYawRate(p, false);
}

// ---------------------------------------------------------------------------
// Skid pad: fixed front steer δ = 0.12 rad, speed ramped slowly (0.25 m/s²)
// from 0.6 to 1.45 times the neutral-steer limit speed sqrt(μ g L / δ), past
// the saturation of the front axle (the car understeers at the limit, then its
// unloaded inner wheels spin); the peak of the 1 s moving average of a_y is
// the friction limit. With MF the tyre's lateral peak is p_dy1 λ_μ = 1.0489 μ
// (λ_μ = μ / mu_nominal, mu_nominal = 1).
double SkidPadPeakLateralAcceleration(const VehicleParams& params, double mu) {
  Plant plant(params);
  const double delta = 0.12, ramp = 0.25;
  const double v_limit = std::sqrt(mu * kGravity * params.wheelbase() / delta);
  const double v0 = 0.6 * v_limit, v_end = 1.45 * v_limit;
  plant.Reset(RollingState(params, v0), mu);
  SpeedHold hold(plant);
  const int window = static_cast<int>(1.0 / plant.step_size());
  std::deque<double> recent;
  double sum = 0.0, peak = 0.0;
  const int steps = static_cast<int>((v_end - v0) / ramp / plant.step_size());
  for (int k = 0; k < steps; ++k) {
    const double v_ref = v0 + ramp * plant.time();
    EXPECT_EQ(plant.Step(Uniform(delta, 0.0, hold.Torque(plant, v_ref, ramp)), mu),
              PlantStatus::kOk);
    recent.push_back(plant.output().ay);
    sum += recent.back();
    if (static_cast<int>(recent.size()) > window) {
      sum -= recent.front();
      recent.pop_front();
      peak = std::max(peak, sum / window);
    }
  }
  return peak;
}

TEST(PlantSkidPad, PeakLateralAccelerationIsMuG) {
  for (const double mu : {1.0, 0.5}) {
    const double peak = SkidPadPeakLateralAcceleration(FrontSteerOnly(), mu);
    EXPECT_NEAR(peak, mu * kGravity, 0.1 * mu * kGravity) << "mu = " << mu;
  }
}

TEST(PlantSkidPad, BrushPeakLateralAccelerationIsMuG) {
  VehicleParams p = FrontSteerOnly();
  p.tyre.model = TyreModel::kBrush;
  const double peak = SkidPadPeakLateralAcceleration(p, 0.5);
  EXPECT_NEAR(peak, 0.5 * kGravity, 0.05 * kGravity);
}

// ---------------------------------------------------------------------------
// Straight line.

TEST(PlantStraightLine, EqualTorquesGiveThePredictedAcceleration) {
  const VehicleParams p;
  Plant plant(p);
  plant.Reset(RollingState(p, 12.0));
  const double torque = 250.0;
  const double m_eff = p.mass + 4 * p.wheel_inertia / (p.wheel_radius * p.wheel_radius);
  int checked = 0;
  for (int k = 1; k <= 4000; ++k) {
    ASSERT_EQ(plant.Step(Uniform(0.0, 0.0, torque), 1.0), PlantStatus::kOk);
    if (k >= 1000 && k % 500 == 0) {  // after the 20 ms torque lag has settled
      const double v = plant.state().vx;
      const double drag = 0.5 * p.air_density * p.drag_area * v * v;
      const double rolling = p.rolling_resistance * p.mass * kGravity;  // sign(v) = 1 - 3e-5
      const double expected = (4 * torque / p.wheel_radius - drag - rolling) / m_eff;
      EXPECT_NEAR(plant.output().ax, expected, 0.01 * expected) << "t = " << plant.time();
      ++checked;
    }
    EXPECT_NEAR(plant.state().y, 0.0, 1e-12);
    EXPECT_NEAR(plant.state().psi, 0.0, 1e-12);
  }
  EXPECT_EQ(checked, 7);
}

TEST(PlantStraightLine, CoastingSlowsMonotonically) {
  const VehicleParams p;
  Plant plant(p);
  plant.Reset(RollingState(p, 25.0));
  double previous = plant.state().vx;
  const double m_eff = p.mass + 4 * p.wheel_inertia / (p.wheel_radius * p.wheel_radius);
  for (int k = 0; k < 60000; ++k) {
    ASSERT_EQ(plant.Step(ActuatorCommand{}, 1.0), PlantStatus::kOk);
    const double v = plant.state().vx;
    ASSERT_LT(v, previous) << "t = " << plant.time();
    ASSERT_GT(v, 0.0);
    if (k == 100) {  // resistances decelerate the car and its spinning wheels
      const double expected =
          -(0.5 * p.air_density * p.drag_area * v * v + p.rolling_resistance * p.mass * kGravity) /
          m_eff;
      EXPECT_NEAR(plant.output().ax, expected, 0.01 * std::abs(expected));
    }
    previous = v;
  }
  // Against the point-mass model m_eff v̇ = −F_drag(v) − F_roll(v), integrated finely.
  double v = 25.0;
  for (int k = 0; k < 600000; ++k) {
    v -= 1e-4 *
         (0.5 * p.air_density * p.drag_area * v * v +
          p.rolling_resistance * p.mass * kGravity * (v / p.slip.rolling_speed) /
              std::hypot(1.0, v / p.slip.rolling_speed)) /
         m_eff;
  }
  EXPECT_NEAR(previous, v, 0.005 * v);
}

TEST(PlantStraightLine, BrakingToStandstillEndsAndStaysAtRest) {
  for (const TyreModel model : {TyreModel::kMagicFormula, TyreModel::kBrush}) {
    VehicleParams p;
    p.tyre.model = model;
    Plant plant(p);
    plant.Reset(RollingState(p, 15.0));
    double x_at_6s = 0.0;
    for (int k = 1; k <= 10000; ++k) {
      ASSERT_EQ(plant.Step(Uniform(0.0, 0.0, -800.0), 1.0), PlantStatus::kOk);
      const PlantState& s = plant.state();
      ASSERT_GE(s.vx, -1e-9) << "reversing at t = " << plant.time();
      for (int i = 0; i < kNumWheels; ++i) ASSERT_GE(s.omega[i], -1e-9);
      if (k == 6000) x_at_6s = s.x;
    }
    const PlantState& s = plant.state();
    EXPECT_LT(s.vx, 1e-6);
    for (int i = 0; i < kNumWheels; ++i) EXPECT_LT(s.omega[i], 1e-5);
    EXPECT_LT(s.x - x_at_6s, 1e-4);  // no creep over the last 4 s
    EXPECT_GT(s.x, 15.0);            // it did travel (≈ v²/(2a) + fade)
    // At rest the wheels carry the static loads and no force.
    EXPECT_NEAR(plant.output().resultant.norm(), 0.0, 1e-3);
  }
}

// ---------------------------------------------------------------------------
// Mirror symmetry: steering mirrored (δ → −δ, left and right swapped) and
// torques swapped left/right give the mirrored trajectory.
TEST(PlantSymmetry, MirroredInputGivesMirroredTrajectory) {
  for (const TyreModel model : {TyreModel::kMagicFormula, TyreModel::kBrush}) {
    VehicleParams p;
    p.tyre.model = model;
    Plant a(p), b(p);
    a.Reset(RollingState(p, 15.0));
    b.Reset(RollingState(p, 15.0));
    for (int k = 0; k < 3000; ++k) {
      const double t = a.time();
      ActuatorCommand ca;
      ca.steer = {0.06 * std::sin(2.0 * t), 0.05 * std::sin(2.0 * t), -0.02 * std::sin(2.0 * t),
                  -0.01 * std::sin(2.0 * t)};
      ca.torque = {300.0, 100.0, 200.0, -50.0};
      ActuatorCommand cb;
      for (int i = 0; i < kNumWheels; ++i) {
        cb.steer[MirrorWheel(i)] = -ca.steer[i];
        cb.torque[MirrorWheel(i)] = ca.torque[i];
      }
      ASSERT_EQ(a.Step(ca, 0.9), PlantStatus::kOk);
      ASSERT_EQ(b.Step(cb, 0.9), PlantStatus::kOk);
    }
    const PlantState& sa = a.state();
    const PlantState& sb = b.state();
    constexpr double tol = 1e-9;
    EXPECT_NEAR(sa.x, sb.x, tol);
    EXPECT_NEAR(sa.y, -sb.y, tol);
    EXPECT_NEAR(sa.psi, -sb.psi, tol);
    EXPECT_NEAR(sa.vx, sb.vx, tol);
    EXPECT_NEAR(sa.vy, -sb.vy, tol);
    EXPECT_NEAR(sa.yaw_rate, -sb.yaw_rate, tol);
    for (int i = 0; i < kNumWheels; ++i) {
      EXPECT_NEAR(sa.omega[i], sb.omega[MirrorWheel(i)], tol);
      EXPECT_NEAR(sa.steer[i], -sb.steer[MirrorWheel(i)], tol);
    }
    EXPECT_GT(std::abs(sa.y), 1.0);  // the manoeuvre did turn
  }
}

// ---------------------------------------------------------------------------
// RK4 order: a smooth manoeuvre (commands constant from t = 0, smoothed by the
// actuator lags, no rate limit reached) integrated with h, h/2, h/4 against a
// much finer step; the error falls by about 2⁴ = 16 per halving. The slip
// floors are raised so that h = 2 ms is stable; the car stays above them, so
// the slips are smooth functions of the state. (The errors, 6e-9 to 2e-11,
// stay well above the round-off floor of about 5e-13.)
TEST(PlantIntegration, Rk4ErrorFallsSixteenfoldPerHalving) {
  VehicleParams p;
  p.slip.v_low_long = 18.0;
  p.slip.v_low_lat = 2.0;
  auto run = [&](double h) {
    Plant plant(p, PlantOptions{.step = h});
    plant.Reset(RollingState(p, 25.0));
    const ActuatorCommand cmd = Uniform(0.05, -0.02, 250.0);
    const int n = static_cast<int>(std::lround(0.5 / h));
    for (int k = 0; k < n; ++k) plant.Step(cmd, 1.0);
    const PlantState& s = plant.state();
    return Eigen::Vector<double, 6>(s.x, s.y, s.psi, s.vx, s.vy, s.yaw_rate);
  };
  const Eigen::Vector<double, 6> reference = run(1e-3 / 64);
  const double e1 = (run(2e-3) - reference).norm();
  const double e2 = (run(1e-3) - reference).norm();
  const double e4 = (run(0.5e-3) - reference).norm();
  EXPECT_GT(e4, 1e-11);
  EXPECT_NEAR(e1 / e2, 16.0, 3.0) << e1 << " " << e2;
  EXPECT_NEAR(e2 / e4, 16.0, 3.0) << e2 << " " << e4;
}

// ---------------------------------------------------------------------------
// Real-time contract.

TEST(PlantRealTime, StepUsesNoHeap) {
  for (const TyreModel model : {TyreModel::kMagicFormula, TyreModel::kBrush}) {
    VehicleParams p;
    p.tyre.model = model;
    Plant plant(p);
    plant.Reset(RollingState(p, 20.0));
    plant.Step(Uniform(0.02, 0.0, 100.0), 1.0);
    testing::HeapCounter counter;
    for (int k = 0; k < 100; ++k) plant.Step(Uniform(0.02, 0.01, 100.0), k < 50 ? 1.0 : 0.7);
    EXPECT_EQ(counter.count(), 0u);
  }
}

TEST(PlantRealTime, NonFiniteInputIsRejectedAndStateStaysFinite) {
  const VehicleParams p;
  Plant plant(p);
  plant.Reset(RollingState(p, 10.0));
  ActuatorCommand bad = Uniform(0.01, 0.0, 50.0);
  bad.steer[kFR] = std::nan("");
  bad.torque[kRL] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(plant.Step(bad, 1.0), PlantStatus::kInvalidInput);
  const PlantState& s = plant.state();
  EXPECT_TRUE(std::isfinite(s.vx) && std::isfinite(s.steer[kFR]) && std::isfinite(s.torque[kRL]));
  EXPECT_EQ(s.steer[kFR], 0.0);  // held at its actuator state
  EXPECT_EQ(s.torque[kRL], 0.0);
  EXPECT_GT(s.steer[kFL], 0.0);  // the finite entries act
  EXPECT_EQ(plant.Step(Uniform(0.01, 0.0, 50.0), std::nan("")), PlantStatus::kInvalidInput);
  EXPECT_EQ(plant.output().mu, 1.0);
  // Standstill, zero speed everywhere: slips finite.
  plant.Reset(PlantState{});
  EXPECT_EQ(plant.Step(Uniform(0.3, 0.3, 500.0), 1.0), PlantStatus::kOk);
  for (const WheelOutput& w : plant.output().wheels) {
    EXPECT_TRUE(std::isfinite(w.kappa) && std::isfinite(w.alpha) && std::isfinite(w.fx));
  }
}

TEST(PlantRealTime, ConstructionRejectsAStepTooLargeForTheFastModes) {
  const VehicleParams p;
  EXPECT_NO_THROW(Plant(p, PlantOptions{.step = 1e-3}));
  try {
    Plant plant(p, PlantOptions{.step = 4e-3});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("slip.v_low_long"), std::string::npos) << e.what();
  }
  // A wheel so light that its brake mode alone is too fast (issue 15 item 9):
  // the message names wheel_inertia and a value that passes, not v_low_long.
  VehicleParams light = p;
  light.wheel_inertia = 1e-3;
  try {
    Plant plant(light, PlantOptions{});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("wheel_inertia: expected wheel_inertia >= "), std::string::npos) << what;
    const double need = std::stod(what.substr(what.find(">= ") + 3));
    light.wheel_inertia = need * 1.001;
    EXPECT_NO_THROW(Plant(light, PlantOptions{})) << need;
  }
  VehicleParams slow_steer = p;
  slow_steer.steer_front.time_constant = 1e-4;
  EXPECT_THROW(Plant(slow_steer, PlantOptions{}), InputError);
  VehicleParams bad = p;
  bad.lf = 0.0;
  bad.lr = 0.0;
  EXPECT_THROW(Plant(bad, PlantOptions{}), InputError);
  Plant plant(p);
  PlantState nan_state;
  nan_state.vy = std::nan("");
  EXPECT_THROW(plant.Reset(nan_state), InputError);
}

// ---------------------------------------------------------------------------
// Actuators and outputs.

TEST(PlantActuators, LagRateAndRangeLimits) {
  VehicleParams p;
  p.torque_rear.driven = false;
  {
    Plant plant(p);
    plant.Reset(RollingState(p, 10.0));
    const ActuatorCommand cmd = Uniform(1.0, -1.0, 5000.0);  // beyond every range
    for (int k = 0; k < 100; ++k) plant.Step(cmd, 1.0);
    // 0.1 s at the 2 rad/s rate limit; 0.05 s at 20 kN m/s, then the lag.
    EXPECT_NEAR(plant.state().steer[kFL], 0.2, 1e-9);
    EXPECT_NEAR(plant.state().steer[kRR], -0.2, 1e-9);
    for (int k = 0; k < 900; ++k) plant.Step(cmd, 1.0);
    EXPECT_NEAR(plant.state().steer[kFL], p.steer_front.angle_max, 1e-6);
    EXPECT_NEAR(plant.state().steer[kRL], -p.steer_rear.angle_max, 1e-6);
    EXPECT_NEAR(plant.state().torque[kFL], p.torque_front.drive_torque_max, 1e-3);
    EXPECT_NEAR(plant.state().torque[kRL], 0.0, 1e-12);  // undriven: no drive torque
  }
  {
    // Motor power envelope: T ω ≤ P at 40 m/s.
    Plant plant(p);
    plant.Reset(RollingState(p, 40.0));
    for (int k = 0; k < 500; ++k) plant.Step(Uniform(0.0, 0.0, 1000.0), 1.0);
    const WheelOutput& w = plant.output().wheels[kFL];
    EXPECT_NEAR(w.torque, 1000.0, 1e-3);
    EXPECT_NEAR(w.wheel_torque * std::abs(w.omega), p.torque_front.drive_power_max, 1e-6);
  }
  {
    // Undriven wheels brake; unsteered axles stay straight.
    VehicleParams q = p;
    q.steer_rear.steered = false;
    Plant plant(q);
    plant.Reset(RollingState(q, 10.0));
    for (int k = 0; k < 300; ++k) plant.Step(Uniform(0.0, 0.2, -300.0), 1.0);
    EXPECT_NEAR(plant.state().torque[kRL], -300.0, 1e-3);
    EXPECT_NEAR(plant.output().wheels[kRL].wheel_torque, -300.0, 1e-3);
    EXPECT_EQ(plant.state().steer[kRR], 0.0);
  }
}

TEST(PlantOutputs, ResultantLoadsAndAccelerometer) {
  const VehicleParams p;
  Plant plant(p);
  plant.Reset(RollingState(p, 20.0));
  SpeedHold hold(plant);
  PlantState before;
  PlantOutput out;
  for (int k = 0; k < 6000; ++k) {
    before = plant.state();
    out = plant.output();
    plant.Step(Uniform(0.02, 0.0, hold.Torque(plant, 20.0 + 0.5 * plant.time(), 0.5)), 1.0);
  }
  // Resultant = sum of the wheel forces rotated into the body frame.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double fz_total = 0.0, fz_left = 0.0;
  for (int i = 0; i < kNumWheels; ++i) {
    const WheelOutput& w = out.wheels[i];
    const double fx = w.fx * std::cos(w.steer) - w.fy * std::sin(w.steer);
    const double fy = w.fx * std::sin(w.steer) + w.fy * std::cos(w.steer);
    sum += Eigen::Vector3d(fx, fy, p.WheelX(i) * fy - p.WheelY(i) * fx);
    fz_total += w.fz;
    if (i % 2 == 0) fz_left += w.fz;
  }
  EXPECT_NEAR((sum - out.resultant).norm(), 0.0, 1e-6);
  // Loads: total weight; lateral transfer m a_y h / t (equal tracks), settled.
  EXPECT_NEAR(fz_total, p.mass * kGravity, 1e-6);
  const double transfer = out.resultant[1] * p.cg_height / p.track_front;
  EXPECT_NEAR(fz_total / 2 - fz_left, transfer, 0.01 * std::abs(transfer) + 1.0);
  // Accelerometer: a_x = v̇_x − v_y γ, a_y = v̇_y + v_x γ, with v̇ by a
  // difference over the last step (midpoint values of the rest).
  const PlantState& after = plant.state();
  const PlantOutput& now = plant.output();
  const double h = plant.step_size();
  const double vy = 0.5 * (before.vy + after.vy), vx = 0.5 * (before.vx + after.vx);
  const double gamma = 0.5 * (before.yaw_rate + after.yaw_rate);
  EXPECT_NEAR(0.5 * (out.ax + now.ax), (after.vx - before.vx) / h - vy * gamma, 1e-4);
  EXPECT_NEAR(0.5 * (out.ay + now.ay), (after.vy - before.vy) / h + vx * gamma, 1e-4);
  EXPECT_GT(plant.output().ay, 1.0);
  // Tyre partials are reported.
  EXPECT_GT(out.wheels[kFL].dfy_dalpha, 1e4);
  EXPECT_GT(out.wheels[kFL].dfx_dkappa, 1e4);
}

}  // namespace
}  // namespace fmpc::vehicle
