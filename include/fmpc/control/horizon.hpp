// The horizon, condensing and cost code shared by the FMPC and the LTV MPC.
// They differ only in the prediction model they feed in and the constraint
// rows they set.
//
// Prediction model over the horizon, i = 0 .. Hp−1 (5 states, 3 inputs):
//
//   x_{i+1} = A_i x_i + B_i u_i + d_i,    u_i = U_{min(i, Hc−1)}   (input blocking)
//
// condensed to x_i = Φ_i x_0 + Γ_i U + D_i. Decision vector z = [U_0 .. U_{Hc−1}, ξ_1 .. ξ_F]
// (3 Hc inputs, then one non-negative slack per constraint family). Cost:
//
//   ½ Σ_{i=1..Hp} Σ_k q_k (x_i[t_k])²  +  ½ Σ_{i∈I} (u_i − u*_i)ᵀ R (u_i − u*_i)  +  Σ_f ρ_f ξ_f
//
// where t_k are the three tracked state indices (the errors e, ψ̃, ṽ), and I is
// i = 0..Hc−1 (the free moves only; the default, as the paper's text says) or
// i = 0..Hp−1 (every applied input, as (25) and DESIGN.md print it; with input
// blocking the held move then counts Hp−Hc+1 times). docs/theory.md §5.2. Soft constraints, i
// = 1..Hp, family f:
//
//   | a_{f,i} x_i + b_{f,i} | ≤ lim_{f,i} + ξ_f
//
// become two QP rows each; the slack rows 0 ≤ ξ_f come last. The QP is
// `min ½ zᵀHz + gᵀz s.t. l ≤ Cz ≤ u`. All storage is sized at construction.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "fmpc/common/options.hpp"

namespace fmpc::control {

using Vector5d = Eigen::Matrix<double, 5, 1>;
using Matrix5d = Eigen::Matrix<double, 5, 5>;
using Matrix53d = Eigen::Matrix<double, 5, 3>;
using RowVector5d = Eigen::Matrix<double, 1, 5>;

enum class InputCostHorizon { kPrediction, kControl };
inline constexpr ChoiceName<InputCostHorizon> kInputCostHorizonNames[] = {
    {"prediction", InputCostHorizon::kPrediction}, {"control", InputCostHorizon::kControl}};

struct HorizonOptions {
  int prediction_steps = 10;  ///< H_p
  int control_steps = 1;      ///< H_c ≤ H_p; the last move is held to the end
  double sample_time = 0.05;  ///< T_s [s]
  InputCostHorizon input_cost =
      InputCostHorizon::kControl;  ///< inputs the R term sums (docs/theory.md)

  template <class Self, class V>
  static void VisitFields(Self& self, V& v) {
    v.Field("prediction_steps", self.prediction_steps,
            {.unit = "-", .doc = "prediction horizon H_p", .min = 1, .max = 200});
    v.Field("control_steps", self.control_steps,
            {.unit = "-", .doc = "control horizon H_c (<= H_p)", .min = 1, .max = 200});
    v.Field("sample_time", self.sample_time,
            {.unit = "s", .doc = "MPC sample time T_s", .min = 1e-3, .max = 1.0});
    v.Choice("input_cost", self.input_cost, std::span(kInputCostHorizonNames),
             {.doc = "input cost over every applied input (prediction) or the free moves"});
  }
  void Validate() const;
};

/// The rows t_k of the prediction state that the cost weighs, in the order
/// of the weights q: the tracked errors e, ψ̃, ṽ. Of<X>() reads them from a
/// typed state (model::State or model::FlatState, which both name them kE,
/// kPsi, kV).
struct TrackedRows {
  int e = 0;    ///< row of the lateral error e (weight q(0))
  int psi = 0;  ///< row of the heading error ψ̃ (weight q(1))
  int v = 0;    ///< row of the speed error ṽ (weight q(2))

