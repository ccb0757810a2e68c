// Control allocation (DESIGN.md §7, paper §IV.C eqs. (30)-(33); docs/allocation.md).
//
// From the global forces u* = [F_x, F_y, M_z] (body frame at the CG [N, N, N m])
// that an MPC commands, to per-wheel road-wheel angle and torque commands of a
// 4WIS-4WIA car. Wheel order FL, FR, RL, RR; wheel i at (x_i, y_i) =
// (VehicleParams::WheelX(i), WheelY(i)). Per step, with the MEASURED state:
//
//   B(δ) (3×8): column of F_x,i  [cos δ_i,  sin δ_i,  x_i sin δ_i − y_i cos δ_i]
//               column of F_y,i  [−sin δ_i, cos δ_i,  x_i cos δ_i + y_i sin δ_i]
//   W (32):     W_j = min(s_i clamp(tan(π/2 (1 − clamp(r_j, 0, 1))), w_min, w_max), w_max),
//               r = (∂F̂_x/∂κ)/C_x(F_z) or (∂F̂_y/∂α)/C_y(F_z), F̂ the brush
//               estimator (EstimatorBrush) at the measured κ, α, F_z, μ, and the
//               load scaling s_i = (F_z,ref / F_z,i)^n, F_z,ref = m g / 4 (n = 2:
//               W weighs the tyre's utilisation F/F_z instead of newtons)
//   (31):       F* = argmin ‖B F − u*‖²_Q + Fᵀ W F = (BᵀQB + W)⁻¹ BᵀQ u*,
//               Q = q_force · diag(1, 1, 1/l²)
//   (33):       T_i = R_e F*_x,i (clamped to the actuator range), and δ_i by
//               the integral law δ = K_1 ∫e dt + K_2 ∬e dt², e = F*_y,i − F̂_y,i,
//               or by inverting the brush model: δ = (wheel velocity angle) + α*.
//
// F* is solved in the equivalent 3×3 form F* = W⁻¹Bᵀ(Q⁻¹ + B W⁻¹ Bᵀ)⁻¹ u*
// (push-through identity; W ≥ w_min > 0), which is exact, better conditioned
// than the 8×8 normal equations when W is near w_min, and cheaper. Variables
// can be fixed (F_j = c_j, W⁻¹_jj = 0, u* − b_j c_j): the lateral force of an
// unsteered wheel is fixed at its estimate F̂_y (it acts, but is not commanded),
// and with `redistribute` a longitudinal force beyond its actuator bound is
// fixed at the bound and the other longitudinal forces re-allocated, the
// lateral ones held (redistributed pseudo-inverse, at most 1 + 4 solves).
//
// Real-time contract: Allocate is noexcept, uses no heap, and its command
// is always finite (non-finite input or a failed solve holds the previous
// command and sets the status). Construction validates and throws InputError.
#pragma once

#include <Eigen/Core>
#include <array>
#include <numbers>
#include <span>

#include "fmpc/common/options.hpp"
#include "fmpc/vehicle/params.hpp"
#include "fmpc/vehicle/plant.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace fmpc::control {

/// The 8 tyre forces [N], each in its wheel's frame, interleaved per wheel:
/// (F_x,FL, F_y,FL, F_x,FR, F_y,FR, F_x,RL, F_y,RL, F_x,RR, F_y,RR).
using TyreForceVector = Eigen::Matrix<double, 2 * vehicle::kNumWheels, 1>;
/// B(δ): tyre forces (TyreForceVector order) → [F_x, F_y, M_z] at the CG.
using AllocationMatrix = Eigen::Matrix<double, 3, 2 * vehicle::kNumWheels>;
constexpr int FxIndex(int wheel) noexcept { return 2 * wheel; }
constexpr int FyIndex(int wheel) noexcept { return 2 * wheel + 1; }

enum class SteerLaw {
  kIntegral,     ///< δ = K_1 ∫(F*_y − F̂_y) dt + K_2 ∬(F*_y − F̂_y) dt² (paper (33))
  kInverseTyre,  ///< δ = wheel-centre velocity angle + α*, F̂_y(α*) = F*_y
};
inline constexpr ChoiceName<SteerLaw> kSteerLawNames[] = {{"integral", SteerLaw::kIntegral},
                                                          {"inverse_tyre", SteerLaw::kInverseTyre}};

