#include "transcription.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <exception>

#include "fmpc/nmpc/nmpc.hpp"
#include "jet_scalar.hpp"

namespace fmpc::nmpc::internal {

namespace {

using Ipopt::Index;
using Ipopt::Number;
using Vector3 = Eigen::Matrix<double, 3, 1>;
using Vector5 = Eigen::Matrix<double, 5, 1>;

constexpr double kInfinity = 1e20;  // IPOPT reads |bound| ≥ 1e19 as none

double Bounded(double v) { return std::max(-kInfinity, std::min(kInfinity, v)); }

// The objective's terms as functions of one stage's variables, for any
// scalar type: the common cost (control/common_cost.hpp).
struct TrackingTerm {
  const control::CommonCostWeights* w;
  template <class T>
  T operator()(const Eigen::Matrix<T, 5, 1>& x) const {
    return control::TrackingStageCost<T>(*w, x);
  }
};
struct InputTerm {
  const Problem* p;
  int j;
  template <class T>
  T operator()(const Eigen::Matrix<T, 3, 1>& u) const {
    T sum = model::ScalarOf<T>::Of(0.0);
    for (int i = 0; i < p->weighted_inputs(); ++i) {
      if (p->Block(i) == j) sum += control::InputStageCost<T>(p->weights, u, p->u_ref.col(i));
    }
    return sum;
  }
};

int SoftRowsBegin(const Problem& p) { return 5 * p.hp; }
int InputRowsBegin(const Problem& p) {
  return SoftRowsBegin(p) + 2 * static_cast<int>(p.families.size()) * p.hp;
}

class Nlp final : public Ipopt::TNLP {
 public:
  Nlp(const Problem& p, const Eigen::VectorXd& w0, SolveOutcome& out) : p_(p), w0_(w0), out_(out) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = p_.num_variables();
    m = InputRowsBegin(p_) + static_cast<int>(p_.input_rows.size());
    nnz_jac = 0;
    for (int i = 0; i < p_.hp; ++i) nnz_jac += 5 + 15 + (i > 0 ? 25 : 0);
    nnz_jac += 4 * static_cast<int>(p_.families.size()) * p_.hp;
    nnz_jac += 3 * static_cast<int>(p_.input_rows.size());
    nnz_h = 3 * p_.hp + 3 * p_.hc;
    for (int i = 0; i < p_.hp; ++i) nnz_h += i > 0 ? 36 : 6;
    style = TNLP::C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index k = 0; k < n; ++k) {
      x_l[k] = -kInfinity;
      x_u[k] = kInfinity;
    }
    for (int f = 0; f < static_cast<int>(p_.families.size()); ++f) x_l[p_.Slack(f)] = 0.0;
    for (Index r = 0; r < m; ++r) {
      g_l[r] = -kInfinity;
      g_u[r] = kInfinity;
    }
    for (int r = 0; r < 5 * p_.hp; ++r) g_l[r] = g_u[r] = 0.0;  // x_{i+1} − Φ = 0
    int r = SoftRowsBegin(p_);
    for (const SoftFamily& fam : p_.families) {
      for (int i = 1; i <= p_.hp; ++i, r += 2) {
        g_l[r] = Bounded(fam.lo[static_cast<std::size_t>(i - 1)]);      // g + ξ ≥ lo
        g_u[r + 1] = Bounded(fam.hi[static_cast<std::size_t>(i - 1)]);  // g − ξ ≤ hi
      }
    }
    for (const InputRow& row : p_.input_rows) {
      g_l[r] = Bounded(row.lo);
      g_u[r++] = Bounded(row.hi);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (init_x) Eigen::Map<Eigen::VectorXd>(x, n) = w0_;
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    obj = Objective(p_, Eigen::Map<const Eigen::VectorXd>(x, n));
    return std::isfinite(obj);
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    const Eigen::Map<const Eigen::VectorXd> w(x, n);
    Eigen::Map<Eigen::VectorXd> g(grad, n);
    g.setZero();
    for (int i = 1; i <= p_.hp; ++i) {
      Vector5 gi;
      SecondOrder<5>(TrackingTerm{&p_.weights}, Vector5(w.segment<5>(p_.X(i))), nullptr, &gi,
                     nullptr);
      g.segment<5>(p_.X(i)) = gi;
    }
    for (int j = 0; j < p_.hc; ++j) {
      Vector3 gj;
      SecondOrder<3>(InputTerm{&p_, j}, Vector3(w.segment<3>(p_.U(j))), nullptr, &gj, nullptr);
      g.segment<3>(p_.U(j)) = gj;
    }
    for (int f = 0; f < static_cast<int>(p_.families.size()); ++f) {
      g(p_.Slack(f)) = p_.weights.slack_penalty;
    }
    return g.allFinite();
  }

