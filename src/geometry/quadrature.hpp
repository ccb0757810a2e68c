// Gauss–Legendre quadrature rules (private to geometry).
#pragma once

namespace fmpc::geometry::internal {

/// 8-point Gauss–Legendre on [−1, 1] (exact for polynomials of degree 15):
/// abscissae ±kGl8X[i], weights kGl8W[i].
inline constexpr double kGl8X[4] = {0.18343464249564978, 0.525532409916329, 0.7966664774136267,
                                    0.9602898564975362};
inline constexpr double kGl8W[4] = {0.36268378337836177, 0.31370664587788705, 0.22238103445337434,
                                    0.10122853629037669};

/// ∫_a^b f(t) dt by 8-point Gauss–Legendre.
template <class F>
double IntegrateGl8(F&& f, double a, double b) {
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    sum += kGl8W[i] * (f(mid - half * kGl8X[i]) + f(mid + half * kGl8X[i]));
  }
  return half * sum;
}

}  // namespace fmpc::geometry::internal
