// The model-exact plant: integrates the kinodynamic tracking model (3)-(7)
// itself, together with ṡ = V, driven by the global forces directly (no
// tyres, no allocation). For model-exact tests of the controllers: with this
// plant the FMPC's exact linearisation holds up to the integrator's error.
//
// State: station s and x = [e, ψ̃, ṽ, v_y, γ]. The pose it reports is the
// point e along the path normal at s, heading ψ_p + ψ_pv + ψ̃, and body
// velocities v_x (consistent with x), v_y, γ, so that projecting that pose
// back gives s and x again (exactly while |e| < 1/|κ|).
//
// The plant's own mass and yaw inertia (plant.mass_scale, yaw_inertia_scale)
// may differ from the reference's model; cg_shift and the tyres do not enter
// model (3)-(7). The environment adds a body wrench to the input:
//   F_x + m a_x,g,   F_y + F_side + m a_y,g,   M_z + M_ext
// with (a_x,g, a_y,g) = GravityOnSlope(grade, bank).InBody(θ) (vehicle/environment.hpp),
// θ = ψ̃ + ψ_pv the heading relative to the path tangent; on a straight path
// at θ = 0 that is (F_x − m g sin(grade), F_y + F_side − m g cos(grade) sin(bank)).
// μ is ignored (no tyres).
//
// Step integrates with classical RK4 over dt, calling the force law at every
// stage: a controller's Force(measurement) makes the input a continuous
// function of the state (continuous flat feedforward), a held force makes it
// zero-order hold.
#pragma once

#include "fmpc/control/controller.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/model/types.hpp"
#include "fmpc/vehicle/environment.hpp"

namespace fmpc::sim {

class KinodynamicPlant {
 public:
  /// The plant of the reference's own model (mass, yaw inertia).
  explicit KinodynamicPlant(const model::Reference& reference) noexcept
      : KinodynamicPlant(reference, reference.params().mass, reference.params().yaw_inertia) {}
  /// A plant of mass [kg] and yaw_inertia [kg m²] tracking `reference` (kept
  /// by reference).
  KinodynamicPlant(const model::Reference& reference, double mass, double yaw_inertia) noexcept;

  /// The environment the following steps integrate in (held; default: flat
  /// road, still air).
  void set_environment(const vehicle::Environment& environment) noexcept {
    env_ = environment;
    gravity_ = vehicle::GravityOnSlope(env_.grade, env_.bank);
  }

  /// State at station s [m] with tracking state x.
  void Reset(double s, const model::State& x) noexcept;

  /// One RK4 step of dt [s]; force_law(const control::Measurement&) → model::Input
  /// is evaluated at each stage (time and the stage's pose).
  template <class ForceLaw>
  void Step(ForceLaw&& force_law, double dt) noexcept {
    const Vec6 y0 = y_;
    const double t0 = time_;
    Vec6 k1, k2, k3, k4;
    Derivative(y0, force_law(MeasurementOf(y0, t0)), k1);
    const Vec6 y1 = y0 + 0.5 * dt * k1;
    Derivative(y1, force_law(MeasurementOf(y1, t0 + 0.5 * dt)), k2);
    const Vec6 y2 = y0 + 0.5 * dt * k2;
    Derivative(y2, force_law(MeasurementOf(y2, t0 + 0.5 * dt)), k3);
    const Vec6 y3 = y0 + dt * k3;
    Derivative(y3, force_law(MeasurementOf(y3, t0 + dt)), k4);
    y_ = y0 + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    time_ = t0 + dt;
  }

  [[nodiscard]] double s() const noexcept { return y_(0); }
  [[nodiscard]] model::State x() const noexcept { return y_.tail<5>(); }
  [[nodiscard]] double time() const noexcept { return time_; }
  /// The pose and body velocities of the current state.
  [[nodiscard]] control::Measurement measurement() const noexcept {
    return MeasurementOf(y_, time_);
  }
  [[nodiscard]] double mass() const noexcept { return params_.mass; }                ///< [kg]
  [[nodiscard]] double yaw_inertia() const noexcept { return params_.yaw_inertia; }  ///< [kg m²]
  /// Accelerometer at the CG for force u: [F_x/m, (F_y + F_side)/m] [m/s²]
  /// (gravity is not sensed).
  [[nodiscard]] Eigen::Vector2d Accelerometer(const model::Input& u) const noexcept;

 private:
  using Vec6 = Eigen::Matrix<double, 6, 1>;  // [s, x]
  [[nodiscard]] control::Measurement MeasurementOf(const Vec6& y, double t) const noexcept;
  void Derivative(const Vec6& y, const model::Input& u, Vec6& dy) const noexcept;

  const model::Reference& reference_;
  model::ModelParams params_;  // the reference's, with the plant's mass and yaw inertia
  vehicle::Environment env_;
  vehicle::SlopeGravity gravity_ = vehicle::GravityOnSlope(0.0, 0.0);  // of env_
  Vec6 y_ = Vec6::Zero();
  double time_ = 0.0;
};

}  // namespace fmpc::sim
