// Vectors of the kinodynamic tracking model, the reference at one station, and
// the model parameters (DESIGN.md §4, paper §II; maths in docs/theory.md §4).
//
// Frames and signs (ISO 8855): body x forward, y left, yaw positive
// counter-clockwise; the lateral error e is positive when the CG is to the LEFT
// of the path. ' = d/ds (s = arc length along the path [m]), a dot = d/dt.
#pragma once

#include <Eigen/Core>
#include <concepts>
#include <type_traits>

namespace fmpc::model {

namespace internal {

/// An Eigen expression type that may be an N × 1 column (sizes known at
/// compile time must match, so that overloads on vectors of different sizes
/// stay unambiguous for plain Eigen arguments).
template <class E, int N>
concept ColumnOfSize = (E::RowsAtCompileTime == N || E::RowsAtCompileTime == Eigen::Dynamic) &&
                       (E::ColsAtCompileTime == 1 || E::ColsAtCompileTime == Eigen::Dynamic);

template <class A, class B>
concept OtherThan = !std::is_same_v<A, B>;

/// A column vector of N named coordinates that is a type of its own: an
/// Eigen::Matrix<double, N, 1> (all of Eigen's arithmetic stays available,
/// and an N × 1 expression converts to it), but a NamedVector of another
/// `Kind` does not convert, so a State cannot be passed for a FlatState nor
/// an Input for a FlatInput, and functions can overload on them. Arithmetic
/// yields plain Eigen expressions: `xp + dxp` is accepted wherever a
/// FlatState is. Default-constructed: zero. The derived types add the named
/// accessors and the index constants kX (the maps and the condensing code use
/// the indices; everything else the accessors).
template <class Kind, int N>
class NamedVector : public Eigen::Matrix<double, N, 1> {
 public:
  using Base = Eigen::Matrix<double, N, 1>;

  NamedVector() : Base(Base::Zero()) {}
  /// The N coordinates in order (N ≥ 2).
  template <std::convertible_to<double>... T>
  NamedVector(double first, double second, T... rest) : Base() {
    static_assert(sizeof...(T) + 2 == N, "one value per coordinate");
    this->coeffRef(0) = first;
    this->coeffRef(1) = second;
    Eigen::Index i = 2;
    ((this->coeffRef(i++) = static_cast<double>(rest)), ...);
  }
  /// From an Eigen expression with N rows and one column.
  template <ColumnOfSize<N> Other>
  NamedVector(const Eigen::MatrixBase<Other>& other)  // NOLINT(google-explicit-constructor)
      : Base(other) {}
  template <ColumnOfSize<N> Other>
  NamedVector& operator=(const Eigen::MatrixBase<Other>& other) {
    Base::operator=(other);
    return *this;
  }
  /// A vector of another kind is not this one.
  template <OtherThan<Kind> OtherKind>
  NamedVector(const NamedVector<OtherKind, N>&) = delete;
  template <OtherThan<Kind> OtherKind>
  NamedVector& operator=(const NamedVector<OtherKind, N>&) = delete;
};

}  // namespace internal

/// Tracking state x = [e, ψ̃, ṽ, v_y, γ]  (paper (1)).
struct State : internal::NamedVector<State, 5> {
  using NamedVector::NamedVector;
  using NamedVector::operator=;

  static constexpr Eigen::Index kE = 0;
  static constexpr Eigen::Index kPsi = 1;
  static constexpr Eigen::Index kV = 2;
  static constexpr Eigen::Index kVy = 3;
  static constexpr Eigen::Index kGamma = 4;

  /// Lateral error e [m], positive left of the path.
  double& e() { return (*this)(kE); }
  [[nodiscard]] double e() const { return (*this)(kE); }
  /// Heading error ψ̃ = ψ − ψ_p − ψ_pv [rad].
  double& psi() { return (*this)(kPsi); }
  [[nodiscard]] double psi() const { return (*this)(kPsi); }
  /// Speed error ṽ = V − v_r [m/s].
  double& v() { return (*this)(kV); }
  [[nodiscard]] double v() const { return (*this)(kV); }
  /// Body lateral velocity at the CG v_y [m/s].
  double& vy() { return (*this)(kVy); }
  [[nodiscard]] double vy() const { return (*this)(kVy); }
  /// Yaw rate γ [rad/s].
  double& gamma() { return (*this)(kGamma); }
  [[nodiscard]] double gamma() const { return (*this)(kGamma); }
};

/// Flat state x_p = [e, ė, ψ̃, ψ̃̇, ṽ]  (paper (22)). e, ψ̃ and ṽ are the
/// same tracking errors as in State (other indices).
struct FlatState : internal::NamedVector<FlatState, 5> {
  using NamedVector::NamedVector;
  using NamedVector::operator=;

  static constexpr Eigen::Index kE = 0;
  static constexpr Eigen::Index kDe = 1;
  static constexpr Eigen::Index kPsi = 2;
  static constexpr Eigen::Index kDpsi = 3;
  static constexpr Eigen::Index kV = 4;

