// Parameters of the twin-track 4WIS-4WIA plant (DESIGN.md §8; docs/vehicle.md).
//
// Frames (ISO 8855): body x forward, y left, z up, yaw counter-clockwise.
// Wheel order everywhere: FL, FR, RL, RR. Wheel i sits at (x_i, y_i) in the body
// frame: FL (l_f, t_f/2), FR (l_f, -t_f/2), RL (-l_r, t_r/2), RR (-l_r, -t_r/2).
//
// Each struct lists its fields once in VisitFields (fmpc/common/options.hpp);
// a vehicle YAML file (vehicles/*.yaml) is VehicleParams with nested sections
// by key. The in-class defaults are the C-class hatchback of vehicles/c_class.yaml.
#pragma once

#include <array>
#include <numbers>
#include <string>

#include "fmpc/common/options.hpp"

namespace fmpc::vehicle {

inline constexpr int kNumWheels = 4;
inline constexpr int kFL = 0;
inline constexpr int kFR = 1;
inline constexpr int kRL = 2;
inline constexpr int kRR = 3;
inline constexpr std::array<const char*, kNumWheels> kWheelNames = {"fl", "fr", "rl", "rr"};
inline constexpr double kGravity = 9.81;  ///< [m/s²]

/// True for the front wheels FL, FR.
constexpr bool IsFront(int wheel) noexcept { return wheel < 2; }
/// The mirror wheel (FL <-> FR, RL <-> RR).
constexpr int MirrorWheel(int wheel) noexcept { return wheel ^ 1; }

/// PAC2002 subset of CommonRoad's parameters_tire.yaml (same key names, same
/// meaning, CommonRoad's sign convention: see tyre.hpp). Defaults: the values
/// of that file (Adams/Tire PAC2002 example tyre).
struct MagicFormulaParams {
  // longitudinal
  double p_cx1 = 1.6411;       ///< shape factor C_x [-]
  double p_dx1 = 1.1739;       ///< peak friction μ_x at nominal load [-]
  double p_dx3 = 0.0;          ///< variation of μ_x with camber² [1/rad²]
  double p_ex1 = 0.46403;      ///< curvature factor E_x [-]
  double p_kx1 = 22.303;       ///< slip stiffness K_x / F_z [-]
  double p_hx1 = 0.0012297;    ///< horizontal shift S_hx [-]
  double p_vx1 = -8.8098e-06;  ///< vertical shift S_vx / F_z [-]
  double r_bx1 = 13.276;       ///< combined: slope factor of the F_x reduction [-]
  double r_bx2 = -13.778;      ///< combined: its variation with κ [-]
  double r_cx1 = 1.2568;       ///< combined: shape factor [-]
  double r_ex1 = 0.65225;      ///< combined: curvature factor [-]
  double r_hx1 = 0.0050722;    ///< combined: α shift [rad]
  // lateral
  double p_cy1 = 1.3507;      ///< shape factor C_y [-]
  double p_dy1 = 1.0489;      ///< peak friction μ_y at nominal load [-]
  double p_dy3 = -2.8821;     ///< variation of μ_y with camber² [1/rad²]
  double p_ey1 = -0.0074722;  ///< curvature factor E_y [-]
  double p_ky1 = -21.92;      ///< cornering stiffness K_y / F_z (negative) [1/rad]
  double p_hy1 = 0.0026747;   ///< horizontal shift (camber only) [rad]
  double p_hy3 = 0.031415;    ///< its variation with camber [-]
  double p_vy1 = 0.037318;    ///< vertical shift / F_z (camber only) [-]
  double p_vy3 = -0.32931;    ///< its variation with camber [1/rad]
  double r_by1 = 7.1433;      ///< combined: slope factor of the F_y reduction [-]
  double r_by2 = 9.1916;      ///< combined: its variation with α [-]
  double r_by3 = -0.027856;   ///< combined: α shift in that variation [rad]
  double r_cy1 = 1.0719;      ///< combined: shape factor [-]
  double r_ey1 = -0.27572;    ///< combined: curvature factor [-]
  double r_hy1 = 5.7448e-06;  ///< combined: κ shift [-]
  double r_vy1 = -0.027825;   ///< combined: κ-induced side force / (μ_y F_z) [-]
  double r_vy3 = -0.27568;    ///< its variation with camber [1/rad]
  double r_vy4 = 12.12;       ///< its variation with α [1/rad]
  double r_vy5 = 1.9;         ///< its shape with κ [-]
  double r_vy6 = -10.704;     ///< its variation with κ [-]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
  /// Cross-field check: the combined-slip shifts r_hx1, r_hy1 keep the
  /// weighting functions clearly positive; throws InputError naming the field.
  void Validate() const;
};

/// Combined-slip brush model (parabolic pressure). Slip stiffnesses scale with
/// load as C(F_z) = C0 (F_z / fz0)^load_exponent (1: proportional to load,
/// 0: constant). Defaults: fitted to the default Magic Formula at 4000 N
/// (C_x = p_kx1 fz0, C_y = -p_ky1 fz0, μ = p_dy1).
struct BrushParams {
  double cx = 89212.0;         ///< longitudinal slip stiffness C_x at fz0 [N]
  double cy = 87680.0;         ///< cornering stiffness C_y at fz0 [N/rad]
  double fz0 = 4000.0;         ///< nominal load [N]
  double load_exponent = 1.0;  ///< stiffness ∝ F_z^load_exponent [-]
  double mu = 1.0489;          ///< friction coefficient at road μ = mu_nominal [-]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
};

enum class TyreModel { kMagicFormula, kBrush };
inline constexpr ChoiceName<TyreModel> kTyreModelNames[] = {
    {"magic_formula", TyreModel::kMagicFormula}, {"brush", TyreModel::kBrush}};

/// The tyre of all four wheels.
struct TyreParams {
  TyreModel model = TyreModel::kMagicFormula;  ///< which model the plant uses
  double mu_nominal = 1.0;  ///< road μ the coefficients describe; λ_μ = μ_road / mu_nominal
  MagicFormulaParams magic_formula{};
  BrushParams brush{};

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
};

/// The PAC2002 set of parameters_tire.yaml made mirror-symmetric and
/// shift-free (the default vehicle's tyre; vehicles/README.md): zeroes the
/// left/right-asymmetric combined-slip terms r_hx1, r_by3, r_vy1, r_vy3 (so a
/// mirrored manoeuvre gives the mirrored trajectory), the longitudinal offsets
/// p_hx1, p_vx1 (so a tyre at zero slip carries no force and a braked car at
/// rest does not creep) and the negligible κ shift r_hy1 = 5.7e-6 (which only
/// costs a normalisation per evaluation).
constexpr MagicFormulaParams Pac2002Symmetric() noexcept {
  MagicFormulaParams p;
  p.p_hx1 = 0.0;
  p.p_vx1 = 0.0;
  p.r_hx1 = 0.0;
  p.r_by3 = 0.0;
  p.r_vy1 = 0.0;
  p.r_vy3 = 0.0;
  p.r_hy1 = 0.0;
  return p;
}

/// One axle's road-wheel steering actuators: first-order lag, rate and range limit.
///   δ̇ = clamp((clamp(δ_cmd, ±angle_max) − δ) / time_constant, ±rate_max)
struct SteerActuatorParams {
  bool steered = true;          ///< false: the wheels are locked straight (commands ignored)
  double time_constant = 0.03;  ///< lag time constant [s]
  double rate_max = 2.0;        ///< |δ̇| limit [rad/s]
  double angle_max = 30.0 * std::numbers::pi / 180.0;  ///< |δ| limit [rad]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
};

/// One axle's wheel-torque actuators (in-wheel motor + friction brake).
/// The actuator state T follows the command clamped to [−brake_torque_max,
/// drive_torque_max] (upper bound 0 when not driven) with a first-order lag and
/// a rate limit. Torque on the wheel: T ≥ 0 drives, limited by the motor
/// envelope min(drive_torque_max, drive_power_max / |ω|); T < 0 brakes: it
/// opposes the spin, T · clamp(ω / brake_fade_speed, −1, 1), so a braked wheel
/// comes to rest and stays there (the car does not reverse).
struct TorqueActuatorParams {
  bool driven = true;                ///< false: no motor (positive commands give 0); brakes work
  double time_constant = 0.02;       ///< lag time constant [s]
  double rate_max = 20000.0;         ///< |Ṫ| limit [N m/s]
  double drive_torque_max = 1000.0;  ///< motor peak torque [N m]
  double drive_power_max = 50000.0;  ///< motor peak power [W]
  double brake_torque_max = 1500.0;  ///< brake torque limit (magnitude) [N m]
  double brake_fade_speed = 5.0;     ///< |ω| below which brake torque fades linearly to 0 [rad/s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
};

/// Low-speed regularisation of the slips (finite at standstill; docs/vehicle.md):
///   κ = (R ω − u_w) / max(|u_w|, v_low_long),  α = −atan(v_w / max(|u_w|, v_low_lat))
/// and the rolling resistance sign, s(v_x / rolling_speed), s(z) = z / sqrt(1 + z²).
struct SlipParams {
  double v_low_long = 8.0;     ///< floor of the longitudinal slip denominator [m/s]
  double v_low_lat = 1.0;      ///< floor of the slip-angle denominator [m/s]
  double rolling_speed = 0.1;  ///< speed scale of the rolling-resistance sign [m/s]

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
};

/// The vehicle. Defaults: the C-class hatchback (DESIGN.md §8, vehicles/c_class.yaml).
struct VehicleParams {
  std::string name = "C-class hatchback";     ///< label for logs
  double mass = 1412.0;                       ///< total mass m [kg]
  double yaw_inertia = 1536.7;                ///< I_z [kg m²]
  double lf = 1.06;                           ///< CG to front axle l_f [m]
  double lr = 1.85;                           ///< CG to rear axle l_r [m]
  double cg_height = 0.52;                    ///< CG height h [m]
  double track_front = 1.6;                   ///< front track t_f [m]
  double track_rear = 1.6;                    ///< rear track t_r [m]
  double wheel_radius = 0.325;                ///< effective rolling radius R_e [m]
  double wheel_inertia = 0.9;                 ///< spin inertia of one wheel I_w [kg m²]
  double roll_stiffness_front = 0.55;         ///< front share of the roll stiffness [-]
  double load_transfer_time_constant = 0.01;  ///< lag of the quasi-static load transfer [s]
  double air_density = 1.205;                 ///< ρ [kg/m³]
  double drag_area = 0.66;                    ///< C_d A [m²]
  double rolling_resistance = 0.012;          ///< rolling resistance coefficient f_r [-]
  SteerActuatorParams steer_front;
  SteerActuatorParams steer_rear;
  TorqueActuatorParams torque_front;
  TorqueActuatorParams torque_rear;
  SlipParams slip;
  TyreParams tyre{.magic_formula = Pac2002Symmetric()};