  template <class X>
  [[nodiscard]] static constexpr TrackedRows Of() noexcept {
    return {static_cast<int>(X::kE), static_cast<int>(X::kPsi), static_cast<int>(X::kV)};
  }
};

/// The constraint structure of a horizon, fixed at construction. Rows of C,
/// in this order (the first two groups are the paper's):
///   2·families·H_p  soft state rows, a pair per family and step 1..H_p
///   families        ξ_f ≥ 0
///   2·rate_rows     soft input rows sharing one slack ξ_r (force rates)
///   1 if rate_rows  ξ_r ≥ 0
///   input_rows      hard input rows (force limits)
struct HorizonLayout {
  int families = 0;    ///< soft state-constraint families (one slack each)
  int rate_rows = 0;   ///< soft input rows (one shared slack when > 0)
  int input_rows = 0;  ///< hard input rows

  [[nodiscard]] int slacks() const { return families + (rate_rows > 0 ? 1 : 0); }
};

/// Whether the stage-wise (Riccati) factorisation applies to a horizon:
/// H_c = H_p (each block of U is one stage's input) and no lag model.
/// docs/qp.md §3.2. The one rule for Horizon::StageWise() and the options.
[[nodiscard]] constexpr bool StageWiseApplies(int control_steps, int prediction_steps,
                                              bool lag_model) noexcept {
  return control_steps == prediction_steps && !lag_model;
}

/// The condensing workspace of one MPC. Its structure (H_p, H_c, the
/// layout, the tracked rows, the input-cost horizon) is fixed at
/// construction; the step models, the condensed matrices and the QP arrays
/// are rewritten by the calls below.
class Horizon {
 public:
  /// `tracked` = the three state rows whose squares the Q weights weigh (each
  /// in 0..4); `layout` = the constraint rows. Checks `options`
  /// (CheckOptions); throws InputError naming the field.
  Horizon(const HorizonOptions& options, TrackedRows tracked, HorizonLayout layout);

  int hp() const { return hp_; }
  int hc() const { return hc_; }
  int families() const { return layout_.families; }
  const HorizonLayout& layout() const { return layout_; }
  /// Slack variables: one per family, one for the rate rows (the tail of z).
  int slacks() const { return layout_.slacks(); }
  int num_variables() const { return 3 * hc_ + slacks(); }
  int num_rows() const {
    return StateRows() + layout_.families + 2 * layout_.rate_rows +
           (layout_.rate_rows > 0 ? 1 : 0) + layout_.input_rows;
  }
  /// Which block of U input i uses.
  int Block(int i) const { return i < hc_ ? i : hc_ - 1; }

  /// Sets step i's model (i = 0 .. Hp−1): x_{i+1} = A x_i + B U_b(i) + B1 a_i + d,
  /// a_i the lag state of the applied input (SetLag; b1 = 0 without a lag).
  /// Call for every i, then Condense().
  void SetStepModel(int i, const Matrix5d& a, const Matrix53d& b, const Vector5d& d,
                    const Matrix53d& b1 = Matrix53d::Zero());
  /// The same model at every step (the FMPC): SetStepModel for all i + Condense().
  void SetConstantModel(const Matrix5d& a, const Matrix53d& b, const Vector5d& d,
                        const Matrix53d& b1 = Matrix53d::Zero());
  /// A first-order lag of the applied input, per channel, sampled exactly:
  /// a_{i+1} = α a_i + (1 − α) U_b(i) (docs/theory.md §10.3). Call once, before
  /// the first Condense().
  void SetLag(const Eigen::Vector3d& alpha);
  /// Φ, Γ, D (and with a lag Ψ; always G) from the step models.
  void Condense();

  /// H from Γ, q (3 tracked-state weights) and R = diag(r). Call after
  /// Condense() when the model changed; it does not depend on x_0.
  void BuildHessian(const Eigen::Vector3d& q, const Eigen::Vector3d& r);

