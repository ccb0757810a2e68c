// Tests of the NMPC reference (fmpc::nmpc): its derivatives against finite
// differences and the hand-derived Jacobians, first-order optimality of its
// solution, agreement with the LTV MPC to second order in the offset, and
// the factory registration.
#include "fmpc/nmpc/nmpc.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <vector>

#include "fmpc/control/common_cost.hpp"
#include "fmpc/control/factory.hpp"
#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/tracking_model.hpp"
#include "support/test_references.hpp"

namespace fmpc::nmpc {
namespace {

constexpr double kSpeed = 15.0;

model::Reference MakeReference(double curvature) {
  return testing::SegmentReference({geometry::Line(40.0), geometry::Arc(curvature, 300.0)}, kSpeed,
                                   0.1);
}

control::Measurement At(const model::Reference& ref, double s, const model::State& x) {
  return {0.0, model::MeasurementFromState(x, ref.At(s))};
}

// A generic state and input away from the reference, on a curve with a
// sideslip amendment and a varying speed reference.
struct Point {
  model::State x;
  model::Input u;
  model::ReferencePoint ref;
  model::ModelParams params;
};
Point GenericPoint() {
  Point p;
  p.x << 0.3, 0.05, -0.4, 0.2, 0.1;
  p.u << 800.0, 2500.0, 900.0;
  p.ref.s = 50.0;
  p.ref.kappa = 0.02;
  p.ref.v = 14.0;
  p.ref.dv = 0.03;
  p.ref.psi_pv = -0.01;
  p.ref.dpsi_pv = 0.001;
  return p;
}

// max |a − b| per column, over the largest |b| of that column (or 1e-12).
double ColumnRelativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  double worst = 0.0;
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    const double scale = std::max(b.col(c).cwiseAbs().maxCoeff(), 1e-12);
    worst = std::max(worst, (a.col(c) - b.col(c)).cwiseAbs().maxCoeff() / scale);
  }
  return worst;
}

// Central differences of f: R^8 → R^5 at z with relative steps.
template <class F>
Eigen::Matrix<double, 5, 8> CentralJacobian(const F& f, const Eigen::Matrix<double, 8, 1>& z) {
  Eigen::Matrix<double, 5, 8> j;
  for (int k = 0; k < 8; ++k) {
    const double h = 1e-5 * std::max(1.0, std::abs(z(k)));
    Eigen::Matrix<double, 8, 1> zp = z, zm = z;
    zp(k) += h;
    zm(k) -= h;
    j.col(k) = (f(zp) - f(zm)) / (2.0 * h);
  }
  return j;
}

TEST(NmpcDerivatives, ModelAutodiffMatchesCentralDifferences) {
  const Point p = GenericPoint();
  Eigen::Matrix<double, 8, 1> z;
  z << p.x, p.u;
  for (const bool measured_vx : {false, true}) {
    const double vx = 14.7;
    const auto f = [&](const Eigen::Matrix<double, 8, 1>& w) -> Eigen::Matrix<double, 5, 1> {
      const model::State x = w.head<5>();
      const model::Input u = w.tail<3>();
      return measured_vx ? model::Derivative(x, u, p.ref, p.params, vx)
                         : model::Derivative(x, u, p.ref, p.params);
    };
    const model::ModelJacobians ad =
        AutodiffJacobians(p.x, p.u, p.ref, p.params, measured_vx ? &vx : nullptr);
    Eigen::Matrix<double, 5, 8> jad;
    jad << ad.df_dx, ad.df_du;
    EXPECT_LT(ColumnRelativeError(CentralJacobian(f, z), jad), 1e-7) << measured_vx;
  }
}

TEST(NmpcDerivatives, HandDerivedJacobiansMatchAutodiff) {
  const Point p = GenericPoint();
  const double vx = 14.7;
  const model::ModelJacobians full = model::Jacobians(p.x, p.u, p.ref, p.params);
  const model::ModelJacobians full_ad = AutodiffJacobians(p.x, p.u, p.ref, p.params);
  const model::ModelJacobians ltv = model::Jacobians(p.x, p.u, p.ref, p.params, vx);
  const model::ModelJacobians ltv_ad = AutodiffJacobians(p.x, p.u, p.ref, p.params, &vx);
  EXPECT_LT(ColumnRelativeError(full.df_dx, full_ad.df_dx), 1e-12);
  EXPECT_LT(ColumnRelativeError(full.df_du, full_ad.df_du), 1e-12);
  EXPECT_LT(ColumnRelativeError(ltv.df_dx, ltv_ad.df_dx), 1e-12);
  EXPECT_LT(ColumnRelativeError(ltv.df_du, ltv_ad.df_du), 1e-12);
}