  /// Lateral error e [m].
  double& e() { return (*this)(kE); }
  [[nodiscard]] double e() const { return (*this)(kE); }
  /// Lateral error rate ė [m/s].
  double& de() { return (*this)(kDe); }
  [[nodiscard]] double de() const { return (*this)(kDe); }
  /// Heading error ψ̃ [rad].
  double& psi() { return (*this)(kPsi); }
  [[nodiscard]] double psi() const { return (*this)(kPsi); }
  /// Heading error rate ψ̃̇ [rad/s].
  double& dpsi() { return (*this)(kDpsi); }
  [[nodiscard]] double dpsi() const { return (*this)(kDpsi); }
  /// Speed error ṽ [m/s].
  double& v() { return (*this)(kV); }
  [[nodiscard]] double v() const { return (*this)(kV); }
};

/// Input u = [F_x, F_y, M_z]: resultant force and yaw moment on the body, body
/// frame, at the CG  (paper (2)).
struct Input : internal::NamedVector<Input, 3> {
  using NamedVector::NamedVector;
  using NamedVector::operator=;

  static constexpr Eigen::Index kFx = 0;
  static constexpr Eigen::Index kFy = 1;
  static constexpr Eigen::Index kMz = 2;

  /// Longitudinal force F_x [N].
  double& fx() { return (*this)(kFx); }
  [[nodiscard]] double fx() const { return (*this)(kFx); }
  /// Lateral force F_y [N].
  double& fy() { return (*this)(kFy); }
  [[nodiscard]] double fy() const { return (*this)(kFy); }
  /// Yaw moment M_z [N m].
  double& mz() { return (*this)(kMz); }
  [[nodiscard]] double mz() const { return (*this)(kMz); }
};

/// Flat input ν = [ë, ψ̃̈, ṽ̇]  (paper (23)).
struct FlatInput : internal::NamedVector<FlatInput, 3> {
  using NamedVector::NamedVector;
  using NamedVector::operator=;

  static constexpr Eigen::Index kDde = 0;
  static constexpr Eigen::Index kDdpsi = 1;
  static constexpr Eigen::Index kDv = 2;

  /// Lateral error acceleration ë = ν_e [m/s²].
  double& dde() { return (*this)(kDde); }
  [[nodiscard]] double dde() const { return (*this)(kDde); }
  /// Heading error acceleration ψ̃̈ = ν_ψ [rad/s²].
  double& ddpsi() { return (*this)(kDdpsi); }
  [[nodiscard]] double ddpsi() const { return (*this)(kDdpsi); }
  /// Speed error rate ṽ̇ = ν_v [m/s²].
  double& dv() { return (*this)(kDv); }
  [[nodiscard]] double dv() const { return (*this)(kDv); }
};

/// Everything the model needs about the reference at station s. Filled by the
/// caller from its path and speed profile (the model knows no geometry); the
/// sideslip fields by WithSideslip() (sideslip.hpp), zero = amendment off.
struct ReferencePoint {
  double s = 0.0;         ///< station (arc length) [m]
  double x = 0.0;         ///< path point, world frame [m]
  double y = 0.0;         ///< path point, world frame [m]
  double psi_p = 0.0;     ///< path heading ψ_p [rad]
  double kappa = 0.0;     ///< curvature κ = ψ_p' [1/m]
  double dkappa = 0.0;    ///< κ' = ψ_p'' [1/m²]
  double ddkappa = 0.0;   ///< κ'' [1/m³]
  double v = 0.0;         ///< reference speed v_r [m/s]
  double dv = 0.0;        ///< v_r' [1/s]
  double ddv = 0.0;       ///< v_r'' [1/(m s)]
  double psi_pv = 0.0;    ///< sideslip amendment ψ_pv, paper (9) [rad]
  double dpsi_pv = 0.0;   ///< ψ_pv' [rad/m]
  double ddpsi_pv = 0.0;  ///< ψ_pv'' [rad/m²]
};

/// Vehicle constants the tracking model and the sideslip amendment use. The
/// scenario runner fills them from the vehicle parameters (cornering_stiffness:
/// half the rear axle's tyre-model stiffness at static load); the defaults are
/// the DESIGN §8 default car (cornering_stiffness: about 22 /rad times the
/// rear-wheel static load of that car). Every number must be finite and
/// > 0 (the listing's exclusive minimum; CheckOptions enforces it).
struct ModelParams {
  double mass = 1412.0;                  ///< m [kg]
  double yaw_inertia = 1536.7;           ///< I_z [kg m²]
  double lf = 1.06;                      ///< CG to front axle l_f [m]
  double lr = 1.85;                      ///< CG to rear axle l_r [m]
  double cornering_stiffness = 55000.0;  ///< C_y, one tyre at nominal load [N/rad]
  bool sideslip_amendment = true;        ///< use ψ_pv of paper (9); false: ψ_pv ≡ 0

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("mass", self.mass,
            {.unit = "kg", .doc = "vehicle mass", .min = 0.0, .min_exclusive = true});
    v.Field("yaw_inertia", self.yaw_inertia,
            {.unit = "kg m^2", .doc = "yaw moment of inertia", .min = 0.0, .min_exclusive = true});
    v.Field("lf", self.lf,
            {.unit = "m", .doc = "CG to front axle", .min = 0.0, .min_exclusive = true});
    v.Field("lr", self.lr,
            {.unit = "m", .doc = "CG to rear axle", .min = 0.0, .min_exclusive = true});
    v.Field("cornering_stiffness", self.cornering_stiffness,
            {.unit = "N/rad",
             .doc = "one tyre's cornering stiffness at nominal load",
             .min = 0.0,
             .min_exclusive = true});
    v.Field("sideslip_amendment", self.sideslip_amendment,
            {.doc = "desired yaw includes the steady-state sideslip psi_pv (paper eq. 9)"});
  }
};

}  // namespace fmpc::model
