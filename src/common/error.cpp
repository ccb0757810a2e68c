#include "fmpc/common/error.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>

#include "fmpc/common/demand.hpp"
#include "fmpc/common/text.hpp"

namespace fmpc {

InputError::InputError(std::string_view message)
    : std::invalid_argument(EchoText(message, std::string_view::npos)) {}

std::string Quoted(std::string_view text) {
  std::string s = "'";
  s += EchoText(text);
  s += '\'';
  return s;
}

std::string FormatInputError(const InputLocation& where, std::string_view expected,
                             std::string_view found) {
  std::string msg;
  if (!where.file.empty()) {
    msg += where.file;
    if (where.line > 0) {
      msg += ':';
      msg += std::to_string(where.line);
    }
    msg += ": ";
  }
  if (!where.key.empty()) {
    msg += where.key;
    msg += ": ";
  }
  msg += "expected ";
  msg += expected;
  msg += ", got ";
  msg += found;
  return msg;
}

void ThrowInputError(const InputLocation& where, std::string_view expected,
                     std::string_view found) {
  throw InputError(FormatInputError(where, expected, found));
}

std::string NumberText(double value) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), value);
  return std::string(buf, res.ptr);
}

namespace internal {
void DemandFailed(const char* condition, const char* file, int line) noexcept {
  std::fprintf(stderr, "fmpc: invariant broken at %s:%d: %s\n", file, line, condition);
  std::abort();
}
}  // namespace internal

}  // namespace fmpc
