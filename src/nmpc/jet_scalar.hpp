// Constants of nested ceres::Jet type, whose constructor from a double is
// explicit only one level deep (model::ScalarOf's customisation point).
#pragma once

#include <ceres/jet.h>

#include "fmpc/model/tracking_model.hpp"

namespace fmpc::model {

template <class S, int N>
struct ScalarOf<ceres::Jet<S, N>> {
  static ceres::Jet<S, N> Of(double v) { return ceres::Jet<S, N>(ScalarOf<S>::Of(v)); }
};

}  // namespace fmpc::model

namespace fmpc::nmpc::internal {

/// Value, gradient and Hessian of a scalar function f of N variables at z by
/// forward-over-forward Jets (exact up to round-off).
template <int N, class F>
void SecondOrder(const F& f, const Eigen::Matrix<double, N, 1>& z, double* value,
                 Eigen::Matrix<double, N, 1>* gradient, Eigen::Matrix<double, N, N>* hessian) {
  using Inner = ceres::Jet<double, N>;
  using Outer = ceres::Jet<Inner, N>;
  Eigen::Matrix<Outer, N, 1> zj;
  for (int k = 0; k < N; ++k) zj(k) = Outer(Inner(z(k), k), k);
  const Outer r = f(zj);
  if (value != nullptr) *value = r.a.a;
  if (gradient != nullptr) *gradient = r.a.v;
  if (hessian != nullptr) {
    for (int k = 0; k < N; ++k) hessian->row(k) = r.v[k].v.transpose();
  }
}

}  // namespace fmpc::nmpc::internal
