// Forward-mode automatic differentiation (one tangent direction), for the
// exact slip partials of the Magic Formula (private to the vehicle layer).
// Dual{v, d} carries a value and its derivative along the seed.
#pragma once

#include <cmath>

namespace fmpc::vehicle::internal {

struct Dual {
  double v = 0.0;
  double d = 0.0;
};

inline Dual operator+(Dual a, Dual b) noexcept { return {a.v + b.v, a.d + b.d}; }
inline Dual operator-(Dual a, Dual b) noexcept { return {a.v - b.v, a.d - b.d}; }
inline Dual operator-(Dual a) noexcept { return {-a.v, -a.d}; }
inline Dual operator*(Dual a, Dual b) noexcept { return {a.v * b.v, a.d * b.v + a.v * b.d}; }
inline Dual operator/(Dual a, Dual b) noexcept {
  const double q = a.v / b.v;  // same rounding as plain double division
  return {q, (a.d - q * b.d) / b.v};
}
inline Dual operator+(Dual a, double b) noexcept { return {a.v + b, a.d}; }
inline Dual operator+(double a, Dual b) noexcept { return {a + b.v, b.d}; }
inline Dual operator-(Dual a, double b) noexcept { return {a.v - b, a.d}; }
inline Dual operator-(double a, Dual b) noexcept { return {a - b.v, -b.d}; }
inline Dual operator*(Dual a, double b) noexcept { return {a.v * b, a.d * b}; }
inline Dual operator*(double a, Dual b) noexcept { return {a * b.v, a * b.d}; }
inline Dual operator/(Dual a, double b) noexcept { return {a.v / b, a.d / b}; }
inline Dual operator/(double a, Dual b) noexcept { return Dual{a, 0.0} / b; }

inline Dual Chain(Dual a, double value, double slope) noexcept { return {value, slope * a.d}; }
inline Dual atan(Dual a) noexcept { return Chain(a, std::atan(a.v), 1.0 / (1.0 + a.v * a.v)); }
inline Dual sin(Dual a) noexcept { return Chain(a, std::sin(a.v), std::cos(a.v)); }
inline Dual cos(Dual a) noexcept { return Chain(a, std::cos(a.v), -std::sin(a.v)); }
inline Dual sqrt(Dual a) noexcept {
  const double r = std::sqrt(a.v);
  return Chain(a, r, 0.5 / r);
}

inline double Value(double a) noexcept { return a; }
inline double Value(Dual a) noexcept { return a.v; }

}  // namespace fmpc::vehicle::internal
