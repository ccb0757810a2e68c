#include "progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace fmpc::cli {
namespace {
constexpr int kLineCapacity = 256;  // label is truncated to fit
constexpr int kMaxWidth = 120;
}  // namespace

ProgressBar::ProgressBar(std::string label, double total)
    : ProgressBar(std::move(label), total, Options{}) {}

ProgressBar::ProgressBar(std::string label, double total, Options options)
    : label_(std::move(label)),
      total_(total),
      options_(options),
      enabled_(false),
      lines_(false),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  options_.width = std::clamp(options_.width, 1, kMaxWidth);
  if (options_.stream == nullptr) return;
  const bool bar = !options_.only_on_terminal || ::isatty(::fileno(options_.stream)) == 1;
  lines_ = !bar && options_.lines_off_terminal;
  enabled_ = bar || lines_;
}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(double done) noexcept {
  if (!enabled_ || finished_) return;
  done_ = done;
  const auto now = std::chrono::steady_clock::now();
  const double since_start = std::chrono::duration<double>(now - start_).count();
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  const double interval = lines_ ? options_.line_interval_s : options_.interval_s;
  if (since_start < options_.delay_s || (drawn_ && since_draw < interval)) return;
  last_draw_ = now;
  Draw();
}

void ProgressBar::Finish() noexcept {
  if (finished_) return;
  finished_ = true;
  if (!enabled_ || !drawn_) return;
  Draw();
  if (!lines_) std::fputc('\n', options_.stream);
  std::fflush(options_.stream);
}

std::string ProgressBar::Line(double done) const {
  std::array<char, kLineCapacity> buffer{};
  const int n = Format(buffer.data(), kLineCapacity, done);
  return std::string(buffer.data(), static_cast<std::size_t>(std::max(n, 0)));
}

std::string ProgressBar::PlainLine(double done) const {
  std::array<char, kLineCapacity> buffer{};
  const int n = FormatPlain(buffer.data(), kLineCapacity, done);
  return std::string(buffer.data(), static_cast<std::size_t>(std::max(n, 0)));
}

void ProgressBar::Draw() noexcept {
  std::array<char, kLineCapacity> buffer{};
  if (lines_) {
    const int n = FormatPlain(buffer.data(), kLineCapacity - 1, done_);
    if (n <= 0) return;
    buffer[static_cast<std::size_t>(n)] = '\n';
    std::fwrite(buffer.data(), 1, static_cast<std::size_t>(n) + 1, options_.stream);
    std::fflush(options_.stream);
    drawn_ = true;
    return;
  }
  buffer[0] = '\r';
  const int n = Format(buffer.data() + 1, kLineCapacity - 1, done_);
  if (n <= 0) return;
  std::fwrite(buffer.data(), 1, static_cast<std::size_t>(n) + 1, options_.stream);
  std::fflush(options_.stream);
  drawn_ = true;
}

int ProgressBar::Format(char* buffer, int size, double done) const noexcept {
  const double d = std::isfinite(done) ? done : 0.0;
  const double fraction =
      total_ > 0.0 && std::isfinite(total_) ? std::clamp(d / total_, 0.0, 1.0) : 1.0;
  const int width = options_.width;
  const int filled = static_cast<int>(fraction * width);
  std::array<char, kMaxWidth + 1> bar{};
  for (int i = 0; i < width; ++i) {
    bar[static_cast<std::size_t>(i)] = i < filled ? '=' : (i == filled ? '>' : ' ');
  }
  bar[static_cast<std::size_t>(width)] = '\0';
  const int n =
      std::snprintf(buffer, static_cast<std::size_t>(size), " %.80s [%s] %3d%% t=%.1f/%.1f s",
                    label_.c_str(), bar.data(), static_cast<int>(fraction * 100.0), d, total_);
  return std::min(n, size - 1);
}

int ProgressBar::FormatPlain(char* buffer, int size, double done) const noexcept {
  const double d = std::isfinite(done) ? done : 0.0;
  const double fraction =
      total_ > 0.0 && std::isfinite(total_) ? std::clamp(d / total_, 0.0, 1.0) : 1.0;
  const int n = std::snprintf(buffer, static_cast<std::size_t>(size),
                              "fmpc: %.80s %d %% (%.1f / %.1f s simulated)", label_.c_str(),
                              static_cast<int>(fraction * 100.0), d, total_);
  return std::min(n, size - 1);
}

}  // namespace fmpc::cli