  bool eval_g(Index n, const Number* x, bool, Index, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> w(x, n);
    for (int i = 0; i < p_.hp; ++i) {
      const Vector5 xi = i == 0 ? Vector5(p_.x0) : Vector5(w.segment<5>(p_.X(i)));
      const Vector3 u = w.segment<3>(p_.U(p_.Block(i))) + p_.d_hat;
      const Vector5 next = ShootingStep<double>(xi, u, p_.refs[static_cast<std::size_t>(i)],
                                                p_.params, p_.sample_time);
      Eigen::Map<Vector5>(g + 5 * i) = w.segment<5>(p_.X(i + 1)) - next;
    }
    int r = SoftRowsBegin(p_);
    for (int f = 0; f < static_cast<int>(p_.families.size()); ++f) {
      const int state = p_.families[static_cast<std::size_t>(f)].state;
      for (int i = 1; i <= p_.hp; ++i, r += 2) {
        g[r] = w(p_.X(i) + state) + w(p_.Slack(f));
        g[r + 1] = w(p_.X(i) + state) - w(p_.Slack(f));
      }
    }
    for (const InputRow& row : p_.input_rows) g[r++] = row.a.dot(w.segment<3>(p_.U(row.move)));
    return true;
  }

  bool eval_jac_g(Index n, const Number* x, bool, Index, Index, Index* rows, Index* cols,
                  Number* values) override {
    int k = 0;
    auto put = [&](int r, int c, double v) {
      if (values == nullptr) {
        rows[k] = r;
        cols[k] = c;
      } else {
        values[k] = v;
      }
      ++k;
    };
    const bool structure = values == nullptr;
    Eigen::VectorXd w;
    if (!structure) w = Eigen::Map<const Eigen::VectorXd>(x, n);
    for (int i = 0; i < p_.hp; ++i) {
      Eigen::Matrix<double, 5, 8> jac = Eigen::Matrix<double, 5, 8>::Zero();
      if (!structure) {
        const model::State xi = i == 0 ? Vector5(p_.x0) : Vector5(w.segment<5>(p_.X(i)));
        const model::Input u = w.segment<3>(p_.U(p_.Block(i))) + p_.d_hat;
        jac = ShootingJacobian(xi, u, p_.refs[static_cast<std::size_t>(i)], p_.params,
                               p_.sample_time);
      }
      const int u = p_.U(p_.Block(i));
      for (int a = 0; a < 5; ++a) {
        put(5 * i + a, p_.X(i + 1) + a, 1.0);
        if (i > 0) {
          for (int b = 0; b < 5; ++b) put(5 * i + a, p_.X(i) + b, -jac(a, b));
        }
        for (int b = 0; b < 3; ++b) put(5 * i + a, u + b, -jac(a, 5 + b));
      }
    }
    int r = SoftRowsBegin(p_);
    for (int f = 0; f < static_cast<int>(p_.families.size()); ++f) {
      const int state = p_.families[static_cast<std::size_t>(f)].state;
      for (int i = 1; i <= p_.hp; ++i, r += 2) {
        put(r, p_.X(i) + state, 1.0);
        put(r, p_.Slack(f), 1.0);
        put(r + 1, p_.X(i) + state, 1.0);
        put(r + 1, p_.Slack(f), -1.0);
      }
    }
    for (const InputRow& row : p_.input_rows) {
      for (int b = 0; b < 3; ++b) put(r, p_.U(row.move) + b, row.a(b));
      ++r;
    }
    return true;
  }

