// The plain-text QP reader: values, infinity sentinel, and errors that name
// the file and the line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "fmpc/common/error.hpp"
#include "qp_test_util.hpp"

namespace fmpc::qp::testing {
namespace {

using ::testing::HasSubstr;

// HS21 of the Maros–Mészáros set with one bound written as the rounded sentinel.
const char* const kHs21 = R"(# comment
name HS21
n 2
m 3
bound_rows 2
r -100
P_nnz 2
0 0 0.02
1 1 2
q
0
0
A_nnz 4
0 0 10
1 0 1
0 1 -1
2 1 1
l
10
2
-50
u
9.999999999999998e+19
50
50
end
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

// Parsing `text` throws InputError with "t.txt:<line>:" and every fragment.
void ExpectParseError(const std::string& text, int line,
                      std::initializer_list<const char*> fragments) {
  try {
    (void)ParseQpProblem(text, "t.txt");
    ADD_FAILURE() << "no InputError";
  } catch (const fmpc::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.txt:" + std::to_string(line) + ":"));
    for (const char* f : fragments) EXPECT_THAT(e.what(), HasSubstr(f));
  }
}

TEST(QpProblemFile, ParsesValuesAndInfiniteBounds) {
  const QpProblem p = ParseQpProblem(kHs21, "t.txt");
  EXPECT_EQ(p.name, "HS21");
  ASSERT_EQ(p.n(), 2);
  ASSERT_EQ(p.m(), 3);
  EXPECT_EQ(p.bound_rows, 2);
  EXPECT_EQ(p.r, -100.0);
  EXPECT_EQ(p.H(0, 0), 0.02);
  EXPECT_EQ(p.H(1, 1), 2.0);
  EXPECT_EQ(p.A(0, 0), 10.0);
  EXPECT_EQ(p.A(0, 1), -1.0);
  EXPECT_EQ(p.A(2, 1), 1.0);
  EXPECT_EQ(p.A(1, 1), 0.0);
  EXPECT_EQ(p.u(0), kInf);  // 9.999999999999998e19 is the 1e20 sentinel
  EXPECT_EQ(p.l(2), -50.0);
  // Same as the shipped file, and the optimum is HS21's −99.96 (with r).
  const QpProblem file = LoadMarosMeszaros("HS21");
  EXPECT_EQ(file.H, p.H);
  EXPECT_EQ(file.A, p.A);
  const QpProblemSolution sol = SolveQpProblem(file);
  EXPECT_EQ(sol.summary.status, QpStatus::kSolved);
  EXPECT_NEAR(sol.objective, -99.96, 1e-9);
}

TEST(QpProblemFile, ErrorsNameFileAndLine) {
  ExpectParseError(Replace(kHs21, "0 0 0.02", "0 0 abc"), 8, {"P value", "a number", "'abc'"});
  ExpectParseError(Replace(kHs21, "0 0 0.02", "0 0"), 8, {"P", "3 numbers", "'0 0'"});
  ExpectParseError(Replace(kHs21, "1 1 2\n", "1 5 2\n"), 9, {"P column", "[0, 1]", "'5'"});
  ExpectParseError(Replace(kHs21, "1 1 2\n", "0 0 2\n"), 9, {"P", "one entry", "first on line 8"});
  ExpectParseError(Replace(kHs21, "1 1 2\n", "1 0 2\n"), 9, {"P", "symmetric", "2 vs 0"});
  ExpectParseError(Replace(kHs21, "n 2", "n two"), 3, {"n", "integer", "'two'"});
  ExpectParseError(Replace(kHs21, "m 3", "size 3"), 4, {"m", "'m <value>'", "'size 3'"});
  ExpectParseError(Replace(kHs21, "-50\nu", "60\nu"), 25, {"u", ">= l(2) = 60", "50"});
  ExpectParseError(Replace(kHs21, "0 0 10", "0 0 nan"), 14, {"A value", "a number"});
  ExpectParseError(Replace(kHs21, "0 0 10", "0 0 inf"), 14, {"A value", "finite"});
  ExpectParseError(Replace(kHs21, "end\n", ""), 25, {"end", "end of file"});
  ExpectParseError(Replace(kHs21, "end\n", "end\n7\n"), 27, {"nothing after 'end'", "'7'"});
}

// Issue 15 item 8: a leading byte-order mark is accepted; a bad line is
// echoed escaped and cut (a 5 MB line was echoed in full).
TEST(QpProblemFile, AcceptsABomAndEchoesLinesSafely) {
  const QpProblem p = ParseQpProblem(std::string("\xEF\xBB\xBF") + kHs21, "t.txt");
  EXPECT_EQ(p.n(), 2);
  std::string huge = "9";
  for (int i = 0; i < 1'000'000; ++i) huge += " 12345";
  try {
    (void)ParseQpProblem(Replace(kHs21, "n 2", "n " + huge), "t.txt");
    ADD_FAILURE() << "no InputError";
  } catch (const fmpc::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("t.txt:3: n: expected a line 'n <value>', got 'n 9 12345"));
    EXPECT_THAT(e.what(), HasSubstr("\xE2\x80\xA6'"));
    EXPECT_LT(std::string(e.what()).size(), 400u);
  }
  ExpectParseError(Replace(kHs21, "n 2", "n \x1b[2J"), 3, {"got '\\x1b[2J'"});
}

TEST(QpProblemFile, MissingFileIsAnInputError) {
  try {
    (void)ReadQpProblemFile("/nonexistent/x.txt");
    ADD_FAILURE() << "no InputError";
  } catch (const fmpc::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/x.txt"));
    EXPECT_THAT(e.what(), HasSubstr("no such file"));
  }
}

// Dense storage is bounded before any allocation: n = 100000 in a tiny file
// is refused at once, naming the limit (issue 15 item 4).
TEST(QpProblemFile, DimensionsBeyondTheDenseLimitAreRefused) {
  ExpectParseError(Replace(kHs21, "n 2", "n 100000"), 4,
                   {"m: expected n + m <= 5000", "200 MB", "got n + m = 100000 + 3"});
  ExpectParseError(Replace(kHs21, "m 3", "m 4999"), 4, {"got n + m = 2 + 4999"});
  EXPECT_EQ(kMaxQpFileDimension, 5000);
}

TEST(QpProblemFile, SpecialFilesAreRefusedBeforeReading) {
  try {
    (void)ReadQpProblemFile("/dev/zero");
    ADD_FAILURE() << "no InputError";
  } catch (const fmpc::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/dev/zero: expected a regular QP problem file"));
  }
}

}  // namespace
}  // namespace fmpc::qp::testing
