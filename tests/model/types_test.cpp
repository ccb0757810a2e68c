// The model's vectors are distinct types: a tracking state is not a flat
// state, a force is not a flat input, while Eigen arithmetic and expressions
// still convert to each of them.
#include "fmpc/model/types.hpp"

#include <gtest/gtest.h>

#include <type_traits>

namespace fmpc::model {
namespace {

static_assert(!std::is_convertible_v<State, FlatState>);
static_assert(!std::is_convertible_v<FlatState, State>);
static_assert(!std::is_constructible_v<State, const FlatState&>);
static_assert(!std::is_assignable_v<State&, const FlatState&>);
static_assert(!std::is_convertible_v<Input, FlatInput>);
static_assert(!std::is_convertible_v<FlatInput, Input>);
static_assert(!std::is_assignable_v<FlatInput&, const Input&>);
// Expressions (sums, blocks, plain Eigen vectors) convert.
static_assert(std::is_convertible_v<Eigen::Matrix<double, 5, 1>, State>);
static_assert(std::is_convertible_v<Eigen::Matrix<double, 5, 1>, FlatState>);
static_assert(std::is_convertible_v<Eigen::Vector3d, Input>);
static_assert(!std::is_convertible_v<Eigen::Vector3d, State>);  // sizes must match
static_assert(!std::is_convertible_v<Eigen::Matrix<double, 5, 1>, Input>);
static_assert(sizeof(State) == 5 * sizeof(double) && sizeof(Input) == 3 * sizeof(double));

// Overloads on the two states pick by type.
int Kind(const State&) { return 1; }
int Kind(const FlatState&) { return 2; }

int Size(const State&) { return 5; }
int Size(const Input&) { return 3; }

TEST(Types, OverloadsPickTheStateKind) {
  EXPECT_EQ(Kind(State()), 1);
  EXPECT_EQ(Kind(FlatState()), 2);
  EXPECT_EQ(Size(Eigen::Vector3d::Zero()), 3);  // a plain expression picks by size
  EXPECT_EQ(Size(Eigen::Matrix<double, 5, 1>::Zero()), 5);
}

TEST(Types, AccessorsNameTheCoordinates) {
  const State x(1.0, 2.0, 3.0, 4.0, 5.0);
  EXPECT_EQ(x.e(), x(State::kE));
  EXPECT_EQ(x.psi(), 2.0);
  EXPECT_EQ(x.v(), 3.0);
  EXPECT_EQ(x.vy(), 4.0);
  EXPECT_EQ(x.gamma(), 5.0);
  FlatState xp;
  EXPECT_TRUE(xp.isZero(0.0));  // default: zero
  xp.e() = 1.0;
  xp.de() = 2.0;
  xp.psi() = 3.0;
  xp.dpsi() = 4.0;
  xp.v() = 5.0;
  EXPECT_EQ(xp, FlatState(1.0, 2.0, 3.0, 4.0, 5.0));
  EXPECT_EQ(xp(FlatState::kV), 5.0);
  const Input u(1.0, 2.0, 3.0);
  EXPECT_EQ(u.fx() + u.fy() + u.mz(), 6.0);
  EXPECT_EQ(u(Input::kMz), 3.0);
  const FlatInput nu(1.0, 2.0, 3.0);
  EXPECT_EQ(nu.dde(), nu(FlatInput::kDde));
  EXPECT_EQ(nu.ddpsi(), 2.0);
  EXPECT_EQ(nu.dv(), 3.0);
}

TEST(Types, ArithmeticYieldsTheSameKind) {
  const State a(1.0, 2.0, 3.0, 4.0, 5.0);
  const State b = a + 0.5 * a;
  EXPECT_EQ(b.gamma(), 7.5);
  Eigen::Matrix<double, 5, Eigen::Dynamic> columns(5, 2);
  columns.col(1) = b;
  const State c = columns.col(1);
  EXPECT_EQ(c, b);
}

}  // namespace
}  // namespace fmpc::model
