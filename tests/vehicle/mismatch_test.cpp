// What a plant that differs from the nominal vehicle is made of: tyres with a
// scaled cornering stiffness, slip floors that keep RK4 stable, and the
// environment (slope, external wrench) on the bare twin-track plant.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "fmpc/common/error.hpp"
#include "fmpc/vehicle/environment.hpp"
#include "fmpc/vehicle/plant.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace fmpc::vehicle {
namespace {

TyreParams Kind(TyreModel model) {
  TyreParams t = VehicleParams{}.tyre;
  t.model = model;
  return t;
}

double Fy(const TyreParams& t, double alpha, double fz = 4000.0) {
  return Tyre(t).Evaluate(fz, 0.0, alpha, t.mu_nominal).fy;
}

// Slip angle of the largest |F_y| on (0, 0.6] rad, by golden-section search.
double PeakSlip(const TyreParams& t) {
  double a = 1e-3, b = 0.6;
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int i = 0; i < 200; ++i) {
    const double c = b - r * (b - a), d = a + r * (b - a);
    if (Fy(t, c) > Fy(t, d)) {
      b = d;
    } else {
      a = c;
    }
  }
  return 0.5 * (a + b);
}

TEST(CorneringStiffnessScale, SlopeAtZeroSlipScalesExactly) {
  for (const TyreModel model : {TyreModel::kMagicFormula, TyreModel::kBrush}) {
    const TyreParams nominal = Kind(model);
    for (const double scale : {0.8, 1.0, 1.25}) {
      const TyreParams scaled = WithCorneringStiffnessScale(nominal, scale);
      constexpr double h = 1e-9;  // the brush curve's α² term is 1e-5 relative at 1e-6
      const double slope = (Fy(scaled, h) - Fy(scaled, -h)) / (2 * h);
      const double slope0 = (Fy(nominal, h) - Fy(nominal, -h)) / (2 * h);
      EXPECT_NEAR(slope / slope0, scale, 1e-6) << static_cast<int>(model) << " " << scale;
      EXPECT_NEAR(CorneringStiffness(scaled, 4000.0), scale * CorneringStiffness(nominal, 4000.0),
                  1e-9 * CorneringStiffness(nominal, 4000.0));
    }
  }
  // Scale 1 is the tyre itself.
  const TyreParams t = Kind(TyreModel::kMagicFormula);
  EXPECT_EQ(WithCorneringStiffnessScale(t, 1.0).magic_formula.p_ky1, t.magic_formula.p_ky1);
}

TEST(CorneringStiffnessScale, PeakSlipScalesInverselyAndThePeakStays) {
  // Magic Formula: a smooth peak, found numerically.
  const TyreParams mf = Kind(TyreModel::kMagicFormula);
  const double peak = PeakSlip(mf);
  for (const double scale : {0.8, 1.25}) {
    const TyreParams scaled = WithCorneringStiffnessScale(mf, scale);
    const double peak_scaled = PeakSlip(scaled);
    EXPECT_NEAR(peak_scaled, peak / scale, 1e-6) << scale;
    EXPECT_NEAR(Fy(scaled, peak_scaled), Fy(mf, peak), 1e-6 * Fy(mf, peak));
  }
  // Brush: full sliding from tan α_sl = 3 μ F_z / C_y on, at |F_y| = μ F_z.
  const TyreParams brush = Kind(TyreModel::kBrush);
  const double fz = 4000.0, fmax = brush.brush.mu * fz;
  for (const double scale : {0.8, 1.25}) {
    const TyreParams scaled = WithCorneringStiffnessScale(brush, scale);
    const double tan_slide =
        3.0 * fmax / (scale * BrushTyre(brush.brush, 1.0).CorneringStiffness(fz));
    EXPECT_LT(Fy(scaled, std::atan(0.9 * tan_slide)), fmax * (1 - 1e-4)) << scale;
    EXPECT_NEAR(Fy(scaled, std::atan(1.01 * tan_slide)), fmax, 1e-9 * fmax) << scale;
  }
}

