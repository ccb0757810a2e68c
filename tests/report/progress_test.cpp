// ProgressBar (apps/fmpc/progress.hpp): the drawn text, the terminal gate,
// the start delay and the rate limit.
#include "progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <string>

namespace fmpc::cli {
namespace {

// Everything written to a temporary file stream.
std::string Contents(std::FILE* f) {
  std::fflush(f);
  std::rewind(f);
  std::string out;
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) out += static_cast<char>(c);
  return out;
}

ProgressBar::Options Forced(std::FILE* f) {
  ProgressBar::Options o;
  o.stream = f;
  o.only_on_terminal = false;
  o.delay_s = 0.0;
  o.interval_s = 0.0;
  o.width = 10;
  return o;
}

TEST(ProgressBar, LineShowsBarPercentAndTime) {
  ProgressBar bar("lap", 30.0, Forced(nullptr));
  EXPECT_EQ(bar.Line(12.3), " lap [====>     ]  41% t=12.3/30.0 s");
  EXPECT_EQ(bar.Line(0.0), " lap [>         ]   0% t=0.0/30.0 s");
  EXPECT_EQ(bar.Line(30.0), " lap [==========] 100% t=30.0/30.0 s");
  EXPECT_EQ(bar.Line(45.0), " lap [==========] 100% t=45.0/30.0 s");  // clamped bar
}

TEST(ProgressBar, DrawsWithCarriageReturnAndEndsTheLine) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  {
    ProgressBar bar("run", 10.0, Forced(f));
    bar.Update(5.0);
    bar.Update(10.0);
    bar.Finish();
    bar.Update(3.0);  // after Finish: nothing
  }
  EXPECT_EQ(Contents(f),
            "\r run [=====>    ]  50% t=5.0/10.0 s"
            "\r run [==========] 100% t=10.0/10.0 s"
            "\r run [==========] 100% t=10.0/10.0 s\n");
  std::fclose(f);
}

TEST(ProgressBar, PlainLinesWhenStreamIsNotATerminal) {
  std::FILE* f = std::tmpfile();  // a regular file: isatty() is false
  ASSERT_NE(f, nullptr);
  ProgressBar::Options o = Forced(f);
  o.only_on_terminal = true;
  o.line_interval_s = 0.0;
  {
    ProgressBar bar("paper fmpc", 10.0, o);
    EXPECT_EQ(bar.PlainLine(4.2), "fmpc: paper fmpc 42 % (4.2 / 10.0 s simulated)");
    bar.Update(4.2);
    bar.Update(10.0);
  }  // the destructor writes the last state once more, no '\r' anywhere
  EXPECT_EQ(Contents(f),
            "fmpc: paper fmpc 42 % (4.2 / 10.0 s simulated)\n"
            "fmpc: paper fmpc 100 % (10.0 / 10.0 s simulated)\n"
            "fmpc: paper fmpc 100 % (10.0 / 10.0 s simulated)\n");
  std::fclose(f);
  f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  o.stream = f;
  o.line_interval_s = 3600.0;  // rate-limited: only the first update and the end
  {
    ProgressBar bar("run", 10.0, o);
    for (int i = 1; i <= 1000; ++i) bar.Update(i * 0.01);
  }
  EXPECT_EQ(Contents(f),
            "fmpc: run 0 % (0.0 / 10.0 s simulated)\n"
            "fmpc: run 100 % (10.0 / 10.0 s simulated)\n");
  std::fclose(f);
}

TEST(ProgressBar, SilentWhenNotATerminalAndLinesOff) {
  std::FILE* f = std::tmpfile();  // a regular file: isatty() is false
  ASSERT_NE(f, nullptr);
  ProgressBar::Options o = Forced(f);
  o.only_on_terminal = true;
  o.lines_off_terminal = false;
  {
    ProgressBar bar("run", 10.0, o);
    bar.Update(5.0);
  }
  EXPECT_EQ(Contents(f), "");
  std::fclose(f);
}

TEST(ProgressBar, SilentBeforeTheDelayAndRateLimited) {
  std::FILE* f = std::tmpfile();
  ASSERT_NE(f, nullptr);
  ProgressBar::Options o = Forced(f);
  o.delay_s = 3600.0;  // never reached in this test
  {
    ProgressBar bar("run", 10.0, o);
    bar.Update(5.0);
    bar.Finish();  // nothing drawn, so no line end either
  }
  EXPECT_EQ(Contents(f), "");
  std::rewind(f);
  o.delay_s = 0.0;
  o.interval_s = 3600.0;  // only the first update draws
  {
    ProgressBar bar("run", 10.0, o);
    for (int i = 1; i <= 1000; ++i) bar.Update(i * 0.01);
  }  // the destructor finishes with the last value
  EXPECT_EQ(Contents(f),
            "\r run [>         ]   0% t=0.0/10.0 s"
            "\r run [==========] 100% t=10.0/10.0 s\n");
  std::fclose(f);
}

TEST(ProgressBar, NonFiniteAndZeroTotalsStayReadable) {
  ProgressBar bar("x", 0.0, Forced(nullptr));
  EXPECT_EQ(bar.Line(1.0), " x [==========] 100% t=1.0/0.0 s");
  ProgressBar nan_done("x", 2.0, Forced(nullptr));
  EXPECT_EQ(nan_done.Line(std::numeric_limits<double>::quiet_NaN()),
            " x [>         ]   0% t=0.0/2.0 s");
}

}  // namespace
}  // namespace fmpc::cli
