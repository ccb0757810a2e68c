// Twin-track 4WIS-4WIA plant: the simulator that stands in for CarSim
// (DESIGN.md §8; maths in docs/vehicle.md §3).
//
// State: CG position X, Y and yaw ψ (world frame), body velocities v_x, v_y and
// yaw rate γ (ISO 8855 body frame at the CG), four wheel spin speeds ω_i, four
// road-wheel steer angles δ_i and four wheel torques T_i (actuator states), and
// the two ground forces that drive the quasi-static load transfer. Wheel order
// FL, FR, RL, RR.
//
//   m (v̇_x − v_y γ) = Σ F_x,i − F_drag − F_roll + m a_x,g
//   m (v̇_y + v_x γ) = Σ F_y,i + F_side + m a_y,g
//   I_z γ̇           = Σ (x_i F_y,i − y_i F_x,i) + M_ext
//   I_w ω̇_i         = T_wheel,i − R_e F_xw,i
//   F_drag = ½ ρ C_dA v_x |v_x|,  F_roll = f_r m g c_n z/√(1+z²), z = v_x/v_roll
// with (F_x,i, F_y,i) the tyre force (F_xw,i, F_yw,i) rotated by δ_i, and the
// environment's side force F_side, yaw moment M_ext and slope gravity
// (a_x,g, a_y,g) and load factor c_n = cos θ cos φ (environment.hpp); the
// static wheel loads scale with c_n, the load transfer follows the ground
// forces (docs/vehicle.md §3.3, §3.6).
// Integrated with classical RK4 at a fixed step (default 1 ms).
//
// Real-time contract: Step() is noexcept, allocates nothing, never leaves a
// non-finite state (a step that would is rejected and reported).
#pragma once

#include <Eigen/Core>
#include <array>

#include "fmpc/common/options.hpp"
#include "fmpc/vehicle/environment.hpp"
#include "fmpc/vehicle/params.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace fmpc::vehicle {

/// Integration options of the plant.
struct PlantOptions {
  double step = 0.001;  ///< RK4 step [s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("step", self.step, {.unit = "s", .doc = "plant RK4 step", .min = 1e-6, .max = 0.1});
  }
};

/// Full plant state.
struct PlantState {
  double x = 0.0;                           ///< CG position X, world frame [m]
  double y = 0.0;                           ///< CG position Y, world frame [m]
  double psi = 0.0;                         ///< yaw angle ψ (not wrapped) [rad]
  double vx = 0.0;                          ///< body longitudinal velocity at the CG [m/s]
  double vy = 0.0;                          ///< body lateral velocity at the CG [m/s]
  double yaw_rate = 0.0;                    ///< γ [rad/s]
  std::array<double, kNumWheels> omega{};   ///< wheel spin speeds [rad/s]
  std::array<double, kNumWheels> steer{};   ///< road-wheel angles δ_i (actuator states) [rad]
  std::array<double, kNumWheels> torque{};  ///< wheel torques T_i (actuator states) [N m]
  double load_fx = 0.0;  ///< body-x ground force driving the longitudinal load transfer [N]
  double load_fy = 0.0;  ///< body-y ground force driving the lateral load transfer [N]
};

/// Driving straight at speed vx [m/s] with free-rolling wheels (ω = vx / R_e)
/// and actuators at zero, at pose (x, y, psi).
[[nodiscard]] PlantState RollingState(const VehicleParams& params, double vx, double x = 0.0,
                                      double y = 0.0, double psi = 0.0) noexcept;

/// `params` with its slip floors slip.v_low_long and slip.v_low_lat raised,
/// where needed, to the smallest values at which the plant's slip-damped fast
/// modes are RK4-stable at `step` [s] (the check Plant's constructor makes,
/// docs/vehicle.md §3.5); unchanged where they already are (or where no floor
/// helps: the constructor then names what does). For a plant that differs
/// from a vehicle the user tuned (sim::PlantVehicle).
[[nodiscard]] VehicleParams WithStableSlipFloors(const VehicleParams& params, double step);

/// Per-wheel actuator commands (FL, FR, RL, RR).
struct ActuatorCommand {
  std::array<double, kNumWheels> steer{};   ///< road-wheel angle commands [rad]
  std::array<double, kNumWheels> torque{};  ///< wheel torque commands (> 0 drive, < 0 brake) [N m]
};

/// What one wheel does at the current state.
struct WheelOutput {
  double steer = 0.0;         ///< actual road-wheel angle δ [rad]
  double torque = 0.0;        ///< actual actuator torque T [N m]
  double wheel_torque = 0.0;  ///< torque on the wheel after motor envelope and brake fade [N m]
  double omega = 0.0;         ///< spin speed [rad/s]
  double fz = 0.0;            ///< vertical load [N]
  double kappa = 0.0;         ///< slip ratio (tyre.hpp convention) [-]
  double alpha = 0.0;         ///< slip angle (tyre.hpp convention) [rad]
  double fx = 0.0;            ///< tyre force, wheel frame x [N]
  double fy = 0.0;            ///< tyre force, wheel frame y [N]
  double dfx_dkappa = 0.0;    ///< ∂F_x/∂κ [N]
  double dfy_dalpha = 0.0;    ///< ∂F_y/∂α [N/rad]
  double u = 0.0;             ///< wheel-centre velocity, wheel frame x [m/s]
  double v = 0.0;             ///< wheel-centre velocity, wheel frame y [m/s]
};

