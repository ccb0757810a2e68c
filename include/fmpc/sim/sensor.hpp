// What the controller sees of the plant (DESIGN.md §9): full state feedback,
// optionally with seeded Gaussian noise (sim.noise) and a one-sample
// computation delay (sim.computation_delay).
//
//   Sensor sensor(sc.sim);
//   m = sensor.Noisy(truth);        every allocation period (and once for Reset)
//   controller.Step(sensor.ForStep(m));   at the MPC samples
//
// The noise is drawn in a fixed order (x, y, ψ, v_x, v_y, γ) from one
// std::mt19937_64 seeded by sim.noise.seed, so a seed reproduces a run.
// A new measurement disturbance (bias, dropout, quantisation) goes here.
#pragma once

#include <random>

#include "fmpc/control/controller.hpp"
#include "fmpc/sim/scenario.hpp"

namespace fmpc::sim {

class Sensor {
 public:
  explicit Sensor(const SimOptions& sim)
      : noise_(sim.noise),
        delay_(sim.computation_delay),
        rng_(static_cast<std::uint64_t>(sim.noise.seed)) {}

  /// The measurement of `truth`: truth plus noise when noise is on.
  [[nodiscard]] control::Measurement Noisy(control::Measurement truth) noexcept {
    if (!noise_.enabled()) return truth;
    truth.body.x += noise_.position * normal_(rng_);
    truth.body.y += noise_.position * normal_(rng_);
    truth.body.psi += noise_.heading * normal_(rng_);
    truth.body.vx += noise_.velocity * normal_(rng_);
    truth.body.vy += noise_.velocity * normal_(rng_);
    truth.body.yaw_rate += noise_.yaw_rate * normal_(rng_);
    return truth;
  }

  /// The measurement an MPC sample computes from, given this sample's m: m
  /// itself, or with the computation delay the previous sample's (m at the
  /// first sample).
  [[nodiscard]] control::Measurement ForStep(const control::Measurement& m) noexcept {
    control::Measurement used = delay_ && have_previous_ ? previous_ : m;
    used.age = m.t - used.t;
    previous_ = m;
    have_previous_ = true;
    return used;
  }

  /// Noise is on: forces are held over an allocation period (no per-stage
  /// feedback from the noise-free truth).
  [[nodiscard]] bool noisy() const noexcept { return noise_.enabled(); }

 private:
  NoiseOptions noise_;
  bool delay_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  control::Measurement previous_;
  bool have_previous_ = false;
};

}  // namespace fmpc::sim