TEST(StableSlipFloors, RaisedJustEnoughForAHeavierPlant) {
  const VehicleParams nominal;
  constexpr double kStep = 1e-3;
  // The nominal vehicle is stable: nothing changes.
  const VehicleParams same = WithStableSlipFloors(nominal, kStep);
  EXPECT_EQ(same.slip.v_low_long, nominal.slip.v_low_long);
  EXPECT_EQ(same.slip.v_low_lat, nominal.slip.v_low_lat);
  // 30 % heavier: the constructor rejects it, the raised floors pass, and
  // 1 % less than the raised floor fails again (the floor is the least).
  VehicleParams heavy = nominal;
  heavy.mass *= 1.3;
  EXPECT_THROW(Plant(heavy, PlantOptions{.step = kStep}), InputError);
  const VehicleParams fixed = WithStableSlipFloors(heavy, kStep);
  EXPECT_GT(fixed.slip.v_low_long, nominal.slip.v_low_long);
  EXPECT_NO_THROW(Plant(fixed, PlantOptions{.step = kStep}));
  VehicleParams less = fixed;
  less.slip.v_low_long *= 0.99;
  EXPECT_THROW(Plant(less, PlantOptions{.step = kStep}), InputError);
}

// The bare plant on a straight road with μ = 0 (no tyre force), no drag or
// rolling resistance: one RK4 step integrates the environment's constant
// wrench exactly, and the loads sum to m g cos θ cos φ.
TEST(PlantEnvironment, SlopeAndWrenchOnIce) {
  VehicleParams p;
  p.air_density = 0.0;
  p.rolling_resistance = 0.0;
  const double g = kGravity, grade = 0.04, bank = -0.03, fy = 900.0, mz = 400.0;
  const auto one_step = [&](const Environment& env) {
    Plant plant(p);
    plant.Reset(RollingState(p, 20.0), 0.0);
    EXPECT_EQ(plant.Step(ActuatorCommand{}, env), PlantStatus::kOk);
    return plant;
  };
  const Plant slope = one_step({.mu = 0.0, .side_force = fy, .grade = grade, .bank = bank});
  const double h = slope.step_size();
  EXPECT_NEAR((slope.state().vx - 20.0) / h, -g * std::sin(grade), 1e-9 * g);
  EXPECT_NEAR(slope.state().vy / h, fy / p.mass - g * std::cos(grade) * std::sin(bank), 1e-9 * g);
  EXPECT_EQ(slope.state().yaw_rate, 0.0);
  double sum = 0.0;
  for (const WheelOutput& w : slope.output().wheels) sum += w.fz;
  EXPECT_NEAR(sum, p.mass * g * std::cos(grade) * std::cos(bank), 1e-9 * p.mass * g);
  // The accelerometer senses the wind, not gravity.
  EXPECT_NEAR(slope.output().ay, fy / p.mass, 1e-12);
  EXPECT_NEAR(slope.output().ax, 0.0, 1e-12);

  const Plant turned = one_step({.mu = 0.0, .yaw_moment = mz});
  EXPECT_NEAR(turned.state().yaw_rate / h, mz / p.yaw_inertia, 1e-9 * mz / p.yaw_inertia);

  // A non-finite entry keeps the previous value and says so.
  Plant plant(p);
  EXPECT_EQ(plant.Step(ActuatorCommand{}, {.grade = std::nan("")}), PlantStatus::kInvalidInput);
  EXPECT_TRUE(std::isfinite(plant.output().wheels[0].fz));
}

TEST(GravityOnSlope, ClosedFormsAndRotation) {
  const double g = kGravity, grade = 0.05, bank = 0.08;
  const SlopeGravity slope = GravityOnSlope(grade, bank);
  const BodyGravity straight = slope.InBody(0.0);
  EXPECT_DOUBLE_EQ(straight.ax, -g * std::sin(grade));
  EXPECT_DOUBLE_EQ(straight.ay, -g * std::cos(grade) * std::sin(bank));
  EXPECT_DOUBLE_EQ(slope.load_factor, std::cos(grade) * std::cos(bank));
  // Gravity's three components have magnitude g.
  EXPECT_NEAR(std::hypot(straight.ax, straight.ay, g * slope.load_factor), g, 1e-12);
  // Yawed 90° left of the road's direction, the road ahead is on the
  // vehicle's right (−y), so the downhill pull (back along the road) is +y.
  const BodyGravity across = GravityOnSlope(grade, 0.0).InBody(std::numbers::pi / 2);
  EXPECT_NEAR(across.ax, 0.0, 1e-15);
  EXPECT_NEAR(across.ay, g * std::sin(grade), 1e-12);
}

}  // namespace
}  // namespace fmpc::vehicle
