// The multiple-shooting NLP of one NMPC sample and its IPOPT adapter
// (include/fmpc/nmpc/nmpc.hpp states the problem). Private to fmpc::nmpc.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fmpc/control/common_cost.hpp"
#include "fmpc/model/types.hpp"

namespace fmpc::nmpc::internal {

/// One soft-constraint family: lo_i − ξ ≤ x_i[state] ≤ hi_i + ξ, i = 1..Hp.
struct SoftFamily {
  int state = 0;           ///< row of the tracking state it bounds
  std::vector<double> lo;  ///< lo_i, i = 1..Hp (index i − 1)
  std::vector<double> hi;
};

/// A hard linear row lo ≤ a·u_move ≤ hi on one free move (force limits).
struct InputRow {
  int move = 0;
  Eigen::RowVector3d a = Eigen::RowVector3d::Zero();
  double lo = 0.0, hi = 0.0;
};

/// Everything one solve needs, fixed during the solve.
struct Problem {
  int hp = 1, hc = 1;
  double sample_time = 0.05;
  bool input_cost_prediction = false;  ///< R over i = 0..Hp−1 (else the free moves)
  model::ModelParams params;
  control::CommonCostWeights weights;
  model::State x0;
  std::vector<model::ReferencePoint> refs;  ///< s_0 .. s_Hp
  Eigen::Matrix3Xd u_ref;  ///< u*_i − d̂, i = 0..Hp−1 (the offset-free target)
  /// d̂: the estimated input disturbance, added to every move in Φ (offset_free).
  Eigen::Vector3d d_hat = Eigen::Vector3d::Zero();
  std::vector<SoftFamily> families;
  std::vector<InputRow> input_rows;

  [[nodiscard]] int Block(int i) const { return i < hc ? i : hc - 1; }
  [[nodiscard]] int num_variables() const {
    return 5 * hp + 3 * hc + static_cast<int>(families.size());
  }
  [[nodiscard]] int X(int i) const { return 5 * (i - 1); }  ///< x_i, i = 1..Hp
  [[nodiscard]] int U(int j) const { return 5 * hp + 3 * j; }
  [[nodiscard]] int Slack(int f) const { return 5 * hp + 3 * hc + f; }
  /// The inputs the R term weighs: i = 0..Hp−1 or 0..Hc−1.
  [[nodiscard]] int weighted_inputs() const { return input_cost_prediction ? hp : hc; }
};

/// The common cost of decision vector w (the NLP's objective).
[[nodiscard]] double Objective(const Problem& p, const Eigen::VectorXd& w);

/// IPOPT's outcome.
struct SolveOutcome {
  Eigen::VectorXd w;       ///< the returned decision vector
  Eigen::VectorXd lambda;  ///< constraint multipliers (IPOPT's sign convention)
  double objective = 0.0;
  int iterations = 0;
  bool converged = false;  ///< Solve_Succeeded (tol reached)
  bool finite = false;     ///< w is finite
};

/// Solves from the starting point w0 (IPOPT tol kTolerance). Never throws.
[[nodiscard]] SolveOutcome Solve(const Problem& p, const Eigen::VectorXd& w0) noexcept;

}  // namespace fmpc::nmpc::internal