  template <class Self, class V>
  static void VisitFields(Self& self, V& v);
  /// Cross-field checks (wheelbase, CG height); throws InputError naming the
  /// field. The ranges are the listing's: CheckOptions(params) checks both
  /// (and the sections' Validate()).
  void Validate() const;

  [[nodiscard]] double wheelbase() const noexcept { return lf + lr; }
  /// Wheel position in the body frame [m].
  [[nodiscard]] double WheelX(int wheel) const noexcept { return IsFront(wheel) ? lf : -lr; }
  [[nodiscard]] double WheelY(int wheel) const noexcept {
    const double half = 0.5 * (IsFront(wheel) ? track_front : track_rear);
    return (wheel % 2 == 0) ? half : -half;
  }
  [[nodiscard]] const SteerActuatorParams& Steer(int wheel) const noexcept {
    return IsFront(wheel) ? steer_front : steer_rear;
  }
  [[nodiscard]] const TorqueActuatorParams& Torque(int wheel) const noexcept {
    return IsFront(wheel) ? torque_front : torque_rear;
  }
};

/// Static vertical wheel loads m g l_r / (2L) (front), m g l_f / (2L) (rear) [N].
[[nodiscard]] std::array<double, kNumWheels> StaticWheelLoads(const VehicleParams& p) noexcept;

// ---------------------------------------------------------------------------
// Field listings (one per struct).

template <class Self, class V>
void MagicFormulaParams::VisitFields(Self& self, V& v) {
  constexpr double kBig = 1e3;
  v.Field("p_cx1", self.p_cx1, {.unit = "-", .doc = "shape factor C_x", .min = 1e-3, .max = 10});
  v.Field("p_dx1", self.p_dx1, {.unit = "-", .doc = "peak friction mu_x", .min = 1e-3, .max = 10});
  v.Field("p_dx3", self.p_dx3,
          {.unit = "1/rad^2", .doc = "mu_x camber variation", .min = -kBig, .max = kBig});
  v.Field("p_ex1", self.p_ex1,
          {.unit = "-", .doc = "curvature factor E_x", .min = -kBig, .max = 1});
  v.Field("p_kx1", self.p_kx1,
          {.unit = "-", .doc = "slip stiffness K_x/F_z", .min = 1e-3, .max = kBig});
  v.Field("p_hx1", self.p_hx1, {.unit = "-", .doc = "horizontal shift", .min = -1, .max = 1});
  v.Field("p_vx1", self.p_vx1, {.unit = "-", .doc = "vertical shift / F_z", .min = -1, .max = 1});
  v.Field("r_bx1", self.r_bx1,
          {.unit = "-", .doc = "combined Fx slope", .min = -kBig, .max = kBig});
  v.Field("r_bx2", self.r_bx2,
          {.unit = "-", .doc = "combined Fx slope vs kappa", .min = -kBig, .max = kBig});
  v.Field("r_cx1", self.r_cx1, {.unit = "-", .doc = "combined Fx shape", .min = -10, .max = 10});
  v.Field("r_ex1", self.r_ex1,
          {.unit = "-", .doc = "combined Fx curvature", .min = -kBig, .max = 1});
  v.Field("r_hx1", self.r_hx1,
          {.unit = "rad", .doc = "combined Fx alpha shift", .min = -1, .max = 1});
  v.Field("p_cy1", self.p_cy1, {.unit = "-", .doc = "shape factor C_y", .min = 1e-3, .max = 10});
  v.Field("p_dy1", self.p_dy1, {.unit = "-", .doc = "peak friction mu_y", .min = 1e-3, .max = 10});
  v.Field("p_dy3", self.p_dy3,
          {.unit = "1/rad^2", .doc = "mu_y camber variation", .min = -kBig, .max = kBig});
  v.Field("p_ey1", self.p_ey1,
          {.unit = "-", .doc = "curvature factor E_y", .min = -kBig, .max = 1});
  v.Field("p_ky1", self.p_ky1,
          {.unit = "1/rad",
           .doc = "cornering stiffness K_y/F_z (negative)",
           .min = -kBig,
           .max = -1e-3});
  v.Field("p_hy1", self.p_hy1,
          {.unit = "rad", .doc = "horizontal shift (camber)", .min = -1, .max = 1});
  v.Field("p_hy3", self.p_hy3,
          {.unit = "-", .doc = "horizontal shift vs camber", .min = -kBig, .max = kBig});
  v.Field("p_vy1", self.p_vy1,
          {.unit = "-", .doc = "vertical shift / F_z (camber)", .min = -1, .max = 1});
  v.Field("p_vy3", self.p_vy3,
          {.unit = "1/rad", .doc = "vertical shift vs camber", .min = -kBig, .max = kBig});
  v.Field("r_by1", self.r_by1,
          {.unit = "-", .doc = "combined Fy slope", .min = -kBig, .max = kBig});
  v.Field("r_by2", self.r_by2,
          {.unit = "-", .doc = "combined Fy slope vs alpha", .min = -kBig, .max = kBig});
  v.Field("r_by3", self.r_by3,
          {.unit = "rad", .doc = "combined Fy alpha shift", .min = -1, .max = 1});
  v.Field("r_cy1", self.r_cy1, {.unit = "-", .doc = "combined Fy shape", .min = -10, .max = 10});
  v.Field("r_ey1", self.r_ey1,
          {.unit = "-", .doc = "combined Fy curvature", .min = -kBig, .max = 1});
  v.Field("r_hy1", self.r_hy1,
          {.unit = "-", .doc = "combined Fy kappa shift", .min = -1, .max = 1});
  v.Field("r_vy1", self.r_vy1,
          {.unit = "-", .doc = "kappa-induced side force", .min = -kBig, .max = kBig});
  v.Field("r_vy3", self.r_vy3,
          {.unit = "1/rad", .doc = "its camber variation", .min = -kBig, .max = kBig});
  v.Field("r_vy4", self.r_vy4,
          {.unit = "1/rad", .doc = "its alpha variation", .min = -kBig, .max = kBig});
  v.Field("r_vy5", self.r_vy5, {.unit = "-", .doc = "its kappa shape", .min = -kBig, .max = kBig});
  v.Field("r_vy6", self.r_vy6,
          {.unit = "-", .doc = "its kappa variation", .min = -kBig, .max = kBig});
}

template <class Self, class V>
void BrushParams::VisitFields(Self& self, V& v) {
  v.Field("cx", self.cx,
          {.unit = "N", .doc = "longitudinal slip stiffness at fz0", .min = 1.0, .max = 1e8});
  v.Field("cy", self.cy,
          {.unit = "N/rad", .doc = "cornering stiffness at fz0", .min = 1.0, .max = 1e8});
  v.Field("fz0", self.fz0, {.unit = "N", .doc = "nominal load", .min = 1.0, .max = 1e6});
  v.Field("load_exponent", self.load_exponent,
          {.unit = "-", .doc = "stiffness proportional to Fz^n", .min = 0.0, .max = 1.0});
  v.Field("mu", self.mu,
          {.unit = "-",
           .doc = "friction coefficient at road mu = mu_nominal",
           .min = 0.01,
           .max = 5.0});
}

template <class Self, class V>
void TyreParams::VisitFields(Self& self, V& v) {
  v.Choice("model", self.model, std::span<const ChoiceName<TyreModel>>(kTyreModelNames),
           {.doc = "tyre model of the plant"});
  v.Field("mu_nominal", self.mu_nominal,
          {.unit = "-",
           .doc = "road mu the tyre data describe (lambda_mu = mu / mu_nominal)",
           .min = 0.05,
           .max = 5.0});
  v.Section("magic_formula", self.magic_formula);
  v.Section("brush", self.brush);
}

template <class Self, class V>
void SteerActuatorParams::VisitFields(Self& self, V& v) {
  v.Field("steered", self.steered, {.doc = "the axle's wheels steer (false: locked straight)"});
  v.Field("time_constant", self.time_constant,
          {.unit = "s", .doc = "first-order lag", .min = 1e-4, .max = 10.0});
  v.Field("rate_max", self.rate_max,
          {.unit = "rad/s", .doc = "steer rate limit", .min = 1e-3, .max = 100.0});
  v.Field("angle_max", self.angle_max,
          {.unit = "rad", .doc = "steer angle limit", .min = 0.0, .max = 1.5});
}

template <class Self, class V>
void TorqueActuatorParams::VisitFields(Self& self, V& v) {
  v.Field("driven", self.driven, {.doc = "the axle's wheels have motors (false: brakes only)"});
  v.Field("time_constant", self.time_constant,
          {.unit = "s", .doc = "first-order lag", .min = 1e-4, .max = 10.0});
  v.Field("rate_max", self.rate_max,
          {.unit = "N m/s", .doc = "torque rate limit", .min = 1.0, .max = 1e7});
  v.Field("drive_torque_max", self.drive_torque_max,
          {.unit = "N m", .doc = "motor peak torque", .min = 0.0, .max = 1e5});
  v.Field("drive_power_max", self.drive_power_max,
          {.unit = "W", .doc = "motor peak power", .min = 1.0, .max = 1e7});
  v.Field("brake_torque_max", self.brake_torque_max,
          {.unit = "N m", .doc = "brake torque limit", .min = 0.0, .max = 1e5});
  v.Field("brake_fade_speed", self.brake_fade_speed,
          {.unit = "rad/s",
           .doc = "spin speed below which brake torque fades to 0",
           .min = 1e-3,
           .max = 100.0});
}

template <class Self, class V>
void SlipParams::VisitFields(Self& self, V& v) {
  v.Field("v_low_long", self.v_low_long,
          {.unit = "m/s", .doc = "floor of the slip-ratio denominator", .min = 0.01, .max = 100.0});
  v.Field("v_low_lat", self.v_low_lat,
          {.unit = "m/s", .doc = "floor of the slip-angle denominator", .min = 0.01, .max = 100.0});
  v.Field("rolling_speed", self.rolling_speed,
          {.unit = "m/s",
           .doc = "speed scale of the rolling-resistance sign",
           .min = 1e-3,
           .max = 10.0});
}

template <class Self, class V>
void VehicleParams::VisitFields(Self& self, V& v) {
  v.Field("name", self.name, {.doc = "vehicle label"});
  v.Field("mass", self.mass, {.unit = "kg", .doc = "total mass", .min = 1.0, .max = 1e5});
  v.Field("yaw_inertia", self.yaw_inertia,
          {.unit = "kg m^2", .doc = "yaw moment of inertia", .min = 1.0, .max = 1e6});
  v.Field("lf", self.lf,
          {.unit = "m", .doc = "CG to front axle", .min = 0.0, .max = 10.0, .min_exclusive = true});
  v.Field("lr", self.lr,
          {.unit = "m", .doc = "CG to rear axle", .min = 0.0, .max = 10.0, .min_exclusive = true});
  v.Field("cg_height", self.cg_height, {.unit = "m", .doc = "CG height", .min = 0.0, .max = 5.0});
  v.Field("track_front", self.track_front,
          {.unit = "m", .doc = "front track width", .min = 0.1, .max = 5.0});
  v.Field("track_rear", self.track_rear,
          {.unit = "m", .doc = "rear track width", .min = 0.1, .max = 5.0});
  v.Field("wheel_radius", self.wheel_radius,
          {.unit = "m", .doc = "effective rolling radius", .min = 0.05, .max = 2.0});
  v.Field("wheel_inertia", self.wheel_inertia,
          {.unit = "kg m^2", .doc = "spin inertia of one wheel", .min = 1e-3, .max = 100.0});
  v.Field("roll_stiffness_front", self.roll_stiffness_front,
          {.unit = "-", .doc = "front share of the roll stiffness", .min = 0.0, .max = 1.0});
  v.Field("load_transfer_time_constant", self.load_transfer_time_constant,
          {.unit = "s", .doc = "lag of the quasi-static load transfer", .min = 1e-4, .max = 1.0});
  v.Field("air_density", self.air_density,
          {.unit = "kg/m^3", .doc = "air density", .min = 0.0, .max = 2.0});
  v.Field("drag_area", self.drag_area,
          {.unit = "m^2", .doc = "drag coefficient times frontal area", .min = 0.0, .max = 20.0});
  v.Field("rolling_resistance", self.rolling_resistance,
          {.unit = "-", .doc = "rolling resistance coefficient", .min = 0.0, .max = 0.2});
  v.Section("steer_front", self.steer_front);
  v.Section("steer_rear", self.steer_rear);
  v.Section("torque_front", self.torque_front);
  v.Section("torque_rear", self.torque_rear);
  v.Section("slip", self.slip);
  v.Section("tyre", self.tyre);
}

}  // namespace fmpc::vehicle