/// F̂_y of the integral steering law (33).
enum class ForceFeedback {
  kEstimated,  ///< the brush model at the measured slip and load (DESIGN.md §7, the default)
  kMeasured,   ///< the tyre's actual lateral force, as a tyre-force observer would give it
};
inline constexpr ChoiceName<ForceFeedback> kForceFeedbackNames[] = {
    {"estimated", ForceFeedback::kEstimated}, {"measured", ForceFeedback::kMeasured}};

/// Options of the allocator. Defaults: tuned for the C-class car
/// (vehicle::VehicleParams defaults) at 1 kHz; derivations in docs/allocation.md.
struct AllocationOptions {
  double q_force = 20.0;    ///< Q weight of the F_x and F_y allocation errors, relative to W [-]
  double moment_arm = 0.0;  ///< l in Q_Mz = q_force / l² [m]; 0: yaw radius of gyration √(I_z/m)
  double w_min = 1e-3;      ///< floor of W (regularisation, > 0) [-]
  double w_max = 1e3;       ///< cap of W (a fully sliding tyre) [-]
  /// n: W_j scaled by (F_z,ref / F_z,j)^n, F_z,ref = m g / 4; 0: (32) as printed [-]
  double load_scaling = 2.0;
  bool redistribute = true;  ///< re-allocate around longitudinal forces beyond the torque limits
  SteerLaw steer_law = SteerLaw::kIntegral;
  ForceFeedback force_feedback = ForceFeedback::kEstimated;  ///< F̂_y of the integral law
  double k1 = 5.0e-4;           ///< K_1 [rad/(N s)]: 1/(τ C_ref), τ = 0.02 s, C_ref = 1e5 N/rad
  double k2 = 2.0e-3;           ///< K_2 [rad/(N s²)]: K_1 ω_z, loop zero ω_z = 4 rad/s
  double peak_fraction = 0.95;  ///< lateral targets capped at this share of the peak force [-]
  double fade_speed = 1.0;  ///< integral law: rate fades linearly to 0 below this wheel speed [m/s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field(
        "q_force", self.q_force,
        {.unit = "-", .doc = "Q weight of the Fx, Fy allocation errors", .min = 1e-9, .max = 1e9});
    v.Field("moment_arm", self.moment_arm,
            {.unit = "m",
             .doc = "Q_Mz = q_force / moment_arm^2 (0: sqrt(Iz/m))",
             .min = 0.0,
             .max = 100.0});
    v.Field("w_min", self.w_min,
            {.unit = "-", .doc = "floor of the saturation weights W", .min = 1e-12, .max = 1e3});
    v.Field("w_max", self.w_max,
            {.unit = "-", .doc = "cap of the saturation weights W", .min = 1e-6, .max = 1e9});
    v.Field("load_scaling", self.load_scaling,
            {.unit = "-",
             .doc = "W scaled by (Fz_ref/Fz)^n (2: weighs tyre utilisation; 0: paper)",
             .min = 0.0,
             .max = 4.0});
    v.Field("redistribute", self.redistribute,
            {.doc = "re-allocate around longitudinal forces beyond the torque limits"});
    v.Choice("steer_law", self.steer_law, std::span<const ChoiceName<SteerLaw>>(kSteerLawNames),
             {.doc = "steering law: integral (paper) or inverse_tyre"});
    v.Choice("force_feedback", self.force_feedback, std::span(kForceFeedbackNames),
             {.doc = "integral law's lateral force: estimated (brush model) or measured"});
    v.Field("k1", self.k1,
            {.unit = "rad/(N s)", .doc = "integral law gain K_1", .min = 1e-12, .max = 1.0});
    v.Field("k2", self.k2,
            {.unit = "rad/(N s^2)", .doc = "integral law gain K_2", .min = 0.0, .max = 10.0});
    v.Field("peak_fraction", self.peak_fraction,
            {.unit = "-",
             .doc = "lateral targets capped at this share of the peak force",
             .min = 0.1,
             .max = 1.0});
    v.Field("fade_speed", self.fade_speed,
            {.unit = "m/s",
             .doc = "integral steering fades out below this wheel speed",
             .min = 1e-3,
             .max = 50.0});
  }
  /// Cross-field checks (w_min ≤ w_max); throws InputError naming the field.
  void Validate() const;
};

enum class AllocationStatus {
  kOk,            ///< allocated
  kInvalidInput,  ///< non-finite u*, μ or measurement: previous command held
  kSolveFailed,   ///< the least-squares solve failed: previous command held
};

