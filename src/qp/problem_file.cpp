// Reader of the plain-text QP format (data/maros_meszaros/README.md).
#include "fmpc/qp/problem_file.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/text.hpp"

namespace fmpc::qp {
namespace {

constexpr long kMaxSize = 100000;  // sanity limit on n, m and nnz counts

class LineReader {
 public:
  LineReader(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  // Next non-blank, non-comment line split into tokens; false at end of text.
  bool Next() {
    while (pos_ < text_.size()) {
      const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
      std::string_view line = text_.substr(pos_, end - pos_);
      pos_ = end + 1;
      ++line_;
      tokens_.clear();
      std::size_t i = 0;
      while (i < line.size()) {
        while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
        std::size_t j = i;
        while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
        if (j > i) tokens_.push_back(line.substr(i, j - i));
        i = j;
      }
      if (tokens_.empty() || tokens_[0].front() == '#') continue;
      return true;
    }
    tokens_.clear();
    return false;
  }

  [[noreturn]] void Fail(const std::string& key, std::string_view expected,
                         std::string_view found) const {
    ThrowInputError({source_, line_, key}, expected, found);
  }

  // Next line must be "<key>" (with_value false) or "<key> <value>".
  std::string_view Expect(const std::string& key, bool with_value) {
    if (!Next()) Fail(key, "a line '" + key + (with_value ? " ...'" : "'"), "end of file");
    const std::size_t want = with_value ? 2 : 1;
    if (tokens_[0] != key || tokens_.size() != want) {
      Fail(key, "a line '" + key + (with_value ? " <value>'" : "'"), Joined());
    }
    return with_value ? tokens_[1] : std::string_view{};
  }

  // Next line must hold exactly `count` tokens.
  void ExpectTokens(const std::string& key, std::size_t count) {
    if (!Next()) Fail(key, std::to_string(count) + " numbers on a line", "end of file");
    if (tokens_.size() != count) Fail(key, std::to_string(count) + " numbers on a line", Joined());
  }

  double Number(const std::string& key, std::string_view token) const {
    double value = 0.0;
    const auto res = std::from_chars(token.data(), token.data() + token.size(), value);
    if (res.ec != std::errc() || res.ptr != token.data() + token.size() || std::isnan(value)) {
      Fail(key, "a number", Quoted(token));
    }
    return value;
  }

  long Integer(const std::string& key, std::string_view token, long lo, long hi) const {
    long value = 0;
    const auto res = std::from_chars(token.data(), token.data() + token.size(), value);
    if (res.ec != std::errc() || res.ptr != token.data() + token.size() || value < lo ||
        value > hi) {
      Fail(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
           Quoted(token));
    }
    return value;
  }

  std::string Joined() const {
    std::string s;
    for (std::size_t i = 0; i < tokens_.size(); ++i) {
      if (i > 0) s += ' ';
      s += tokens_[i];
      if (s.size() > 4 * kEchoLimit) break;  // enough for the echo; a line may be megabytes
    }
    return Quoted(s);
  }

  const std::vector<std::string_view>& tokens() const { return tokens_; }
  int line() const { return line_; }

 private:
  std::string_view text_;
  std::string source_;
  std::size_t pos_ = 0;
  int line_ = 0;
  std::vector<std::string_view> tokens_;
};

// Reads "<key>_nnz K" and K triplets into `mat`; `lines` records where each
// entry came from (for later messages); duplicates are an error.
void ReadTriplets(LineReader& in, const std::string& key, Eigen::MatrixXd& mat,
                  Eigen::MatrixXi& lines) {
  const long rows = mat.rows(), cols = mat.cols();
  const long nnz = in.Integer(key + "_nnz", in.Expect(key + "_nnz", true), 0, rows * cols);
  lines.setZero(rows, cols);
  for (long k = 0; k < nnz; ++k) {
    in.ExpectTokens(key, 3);
    const auto& t = in.tokens();
    const long i = in.Integer(key + " row", t[0], 0, rows - 1);
    const long j = in.Integer(key + " column", t[1], 0, cols - 1);
    const double value = in.Number(key + " value", t[2]);
    if (!std::isfinite(value)) in.Fail(key + " value", "a finite number", Quoted(t[2]));
    if (lines(i, j) != 0) {
      in.Fail(key, "one entry per (row, col)",
              "a second entry (" + std::to_string(i) + ", " + std::to_string(j) +
                  "), first on line " + std::to_string(lines(i, j)));
    }
    mat(i, j) = value;
    lines(i, j) = in.line();
  }
}

void ReadVector(LineReader& in, const std::string& key, Eigen::VectorXd& vec,
                std::vector<int>& lines) {
  in.Expect(key, false);
  lines.resize(vec.size());
  for (Eigen::Index i = 0; i < vec.size(); ++i) {
    in.ExpectTokens(key, 1);
    vec(i) = in.Number(key, in.tokens()[0]);
    lines[i] = in.line();
  }
}

}  // namespace

QpProblem ParseQpProblem(std::string_view text, const std::string& source) {
  LineReader in(WithoutBom(text), source);  // a leading byte-order mark is allowed
  QpProblem p;
  p.name = std::string(in.Expect("name", true));
  const long n = in.Integer("n", in.Expect("n", true), 1, kMaxSize);
  const long m = in.Integer("m", in.Expect("m", true), 0, kMaxSize);
  // Dense storage: checked before anything of the problem is allocated.
  if (n + m > kMaxQpFileDimension) {
    in.Fail("m",
            "n + m <= " + std::to_string(kMaxQpFileDimension) +
                " (dense storage limit: (n + m)^2 doubles, 200 MB)",
            "n + m = " + std::to_string(n) + " + " + std::to_string(m));
  }
  p.bound_rows = static_cast<int>(in.Integer("bound_rows", in.Expect("bound_rows", true), 0, m));
  p.r = in.Number("r", in.Expect("r", true));
  if (!std::isfinite(p.r)) in.Fail("r", "a finite number", NumberText(p.r));

  p.H.setZero(n, n);
  Eigen::MatrixXi h_lines;
  ReadTriplets(in, "P", p.H, h_lines);
  for (long j = 0; j < n; ++j) {
    for (long i = j + 1; i < n; ++i) {
      const double tol = 1e-12 * std::max(std::abs(p.H(i, j)), std::abs(p.H(j, i)));
      if (std::abs(p.H(i, j) - p.H(j, i)) > tol) {
        const int line = std::max(h_lines(i, j), h_lines(j, i));
        ThrowInputError({source, line, "P"},
                        "a symmetric P (both triangles stored), P(" + std::to_string(i) + "," +
                            std::to_string(j) + ") = P(" + std::to_string(j) + "," +
                            std::to_string(i) + ")",
                        NumberText(p.H(i, j)) + " vs " + NumberText(p.H(j, i)));
      }
    }
  }
  p.g.setZero(n);
  std::vector<int> lines;
  ReadVector(in, "q", p.g, lines);
  for (long i = 0; i < n; ++i) {
    if (!std::isfinite(p.g(i))) {
      ThrowInputError({source, lines[i], "q"}, "a finite number", NumberText(p.g(i)));
    }
  }
  p.A.setZero(m, n);
  Eigen::MatrixXi a_lines;
  ReadTriplets(in, "A", p.A, a_lines);
  p.l.setZero(m);
  p.u.setZero(m);
  std::vector<int> l_lines, u_lines;
  ReadVector(in, "l", p.l, l_lines);
  ReadVector(in, "u", p.u, u_lines);
  for (long i = 0; i < m; ++i) {
    if (p.l(i) <= -kInfiniteBound) p.l(i) = -std::numeric_limits<double>::infinity();
    if (p.u(i) >= kInfiniteBound) p.u(i) = std::numeric_limits<double>::infinity();
    if (p.l(i) >= kInfiniteBound) {
      ThrowInputError({source, l_lines[i], "l"}, "a lower bound below 1e20", NumberText(p.l(i)));
    }
    if (p.u(i) <= -kInfiniteBound) {
      ThrowInputError({source, u_lines[i], "u"}, "an upper bound above -1e20", NumberText(p.u(i)));
    }
    if (p.l(i) > p.u(i)) {
      ThrowInputError(
          {source, u_lines[i], "u"},
          "u(" + std::to_string(i) + ") >= l(" + std::to_string(i) + ") = " + NumberText(p.l(i)),
          NumberText(p.u(i)));
    }
  }
  in.Expect("end", false);
  if (in.Next()) in.Fail("end", "nothing after 'end'", in.Joined());
  return p;
}

QpProblem ReadQpProblemFile(const std::string& path) {
  return ParseQpProblem(ReadInputFile(path, "QP problem file"), path);
}

QpProblemSolution SolveQpProblem(const QpProblem& problem, const QpSettings& settings) {
  QpSettings checked = settings;
  checked.full_kkt_check = true;  // the printed residuals are measured, never assumed
  QpSolver solver(problem.n(), problem.m(), checked);
  solver.SetHessian(problem.H);
  solver.SetConstraints(problem.A);
  solver.SetGradient(problem.g);
  solver.SetBounds(problem.l, problem.u);
  QpProblemSolution out;
  out.summary = solver.Solve();
  out.objective = out.summary.objective + problem.r;
  out.x = solver.x();
  out.y = solver.y();
  return out;
}

}  // namespace fmpc::qp
