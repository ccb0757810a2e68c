// Zero-order-hold discretisation of a continuous affine model
//
//   ẋ = A x + B u + c      (u held over the step T)
//   x⁺ = A_d x + B_d u + d,   A_d = e^{AT},  [B_d d] = Ψ [B c],  Ψ = ∫₀ᵀ e^{Aτ} dτ.
//
// Ψ comes from its Taylor series Ψ = Σ_k T^{k+1} A^k / (k+1)! in Horner form,
// after scaling T by 2^-s so that ‖A T 2^-s‖₁ ≤ 0.5, and the step is then
// doubled s times (Φ(2h) = Φ(h)², Ψ(2h) = Ψ(h) + Φ(h) Ψ(h)). With 12 terms the
// truncation error is below 1e-14 relative: exact to round-off, and exact by
// construction for nilpotent A (the integrator chains of the FMPC). Forward
// Euler (A_d = I + AT, B_d = BT, d = cT) is offered to measure the difference.
// Fixed sizes, no allocation.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace fmpc::control {

enum class Discretization { kExact, kEuler };

template <int N, int M>
struct DiscreteAffine {
  Eigen::Matrix<double, N, N> A;
  Eigen::Matrix<double, N, M> B;
  Eigen::Matrix<double, N, 1> d;
};

template <int N, int M>
DiscreteAffine<N, M> Discretize(const Eigen::Matrix<double, N, N>& a,
                                const Eigen::Matrix<double, N, M>& b,
                                const Eigen::Matrix<double, N, 1>& c, double step,
                                Discretization method = Discretization::kExact) noexcept {
  using MatN = Eigen::Matrix<double, N, N>;
  DiscreteAffine<N, M> out;
  if (method == Discretization::kEuler) {
    out.A = MatN::Identity() + a * step;
    out.B = b * step;
    out.d = c * step;
    return out;
  }
  constexpr int kTerms = 12;
  constexpr double kMaxScaledNorm = 0.5;
  const double norm = a.cwiseAbs().colwise().sum().maxCoeff() * step;
  int squarings = 0;
  if (norm > kMaxScaledNorm && std::isfinite(norm)) {
    squarings = static_cast<int>(std::ceil(std::log2(norm / kMaxScaledNorm)));
  }
  const double h = std::ldexp(step, -squarings);
  const MatN ah = a * h;
  // Horner: Ψ/h = I + Ah/2 (I + Ah/3 (I + ... (I + Ah/(K+1)))).
  MatN psi = MatN::Identity();
  for (int k = kTerms; k >= 1; --k) {
    MatN next = MatN::Identity();
    next.noalias() += (ah * psi) / static_cast<double>(k + 1);
    psi = next;
  }
  psi *= h;
  MatN phi = MatN::Identity();
  phi.noalias() += a * psi;
  for (int i = 0; i < squarings; ++i) {
    MatN psi2 = psi;
    psi2.noalias() += phi * psi;
    psi = psi2;
    phi = (phi * phi).eval();
  }
  out.A = phi;
  out.B.noalias() = psi * b;
  out.d.noalias() = psi * c;
  return out;
}

}  // namespace fmpc::control