/// One allocation step's outcome.
struct AllocationResult {
  vehicle::ActuatorCommand command;                  ///< steering [rad] and torque [N m] commands
  TyreForceVector forces = TyreForceVector::Zero();  ///< F*, wheel frames [N]
  TyreForceVector estimated = TyreForceVector::Zero();  ///< F̂ (brush estimator, measured slip) [N]
  TyreForceVector weights = TyreForceVector::Zero();    ///< diagonal of W [-]
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();   ///< B F* − u* [N, N, N m]
  AllocationStatus status = AllocationStatus::kOk;
  int solves = 0;  ///< 3×3 solves this step (1 + redistribution passes)
  std::array<bool, vehicle::kNumWheels> steer_limited{};   ///< δ held at its range or rate limit
  std::array<bool, vehicle::kNumWheels> torque_limited{};  ///< F*_x at a torque bound
};

/// The brush model the allocator estimates with (the paper's choice), one rule:
/// its slip stiffnesses are those of the plant's selected tyre model at zero
/// slip and every load. Brush plant: the brush section itself. Magic Formula:
/// C_x, C_y = the MF's ∂F_x/∂κ, ∂F_y/∂α at κ = α = 0 and fz0 (brush.fz0), with
/// load_exponent 1 (the PAC2002 subset's stiffnesses are ∝ F_z), and
/// μ = min(p_dx1, p_dy1) (the smaller peak: conservative in combined slip).
[[nodiscard]] vehicle::BrushParams EstimatorBrush(const vehicle::TyreParams& tyre) noexcept;

/// B(δ) for road-wheel angles steer [rad] (FL, FR, RL, RR) and the wheel
/// positions of params.
[[nodiscard]] AllocationMatrix AllocationMatrixAt(
    const vehicle::VehicleParams& params,
    const std::array<double, vehicle::kNumWheels>& steer) noexcept;

/// The weight (32) of one force component: slope ∂F̂/∂slip over the zero-slip
/// stiffness (both [N] or [N/rad]); stiffness ≤ 0 (unloaded wheel) gives w_max.
[[nodiscard]] double SaturationWeight(double slope, double stiffness, double w_min,
                                      double w_max) noexcept;

/// The integral steering law (33) of one wheel, with anti-windup:
///   δ̇ = K_1 e + K_2 z,  ż = e,  i.e. δ = δ_0 + K_1 ∫e dt + K_2 ∬e dt²  (z_0 = 0),
/// e = F*_y − F̂_y [N] held over each period dt and integrated exactly, time
/// slowed by fade ∈ [0, 1] (0: hold). Anti-windup: δ stays within ±angle_max
/// and moves at most rate_max·dt per period (the actuator's limits); z is
/// frozen while those limits hold back the motion e asks for, and |K_2 z| ≤
/// rate_max. With a linear tyre F̂_y = C (δ − β) the loop is
/// s² + C K_1 s + C K_2 (first order, τ = 1/(C K_1), when K_2 = 0).
class IntegralSteerLaw {
 public:
  IntegralSteerLaw() = default;
  /// k1 [rad/(N s)], k2 [rad/(N s²)], angle_max [rad], rate_max [rad/s], dt [s].
  IntegralSteerLaw(double k1, double k2, double angle_max, double rate_max, double dt) noexcept
      : k1_(k1), k2_(k2), angle_max_(angle_max), rate_max_(rate_max), dt_(dt) {}
  /// Restart at road-wheel angle delta [rad] with z = 0.
  void Reset(double delta) noexcept {
    delta_ = delta;
    z_ = 0.0;
  }
  /// One period with force error e [N]; returns true when a limit held δ back.
  bool Step(double error, double fade = 1.0) noexcept;
  [[nodiscard]] double delta() const noexcept { return delta_; }  ///< [rad]
  [[nodiscard]] double z() const noexcept { return z_; }          ///< ∫e dt [N s]

 private:
  double k1_ = 0.0, k2_ = 0.0, angle_max_ = 0.0, rate_max_ = 0.0, dt_ = 0.0;
  double delta_ = 0.0, z_ = 0.0;
};