  /// Whether the stage-wise (Riccati) factorisation applies (StageWiseApplies).
  bool StageWise() const { return StageWiseApplies(hc_, hp_, lag_); }
  /// BuildHessian's H (StageWise() only), built in O(H_p²) from the open-loop
  /// cost-to-go W_i = Q + A_iᵀW_{i+1}A_i (H_ij = B_iᵀW_{i+1}Γ_{i+1,j}, i ≥ j),
  /// and its stage-wise factor from the backward Riccati recursion
  /// P_Hp = Q, Re_k = R + B_kᵀP_{k+1}B_k = U_kU_kᵀ (U_k upper triangular),
  /// K_k = Re_k⁻¹B_kᵀP_{k+1}A_k, P_k = Q + (A_k − B_kK_k)ᵀP_{k+1}(A_k − B_kK_k) + K_kᵀRK_k:
  /// H_uu = F Fᵀ with F = Tᵀ blockdiag(U_k) upper triangular (T block unit
  /// lower triangular, T_kj = K_kΓ_kj) and J = F⁻ᵀ = T⁻¹ blockdiag(U_k⁻ᵀ) lower
  /// triangular, T⁻¹ from the closed-loop transition A_k − B_kK_k. Q = diag(q)
  /// on the tracked rows, R = diag(r). O(H_p²) in all; no heap use.
  void BuildHessianFactored(const Eigen::Vector3d& q, const Eigen::Vector3d& r);
  /// F and J = F⁻ᵀ (3H_c × 3H_c) of the last BuildHessianFactored.
  const Eigen::MatrixXd& Factor() const { return factor_; }
  const Eigen::MatrixXd& InverseFactor() const { return inverse_factor_; }

  /// Free response Φ x_0 + D + G d and the gradient g for x_0, the
  /// input references u*_i (column i of u_ref, i = 0..Hp−1), q, r, the slack
  /// penalties ρ and a known input offset d added to every applied input
  /// (x_{i+1} = A_i x_i + B_i (U_b(i) + d) + d_i; the offset-free MPCs' d̂).
  /// With a lag, the free response also has Ψ a_0 for the lag state a_0.
  void BuildGradient(const Vector5d& x0, const Eigen::Ref<const Eigen::Matrix3Xd>& u_ref,
                     const Eigen::Vector3d& q, const Eigen::Vector3d& r,
                     const Eigen::Ref<const Eigen::VectorXd>& rho,
                     const Eigen::Vector3d& input_offset = Eigen::Vector3d::Zero(),
                     const Eigen::Vector3d& lag_state = Eigen::Vector3d::Zero());

  /// Constraint family f at step i (1..Hp): lo − ξ_f ≤ a x_i + b ≤ hi + ξ_f.
  /// Uses the free response of the last BuildGradient. A family left unset at
  /// some i is inactive there.
  void SetConstraint(int f, int i, const RowVector5d& a, double b, double lo, double hi);
  /// Soft input row k (0..rate_rows−1): lo − ξ_r ≤ w·U_j − w_prev·U_{j−1} ≤ hi + ξ_r,
  /// with the U_{j−1} term absent for j = 0 (the caller moves the previous
  /// applied input into lo, hi).
  void SetRateRow(int k, int j, const Eigen::RowVector3d& w, const Eigen::RowVector3d& w_prev,
                  double lo, double hi);
  /// Hard input row k (0..input_rows−1): lo ≤ w·U_j ≤ hi.
  void SetInputRow(int k, int j, const Eigen::RowVector3d& w, double lo, double hi);
  /// Makes every constraint row inactive (call at the start of each step).
  void ClearConstraints();
  /// Ends a step's constraint rows: zeroes the state rows left unset since
  /// ClearConstraints. C() is the step's matrix after this call.
  void FinishConstraints();
  /// The rows of C changed since the last AcknowledgeRows(true), each once
  /// (valid unless AllRowsChanged()). A state pair set again with the same a
  /// on the same Γ keeps its row; every Condense() changes all rows.
  std::span<const int> ChangedRows() const { return changed_rows_; }
  bool AllRowsChanged() const { return all_rows_changed_; }
  /// The leading part of C row `row` that the Set* calls write (contiguous):
  /// the entries after it are those of construction (Γ_i's zero causal tail
  /// beyond block Block(i−1) for a state row of step i, the slack columns
  /// for every row), so a consumer that holds the whole row once needs only
  /// this head of a changed row (qp::QpSolver::UpdateConstraintRowHead). The
  /// two rows of a state pair have one head: both views read the first row's.
  Eigen::Map<const Eigen::VectorXd> RowHead(int row) const {  // 0 ≤ row < num_rows()
    const bool state = row < StateRows();
    return {ct_.col(state ? row & ~1 : row).data(), row_head_[static_cast<std::size_t>(row)]};
  }
  /// Whether every C row set since ClearConstraints is finite. The rows not
  /// set since then are zero or the constant slack rows, or were set with
  /// the same a on the same Γ before (finite if the consumer took them), so
  /// after FinishConstraints a true here means the changed rows are finite.
  bool RowsFinite() const { return rows_finite_; }
  /// The consumer of C has taken the changes (sent = true) or has not
  /// (false: the next step reports every row changed).
  void AcknowledgeRows(bool sent);

