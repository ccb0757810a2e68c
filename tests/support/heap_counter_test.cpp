// The heap counter itself must see heap calls, or every "no heap use" test
// built on it could not fail.
#include "support/heap_counter.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <memory>
#include <vector>

namespace fmpc::testing {
namespace {

TEST(HeapCounter, SeesOperatorNew) {
  HeapCounter counter;
  auto p = std::make_unique<double>(1.0);
  EXPECT_GE(counter.count(), 1u);
  EXPECT_EQ(*p, 1.0);
}

TEST(HeapCounter, SeesVectorGrowth) {
  HeapCounter counter;
  std::vector<int> v;
  v.push_back(1);
  EXPECT_GE(counter.count(), 1u);
}

TEST(HeapCounter, SeesEigenDynamicMatrix) {
  Eigen::Index n = 7;
  HeapCounter counter;
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(n, n);
  EXPECT_GE(counter.count(), 1u);
  EXPECT_EQ(m(3, 3), 1.0);
}

TEST(HeapCounter, SilentForFixedSizeWork) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Random();
  HeapCounter counter;
  Eigen::Matrix3d b = a * a.transpose();
  EXPECT_EQ(counter.count(), 0u);
  EXPECT_GE(b.trace(), 0.0);
}

}  // namespace
}  // namespace fmpc::testing