/// Outputs at the current state.
struct PlantOutput {
  std::array<WheelOutput, kNumWheels> wheels{};
  Eigen::Vector3d resultant =
      Eigen::Vector3d::Zero();  ///< tyre forces at the CG, body frame: [F_x, F_y, M_z] [N, N, N m]
  double ax = 0.0;              ///< accelerometer at the CG: v̇_x − v_y γ [m/s²]
  double ay = 0.0;              ///< accelerometer at the CG: v̇_y + v_x γ [m/s²]
  double yaw_accel = 0.0;       ///< γ̇ [rad/s²]
  double drag = 0.0;            ///< aerodynamic drag along −x (signed like v_x) [N]
  double rolling = 0.0;         ///< rolling resistance along −x (signed like v_x) [N]
  double mu = 1.0;              ///< road friction used [-]
};

enum class PlantStatus {
  kOk,            ///< step taken
  kInvalidInput,  ///< a non-finite command entry (held at the actuator state) or μ (previous μ
                  ///< kept); step taken
  kNonFinite,     ///< the step produced a non-finite state; the state was left unchanged
};

class Plant {
 public:
  /// Checks params and options (CheckOptions: ranges and Validate(); InputError
  /// naming the field), and the RK4 stability of the fast modes at this step
  /// (docs/vehicle.md §3.5).
  /// Starts at rest at the origin on μ = 1.
  explicit Plant(const VehicleParams& params, const PlantOptions& options = {});

  /// Sets the state (time 0) and road μ; throws InputError on a non-finite value.
  void Reset(const PlantState& state, double mu = 1.0) { Reset(state, Environment{.mu = mu}); }
  /// Sets the state (time 0) in `environment` (its outputs at time 0 and the
  /// first step's cache); throws InputError on a non-finite value or μ
  /// outside [0, 5].
  void Reset(const PlantState& state, const Environment& environment);

  /// Advances one step with the command held (zero-order hold) in `environment`
  /// (held over the step; μ ≥ 0 under every wheel). Commands are clamped to the
  /// actuator ranges; wheels of an unsteered axle stay at δ = 0, undriven
  /// wheels accept only braking torque. A non-finite environment entry keeps
  /// the previous value (kInvalidInput).
  PlantStatus Step(const ActuatorCommand& cmd, const Environment& environment) noexcept;
  /// Step on a flat road in still air with friction mu.
  PlantStatus Step(const ActuatorCommand& cmd, double mu) noexcept {
    return Step(cmd, Environment{.mu = mu});
  }

  [[nodiscard]] const PlantState& state() const noexcept { return state_; }
  [[nodiscard]] const PlantOutput& output() const noexcept { return output_; }
  [[nodiscard]] double time() const noexcept { return time_; }
  [[nodiscard]] double step_size() const noexcept { return options_.step; }
  [[nodiscard]] const VehicleParams& params() const noexcept { return params_; }
  [[nodiscard]] const Tyre& tyre() const noexcept { return tyre_; }

  static constexpr int kStateSize = 20;
  using StateVector = Eigen::Matrix<double, kStateSize, 1>;

 private:
  // Everything at one state that does not depend on the command.
  struct Kinetics {
    std::array<TyreForces, kNumWheels> tyre{};
    std::array<double, kNumWheels> fz{}, kappa{}, alpha{}, u{}, v{}, wheel_torque{};
    double fx = 0.0, fy = 0.0, mz = 0.0;  // tyre resultant, body frame
    double drag = 0.0, rolling = 0.0;
  };

  // The environment of one step, its trigonometry done once.
  struct Forcing {
    double mu = 1.0;
    double side_force = 0.0, yaw_moment = 0.0;
    SlopeGravity gravity;
    double cos_road = 1.0, sin_road = 0.0;  // of ψ_road
  };
  [[nodiscard]] static Forcing ForcingOf(const Environment& env) noexcept;

  void Evaluate(const StateVector& x, const Forcing& f, bool partials, Kinetics& k) const noexcept;
  void Derivative(const StateVector& x, const Kinetics& k, const Forcing& f,
                  StateVector& dx) const noexcept;
  // `env` with its non-finite entries replaced by env_'s (and μ clamped).
  [[nodiscard]] Environment Sanitized(const Environment& env, PlantStatus& status) const noexcept;
  void UpdateOutput() noexcept;

  VehicleParams params_;
  PlantOptions options_;
  Tyre tyre_;
  std::array<double, kNumWheels> fz_static_{};
  std::array<double, kNumWheels> wheel_x_{}, wheel_y_{};

  PlantState state_;
  StateVector x_ = StateVector::Zero();
  double time_ = 0.0;
  Environment env_;  // the environment of the last step (or of Reset)
  Forcing forcing_;  // ForcingOf(env_)
  std::array<double, kNumWheels> steer_cmd_{}, torque_cmd_{};  // clamped, held over the step
  Kinetics kin_;        // at x_ and env_ (with partials): the outputs and RK4's first stage
  Kinetics stage_kin_;  // scratch for stages 2-4
  PlantOutput output_;
};

}  // namespace fmpc::vehicle