/// What the allocator reads of one wheel: the measurements a real car's
/// sensors, actuator feedback and tyre-force observer give (wheel frame, the
/// tyre.hpp slip conventions).
struct WheelFeedback {
  double steer = 0.0;  ///< actual road-wheel angle δ [rad]: B(δ), bumpless start, inverse law
  double omega = 0.0;  ///< spin speed [rad/s]: the drive-power limit of F_x
  double fz = 0.0;     ///< vertical load [N]: estimator, weights (32), lateral peak
  double kappa = 0.0;  ///< slip ratio [-]: estimator, weights (32), lateral peak
  double alpha = 0.0;  ///< slip angle [rad]: estimator, weights (32)
  double fy = 0.0;     ///< lateral tyre force [N]: F̂_y of the integral law when force_feedback
                       ///< = measured (still required finite otherwise)
  double u = 0.0;      ///< wheel-centre velocity, wheel frame x [m/s]: fade, inverse law
  double v = 0.0;      ///< wheel-centre velocity, wheel frame y [m/s]: fade, inverse law
};

/// The allocator's input from the car, per wheel (FL, FR, RL, RR).
struct AllocationFeedback {
  std::array<WheelFeedback, vehicle::kNumWheels> wheels{};
};

/// The feedback a simulated car gives: the same-named fields of the plant's
/// outputs (the simulator's side of the allocator's boundary; no allocation).
[[nodiscard]] AllocationFeedback FeedbackFrom(const vehicle::PlantOutput& plant) noexcept;

class Allocator {
 public:
  /// Checks params and options (CheckOptions: ranges and Validate()) and the
  /// period dt in (0, 1] [s]; throws InputError naming the field.
  Allocator(const vehicle::VehicleParams& params, const AllocationOptions& options = {},
            double dt = 0.001);

  /// Clears the steering-law state; the next Allocate starts from the measured
  /// road-wheel angles (bumpless).
  void Reset() noexcept;

  /// One allocation step (call every dt). u_star = [F_x, F_y, M_z] at the CG,
  /// body frame [N, N, N m]; measured: the wheels' feedback (every field must
  /// be finite, else kInvalidInput); mu ≥ 0 road friction [-]. Never uses the heap
  /// or throws; the command is always finite.
  const AllocationResult& Allocate(const Eigen::Vector3d& u_star,
                                   const AllocationFeedback& measured, double mu) noexcept;

  [[nodiscard]] const AllocationResult& result() const noexcept { return result_; }
  [[nodiscard]] const AllocationOptions& options() const noexcept { return options_; }
  [[nodiscard]] const vehicle::BrushTyre& estimator() const noexcept { return brush_; }
  /// Diagonal of Q [1, 1, 1/m²].
  [[nodiscard]] const Eigen::Vector3d& q() const noexcept { return q_; }
  [[nodiscard]] double dt() const noexcept { return dt_; }

 private:
  /// Per-sample working data of Allocate: steering angles, inverse weights
  /// (0 = fixed), fixed values and the F_x bounds of each wheel.
  struct WheelBounds {
    std::array<double, vehicle::kNumWheels> steer{};
    TyreForceVector w_inv;
    TyreForceVector fixed;
    std::array<double, vehicle::kNumWheels> fx_lo{};
    std::array<double, vehicle::kNumWheels> fx_hi{};
  };
  /// Force estimates and weights (32) into result_, and the bounds into wb.
  void Estimate(const AllocationFeedback& measured, double mu, WheelBounds& wb) noexcept;
  /// (31) with redistribution around F_x beyond its bounds; false if a solve fails.
  bool Distribute(const AllocationMatrix& b, const Eigen::Vector3d& u_star, WheelBounds& wb,
                  TyreForceVector& f) noexcept;
  /// (33): the torques and the steering law for the allocated forces f.
  void Command(const AllocationFeedback& measured, const TyreForceVector& f, double mu) noexcept;
  bool Solve(const AllocationMatrix& b, const TyreForceVector& w_inv, const TyreForceVector& fixed,
             const Eigen::Vector3d& u_star, TyreForceVector& f) const noexcept;

  vehicle::VehicleParams params_;
  AllocationOptions options_;
  double dt_;
  vehicle::BrushParams brush_params_;
  vehicle::BrushTyre brush_;
  double mu_nominal_;
  Eigen::Vector3d q_;
  Eigen::Vector3d q_inv_;
  double fz_ref_;  // m g / 4 [N]

  bool started_ = false;  // the laws were seeded with the measured angles
  std::array<IntegralSteerLaw, vehicle::kNumWheels> laws_{};
  AllocationResult result_;
};

}  // namespace fmpc::control
