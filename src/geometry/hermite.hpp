// Hermite interpolation on one interval [s_a, s_a + h] (private to geometry).
// Inputs are the function and its derivatives with respect to s at both ends;
// outputs the interpolant and its derivatives at s_a + u. Coefficients from
// the inverse of the end-condition matrix in t = u / h (docs/geometry.md §1).
#pragma once

namespace fmpc::geometry::internal {

struct Jet2 {
  double f, d1, d2;  ///< value, first and second derivative
};
struct Jet3 {
  double f, d1, d2, d3;  ///< value and the first three derivatives
};

/// Quintic Hermite: matches f, f', f'' at both ends; inv_h = 1/h.
inline Jet2 Hermite5(const Jet2& a, const Jet2& b, double h, double inv_h, double u) noexcept {
  const double t = u * inv_h;
  const double a0 = a.f, a1 = a.d1 * h, a2 = 0.5 * a.d2 * h * h;
  const double r0 = b.f - (a0 + a1 + a2);
  const double r1 = b.d1 * h - (a1 + 2.0 * a2);
  const double r2 = b.d2 * h * h - 2.0 * a2;
  const double c3 = 10.0 * r0 - 4.0 * r1 + 0.5 * r2;
  const double c4 = -15.0 * r0 + 7.0 * r1 - r2;
  const double c5 = 6.0 * r0 - 3.0 * r1 + 0.5 * r2;
  const double p = a0 + t * (a1 + t * (a2 + t * (c3 + t * (c4 + t * c5))));
  const double dp = a1 + t * (2.0 * a2 + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)));
  const double ddp = 2.0 * a2 + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5));
  return {p, dp * inv_h, ddp * inv_h * inv_h};
}

/// Septic Hermite: matches f, f', f'', f''' at both ends; inv_h = 1/h.
inline Jet3 Hermite7(const Jet3& a, const Jet3& b, double h, double inv_h, double u) noexcept {
  const double t = u * inv_h;
  const double h2 = h * h, h3 = h2 * h;
  const double a0 = a.f, a1 = a.d1 * h, a2 = 0.5 * a.d2 * h2, a3 = a.d3 * h3 / 6.0;
  const double r0 = b.f - (a0 + a1 + a2 + a3);
  const double r1 = b.d1 * h - (a1 + 2.0 * a2 + 3.0 * a3);
  const double r2 = b.d2 * h2 - (2.0 * a2 + 6.0 * a3);
  const double r3 = b.d3 * h3 - 6.0 * a3;
  const double c4 = 35.0 * r0 - 15.0 * r1 + 2.5 * r2 - r3 / 6.0;
  const double c5 = -84.0 * r0 + 39.0 * r1 - 7.0 * r2 + 0.5 * r3;
  const double c6 = 70.0 * r0 - 34.0 * r1 + 6.5 * r2 - 0.5 * r3;
  const double c7 = -20.0 * r0 + 10.0 * r1 - 2.0 * r2 + r3 / 6.0;
  const double p = a0 + t * (a1 + t * (a2 + t * (a3 + t * (c4 + t * (c5 + t * (c6 + t * c7))))));
  const double dp =
      a1 + t * (2.0 * a2 +
                t * (3.0 * a3 + t * (4.0 * c4 + t * (5.0 * c5 + t * (6.0 * c6 + t * 7.0 * c7)))));
  const double ddp =
      2.0 * a2 +
      t * (6.0 * a3 + t * (12.0 * c4 + t * (20.0 * c5 + t * (30.0 * c6 + t * 42.0 * c7))));
  const double dddp =
      6.0 * a3 + t * (24.0 * c4 + t * (60.0 * c5 + t * (120.0 * c6 + t * 210.0 * c7)));
  return {p, dp * inv_h, ddp * inv_h * inv_h, dddp * inv_h * inv_h * inv_h};
}

}  // namespace fmpc::geometry::internal