  bool eval_h(Index n, const Number* x, bool, Number sigma, Index, const Number* lambda, bool,
              Index, Index* rows, Index* cols, Number* values) override {
    const bool structure = values == nullptr;
    int k = 0;
    auto put = [&](int r, int c, double v) {
      if (structure) {
        rows[k] = r;
        cols[k] = c;
      } else {
        values[k] = v;
      }
      ++k;
    };
    Eigen::VectorXd w;
    if (!structure) w = Eigen::Map<const Eigen::VectorXd>(x, n);
    constexpr int kTracked[3] = {static_cast<int>(model::State::kE),
                                 static_cast<int>(model::State::kPsi),
                                 static_cast<int>(model::State::kV)};
    for (int i = 1; i <= p_.hp; ++i) {
      Eigen::Matrix<double, 5, 5> h = Eigen::Matrix<double, 5, 5>::Zero();
      if (!structure) {
        SecondOrder<5>(TrackingTerm{&p_.weights}, Vector5(w.segment<5>(p_.X(i))), nullptr, nullptr,
                       &h);
      }
      for (int t : kTracked) put(p_.X(i) + t, p_.X(i) + t, sigma * h(t, t));
    }
    for (int j = 0; j < p_.hc; ++j) {
      Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
      if (!structure) {
        SecondOrder<3>(InputTerm{&p_, j}, Vector3(w.segment<3>(p_.U(j))), nullptr, nullptr, &h);
      }
      for (int b = 0; b < 3; ++b) put(p_.U(j) + b, p_.U(j) + b, sigma * h(b, b));
    }
    for (int i = 0; i < p_.hp; ++i) {
      Eigen::Matrix<double, 8, 8> h = Eigen::Matrix<double, 8, 8>::Zero();
      if (!structure) {
        // The constraint is x_{i+1} − Φ: its Hessian is −∇²Φ.
        const Vector5 weight = -Eigen::Map<const Vector5>(lambda + 5 * i);
        h = Shooting(w, i, &weight).weighted_hessian;
      }
      int idx[8];
      for (int b = 0; b < 5; ++b) idx[b] = i > 0 ? p_.X(i) + b : -1;
      for (int b = 0; b < 3; ++b) idx[5 + b] = p_.U(p_.Block(i)) + b;
      for (int a = 0; a < 8; ++a) {
        for (int b = 0; b <= a; ++b) {
          if (idx[a] >= 0 && idx[b] >= 0) put(idx[a], idx[b], h(a, b));
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*,
                         const Number*, Index m, const Number*, const Number* lambda, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    out_.w = Eigen::Map<const Eigen::VectorXd>(x, n);
    out_.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    out_.objective = obj;
    out_.converged = status == Ipopt::SUCCESS;
    out_.finite = out_.w.allFinite();
  }

 private:
  ShootingDerivatives Shooting(const Eigen::VectorXd& w, int i, const Vector5* lambda) const {
    const model::State xi = i == 0 ? Vector5(p_.x0) : Vector5(w.segment<5>(p_.X(i)));
    const model::Input u = w.segment<3>(p_.U(p_.Block(i))) + p_.d_hat;
    return DifferentiateShooting(xi, u, p_.refs[static_cast<std::size_t>(i)], p_.params,
                                 p_.sample_time, lambda != nullptr ? *lambda : Vector5::Zero());
  }

  const Problem& p_;
  const Eigen::VectorXd& w0_;
  SolveOutcome& out_;
};

}  // namespace

double Objective(const Problem& p, const Eigen::VectorXd& w) {
  double f = 0.0;
  for (int i = 1; i <= p.hp; ++i) {
    f += control::TrackingStageCost<double>(p.weights, Vector5(w.segment<5>(p.X(i))));
  }
  for (int j = 0; j < p.hc; ++j) f += InputTerm{&p, j}(Vector3(w.segment<3>(p.U(j))));
  for (int k = 0; k < static_cast<int>(p.families.size()); ++k) {
    f += p.weights.slack_penalty * w(p.Slack(k));
  }
  return f;
}

SolveOutcome Solve(const Problem& p, const Eigen::VectorXd& w0) noexcept {
  SolveOutcome out;
  try {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    app->Options()->SetNumericValue("tol", kTolerance);
    app->Options()->SetIntegerValue("max_iter", kMaxIterations);
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("sb", "yes");  // no banner
    app->Options()->SetStringValue("hessian_approximation", "exact");
    if (app->Initialize() != Ipopt::Solve_Succeeded) return out;
    Ipopt::SmartPtr<Ipopt::TNLP> nlp = new Nlp(p, w0, out);
    app->OptimizeTNLP(nlp);
    if (Ipopt::IsValid(app->Statistics())) out.iterations = app->Statistics()->IterationCount();
  } catch (const std::exception&) {
    out.converged = false;
  } catch (...) {
    out.converged = false;
  }
  out.converged = out.converged && out.finite;
  return out;
}

}  // namespace fmpc::nmpc::internal