  /// The receding-horizon guess of the next active set (−1 / 0 / +1 per row,
  /// as qp::QpSolver::active_set) from the last one: every per-stage group
  /// moves forward by one stage — the state rows by one step i, the rate
  /// rows by one block of U, the input rows by one step of
  /// `input_rows_per_step` rows — and its last stage keeps its own state;
  /// the slack rows ξ ≥ 0 keep theirs. No heap use.
  void ShiftActiveSet(std::span<const std::int8_t> last, int input_rows_per_step,
                      std::span<std::int8_t> next) const;

  /// The predicted states x_1..x_Hp (columns) for a decision vector z.
  void Predict(const Eigen::Ref<const Eigen::VectorXd>& z,
               Eigen::Matrix<double, 5, Eigen::Dynamic>& states) const;

  const Eigen::MatrixXd& H() const { return h_; }
  const Eigen::VectorXd& g() const { return g_; }
  /// C is stored transposed (a row of C is a contiguous column of Cᵀ).
  Eigen::Transpose<const Eigen::MatrixXd> C() const { return ct_.transpose(); }
  const Eigen::MatrixXd& CT() const { return ct_; }
  const Eigen::VectorXd& l() const { return l_; }
  const Eigen::VectorXd& u() const { return u_; }
  /// Φ_i, Γ_i of step i = 1..Hp (rows 5(i−1) .. 5i−1 of the stacks).
  const Eigen::MatrixXd& Phi() const { return phi_; }
  const Eigen::MatrixXd& Gamma() const { return gamma_; }
  const Eigen::VectorXd& FreeResponse() const { return free_; }

