// Fixed-step classical RK4 for the tests' reference integrations of
// x' = f(x) (independent of the library's integrators).
#pragma once

namespace fmpc::testing {

/// x(duration) from x(0) = x0 in `steps` RK4 steps of duration / steps.
template <class State, class F>
State IntegrateRk4(F f, State x, double duration, int steps) {
  const double h = duration / steps;
  for (int k = 0; k < steps; ++k) {
    const State k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

}  // namespace fmpc::testing
