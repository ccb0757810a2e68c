// Progress indicator on stderr for long runs (race-track laps). On a terminal
// a bar redrawn in place, at most every 0.1 s:
//   "\r lap [=============>                ] 42% t=12.3/30.0 s"
// elsewhere (pipes, logs, CI) a plain line at most every 5 s:
//   "fmpc: paper fmpc 42 % (4.2 / 10.0 s simulated)\n"
// Either only once the run has lasted 2 s.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace fmpc::cli {

class ProgressBar {
 public:
  struct Options {
    std::FILE* stream = stderr;      ///< where the bar is drawn
    bool only_on_terminal = true;    ///< the bar only if isatty(fileno(stream)); else lines
    bool lines_off_terminal = true;  ///< not a terminal: plain lines (false: silent)
    double line_interval_s = 5.0;    ///< plain lines: minimum wall time between lines [s]
    double delay_s = 2.0;            ///< first draw after this much wall time [s]
    double interval_s = 0.1;         ///< minimum wall time between draws [s]
    int width = 30;                  ///< bar width [characters]
  };

  /// `total`: the amount of work, e.g. the simulated duration [s].
  ProgressBar(std::string label, double total);
  ProgressBar(std::string label, double total, Options options);
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  ~ProgressBar();  ///< calls Finish()

  /// Records `done` (same unit as total); redraws when due. Cheap enough for
  /// every simulation step (one clock read); never allocates.
  void Update(double done) noexcept;
  /// Draws the last state and ends the line, if the bar was ever drawn.
  /// Further calls (and Updates) do nothing.
  void Finish() noexcept;

  /// The text drawn for `done`, without the leading '\r'.
  std::string Line(double done) const;
  /// The plain line written for `done` off a terminal, without the '\n'.
  std::string PlainLine(double done) const;

 private:
  int Format(char* buffer, int size, double done) const noexcept;
  int FormatPlain(char* buffer, int size, double done) const noexcept;
  void Draw() noexcept;

  std::string label_;
  double total_;
  Options options_;
  bool enabled_;
  bool lines_;  ///< plain lines instead of the bar
  bool drawn_ = false;
  bool finished_ = false;
  double done_ = 0.0;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace fmpc::cli