TEST(NmpcDerivatives, ShootingJacobianAndHessianMatchCentralDifferences) {
  const Point p = GenericPoint();
  constexpr double kTs = 0.05;
  Eigen::Matrix<double, 8, 1> z;
  z << p.x, p.u;
  Eigen::Matrix<double, 5, 1> lambda;
  lambda << 0.7, -1.3, 0.4, 2.0, -0.6;
  const auto phi = [&](const Eigen::Matrix<double, 8, 1>& w) -> Eigen::Matrix<double, 5, 1> {
    return ShootingStep<double>(w.head<5>(), w.tail<3>(), p.ref, p.params, kTs);
  };
  const ShootingDerivatives d = DifferentiateShooting(p.x, p.u, p.ref, p.params, kTs, lambda);
  EXPECT_LT((d.value - phi(z)).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT(ColumnRelativeError(CentralJacobian(phi, z), d.jacobian), 1e-7);
  EXPECT_LT(ColumnRelativeError(ShootingJacobian(p.x, p.u, p.ref, p.params, kTs), d.jacobian),
            1e-14);
  // ∇²(λᵀΦ) by central differences of the autodiff gradient λᵀ∂Φ.
  Eigen::Matrix<double, 8, 8> h_fd;
  for (int k = 0; k < 8; ++k) {
    const double h = 1e-5 * std::max(1.0, std::abs(z(k)));
    Eigen::Matrix<double, 8, 1> zp = z, zm = z;
    zp(k) += h;
    zm(k) -= h;
    const auto grad = [&](const Eigen::Matrix<double, 8, 1>& w) {
      return Eigen::Matrix<double, 8, 1>(
          (lambda.transpose() *
           DifferentiateShooting(w.head<5>(), w.tail<3>(), p.ref, p.params, kTs, lambda).jacobian)
              .transpose());
    };
    h_fd.col(k) = (grad(zp) - grad(zm)) / (2.0 * h);
  }
  EXPECT_LT((d.weighted_hessian - d.weighted_hessian.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(ColumnRelativeError(h_fd, d.weighted_hessian), 1e-6);
}

control::ControllerOptions Unconstrained(int hp, int hc) {
  control::ControllerOptions o = control::PaperOptions({});
  o.limits.lateral_velocity = false;
  o.limits.yaw_rate = false;
  o.horizon.prediction_steps = hp;
  o.horizon.control_steps = hc;
  return o;
}

// The single-shooting cost J(U) of the free moves U: the common cost of the
// roll-out of Φ from x_0 along the solution's stations.
double ReducedCost(const control::ControllerOptions& o, const model::Reference& ref,
                   const NmpcSolution& s, const Eigen::Matrix3Xd& inputs) {
  const control::CommonCostWeights w = control::CommonWeights(o);
  const int hp = o.horizon.prediction_steps, hc = o.horizon.control_steps;
  Eigen::Matrix<double, 5, 1> x = s.states.col(0);
  double j = 0.0;
  for (int i = 0; i < hp; ++i) {
    const Eigen::Matrix<double, 3, 1> u = inputs.col(std::min(i, hc - 1));
    if (i < hc) j += control::InputStageCost<double>(w, u, s.u_ref.col(i));
    x = ShootingStep<double>(x, u, s.refs[static_cast<std::size_t>(i)], ref.params(),
                             o.horizon.sample_time);
    j += control::TrackingStageCost<double>(w, x);
  }
  return j;
}

TEST(Nmpc, SolutionIsFirstOrderOptimal) {
  // Constraints off, H_c = H_p = 5, a curve, a state off the reference.
  const control::ControllerOptions o = Unconstrained(5, 5);
  const model::Reference ref = MakeReference(0.02);
  NmpcController c(o, ref, 1.0);
  model::State x0;
  x0 << 0.4, 0.03, -0.5, 0.1, 0.05;
  const control::Measurement m = At(ref, 45.0, x0);
  c.Reset(m);
  const control::StepResult& r = c.Step(m);
  ASSERT_EQ(r.qp.status, qp::QpStatus::kSolved);
  const NmpcSolution& s = c.solution();
  ASSERT_TRUE(s.converged);
  // The shooting defects vanish: the states are the roll-out of the inputs.
  Eigen::Matrix<double, 5, 1> x = s.states.col(0);
  for (int i = 0; i < 5; ++i) {
    x = ShootingStep<double>(x, s.inputs.col(i), s.refs[static_cast<std::size_t>(i)], ref.params(),
                             o.horizon.sample_time);
    EXPECT_LT((x - s.states.col(i + 1)).cwiseAbs().maxCoeff(), 1e-8) << i;
  }
  EXPECT_NEAR(ReducedCost(o, ref, s, s.inputs), s.objective, 1e-8 * (1.0 + s.objective));
  // Stationarity of the reduced problem: ∂J/∂U = 0 by central differences,
  // relative to the input cost's curvature times 1 N (r_k · 1 N).
  const control::CommonCostWeights w = control::CommonWeights(o);
  for (int j = 0; j < 5; ++j) {
    for (int k = 0; k < 3; ++k) {
      constexpr double kStep = 1e-2;  // [N] or [N m]
      Eigen::Matrix3Xd up = s.inputs, um = s.inputs;
      up(k, j) += kStep;
      um(k, j) -= kStep;
      const double gradient =
          (ReducedCost(o, ref, s, up) - ReducedCost(o, ref, s, um)) / (2.0 * kStep);
      EXPECT_LT(std::abs(gradient) / w.r(k), 1e-6) << "move " << j << " channel " << k;
    }
  }
}

TEST(Nmpc, FirstMoveAgreesWithLtvToSecondOrder) {
  // Straight road, constant speed, offset δ: the LTV MPC linearised at the
  // reference (its previous prediction is the reference: one sample on it
  // first) and the NMPC differ by the second-order terms, O(δ²).
  control::ControllerOptions o = control::PaperOptions({});
  o.limits.lateral_velocity = false;
  o.limits.yaw_rate = false;
  const model::Reference ref = MakeReference(0.0);
  std::vector<double> gaps;
  for (const double delta : {0.4, 0.2, 0.1}) {
    model::State x0;
    x0 << delta, 0.5 * delta, 0.0, 0.0, 0.0;
    const control::Measurement m = At(ref, 5.0, x0);
    NmpcController nmpc(o, ref, 1.0);
    control::LtvController ltv(o, ref, 1.0);
    nmpc.Reset(m);
    ltv.Reset(m);
    (void)ltv.Step(At(ref, 5.0, model::State::Zero()));
    const model::Input un = nmpc.Step(m).model_force;
    const model::Input ul = ltv.Step(m).model_force;
    ASSERT_TRUE(nmpc.solution().converged);
    // In units of the input weights, so that the three channels count alike.
    const control::CommonCostWeights w = control::CommonWeights(o);
    gaps.push_back((un - ul).cwiseProduct(w.r.cwiseSqrt()).norm());
  }
  for (std::size_t k = 0; k + 1 < gaps.size(); ++k) {
    const double ratio = gaps[k] / gaps[k + 1];
    EXPECT_GT(ratio, 3.8) << k << ": " << gaps[k] << " / " << gaps[k + 1];
    EXPECT_LT(ratio, 4.2) << k << ": " << gaps[k] << " / " << gaps[k + 1];
  }
}

TEST(Nmpc, ZeroErrorStaysZeroOnAStraightLine) {
  const model::Reference ref = MakeReference(0.0);
  NmpcController c(control::ControllerOptions{}, ref, 1.0);
  const control::Measurement m = At(ref, 5.0, model::State::Zero());
  c.Reset(m);
  for (int k = 0; k < 2; ++k) {
    const control::StepResult& r = c.Step(m);
    EXPECT_EQ(r.qp.status, qp::QpStatus::kSolved);
    EXPECT_LT(r.model_force.norm(), 1e-5) << r.model_force.transpose();
    EXPECT_LT(c.predicted().cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(Nmpc, RegistersWithTheFactory) {
  RegisterNmpc();
  RegisterNmpc();  // idempotent
  int count = 0;
  for (const control::ControllerEntry& e : control::Controllers())
    count += e.name == std::string("nmpc");
  EXPECT_EQ(count, 1);
  const model::Reference ref = MakeReference(0.0);
  const std::unique_ptr<control::Controller> c =
      control::MakeController("nmpc", control::ControllerOptions{}, ref, 1.0, {});
  EXPECT_EQ(c->name(), "nmpc");
  control::ControllerOptions bad;
  bad.horizon.control_steps = 20;  // > H_p
  EXPECT_THROW(NmpcController(bad, ref, 1.0), InputError);
}

}  // namespace
}  // namespace fmpc::nmpc
