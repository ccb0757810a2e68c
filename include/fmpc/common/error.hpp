// Bad user input: the second error tier. Thrown at load or construction time
// only (never from a control-loop function), with a message that names where
// the problem is (file, line, key), what was expected and what was found:
//
//   scenarios/paper.yaml:12: road.mu: expected a number in [0.05, 2], got 'abc'
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace fmpc {

class InputError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Where a bad value came from. Empty parts are left out of the message.
struct InputLocation {
  std::string file;  ///< file path, or e.g. "--set" for command-line overrides
  int line = 0;      ///< 1-based line number; 0 if unknown
  std::string key;   ///< dotted key or field name, e.g. "road.mu"
};

/// "file:line: key: expected <expected>, got <found>"
[[nodiscard]] std::string FormatInputError(const InputLocation& where, std::string_view expected,
                                           std::string_view found);

/// Throws InputError with FormatInputError(where, expected, found).
[[noreturn]] void ThrowInputError(const InputLocation& where, std::string_view expected,
                                  std::string_view found);

/// Shortest round-trip text of a number for messages ("0.1", "nan", "1e+20").
[[nodiscard]] std::string NumberText(double value);

}  // namespace fmpc