 private:
  void CondenseLag();     // the lag terms of Γ and Ψ (Condense with SetLag)
  void TransposeGamma();  // Γᵀ by stage (Condense; SetConstraint reads it)
  void GatherTracked();   // S from Γᵀ (Condense; BuildHessian when StageWise())
  // BuildHessianFactored's parts: the backward recursions (stage_), H, F, J.
  void RiccatiBackward(const Eigen::Vector3d& q, const Eigen::Vector3d& r);
  void StageWiseHessian(const Eigen::Vector3d& r);
  void StageWiseFactor();
  void StageWiseInverseFactor();
  void StageWiseGradient(const Eigen::Vector3d& q);  // g_U by the adjoint recursion
  // Per stage k of the Riccati recursion (BuildHessianFactored).
  struct RiccatiStage {
    Eigen::Matrix<double, 3, 5> bw;  // B_kᵀ W_{k+1} (open-loop cost-to-go)
    Eigen::Matrix<double, 3, 5> k;   // K_k
    Eigen::Matrix3d u;               // U_k: Re_k = U_k U_kᵀ, upper triangular
    Eigen::Matrix3d u_inv_t;         // U_k⁻ᵀ (lower triangular)
    Eigen::Matrix<double, 5, 3> ku;  // K_kᵀ U_k (F's off-diagonal blocks)
    Matrix5d a_cl;                   // A_k − B_k K_k
  };
  static constexpr int kPanelBlocks = 8;  // block columns of H per product (BuildHessian)
  void MarkChanged(int row);              // adds row to ChangedRows
  // Zeroes the input blocks that rows row..row+pairs−1 used (blocks[k]: the
  // block j of input row k, j − 1 too for j > 0; −1: none).
  void ClearInputBlocks(int row, std::vector<int>& blocks, int k, int pairs);
  int StateRows() const { return 2 * layout_.families * hp_; }  // the state pairs come first
  int RateRow(int k) const;   // first row of soft input pair k (k = rate_rows: its ξ_r ≥ 0 row)
  int InputRow(int k) const;  // hard input row k
  const int hp_, hc_;
  const HorizonLayout layout_;
  const std::array<int, 3> tracked_;  // rows t_0..t_2 of TrackedRows, in the order of q
  const InputCostHorizon input_cost_;
  std::vector<Matrix5d> a_;
  std::vector<Matrix53d> b_;
  std::vector<Matrix53d> b1_;  // lag-state input of each step (zero without a lag)
  std::vector<Vector5d> d_;
  bool lag_ = false;
  Eigen::Vector3d alpha_ = Eigen::Vector3d::Zero();
  Eigen::MatrixXd lambda_;  // 3 × 3Hc: the lag state's dependence on U (Condense's scratch)
  Eigen::MatrixXd carried_, carried_next_;  // 5 × 3Hc: the lag terms of Γ_i (scratch)
  Eigen::Matrix<double, Eigen::Dynamic, 3>
      psi_;  // 5Hp × 3: the states' dependence on the initial lag state a_0
  Eigen::Matrix<double, Eigen::Dynamic, 3>
      gd_;                   // 5Hp × 3: on a constant input offset d added to every applied input
  Eigen::MatrixXd phi_;      // 5Hp × 5
  Eigen::MatrixXd gamma_;    // 5Hp × 3Hc
  Eigen::MatrixXd gamma_t_;  // 3Hc × 5Hp: Γᵀ, column 5(i−1) + k = row k of Γ_i (causal part)
  Eigen::VectorXd dstack_;   // 5Hp
  Eigen::VectorXd free_;     // 5Hp: Φ x0 + D
  Eigen::MatrixXd tracked_t_;  // Sᵀ: 3Hc × 3Hp (the gradient's product)
  // S: 3Hp × 3Hc, the tracked rows of Γ (row 3i + k: t_k of Γ_{i+1}); diag(q) S; diag(q) f.
  Eigen::MatrixXd tracked_gamma_, weighted_gamma_;
  Eigen::VectorXd tracked_free_;  // 3Hp: q_k times the tracked rows of the free response
  Eigen::MatrixXd h_, ct_;        // H; Cᵀ (num_variables × num_rows)
  // Stage-wise factor (sized only when H_c = H_p): F, J = F⁻ᵀ (3Hc × 3Hc) and
  // the stages.
  Eigen::MatrixXd factor_, inverse_factor_;
  std::vector<RiccatiStage> stage_;
  Eigen::VectorXd g_, l_, u_;
  Eigen::VectorXi block_count_;  // per block of U: how many weighted inputs use it
  // Constraint-row bookkeeping (per state pair p = f·Hp + i − 1): the a of its
  // C rows, whether C holds them (live) and whether this step set them.
  std::vector<RowVector5d> pair_a_;
  std::vector<std::uint8_t> pair_live_, pair_set_;
  std::vector<int> rate_block_, input_block_;  // the block j each rate/input row uses (−1: none)
  std::vector<std::uint8_t> row_changed_;      // row is in changed_rows_
  std::vector<int> row_head_;                  // RowHead's length per row
  std::vector<int> changed_rows_;
  bool all_rows_changed_ = true;
  bool rows_finite_ = true;  // RowsFinite()
};

}  // namespace fmpc::control
