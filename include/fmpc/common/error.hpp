// Bad user input: the second error tier. Thrown at load or construction time
// only (never from a control-loop function), with a message that names where
// the problem is (file, line, key), what was expected and what was found:
//
//   scenarios/paper.yaml:12: road.mu: expected a number in [0.05, 2], got 'abc'
//
// A message never carries raw input bytes to the terminal: echoed values go
// through Quoted (escaped, cut at kEchoLimit characters), and InputError
// escapes control characters and invalid UTF-8 in the whole message.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace fmpc {

class InputError : public std::invalid_argument {
 public:
  /// `message` with its control characters and invalid UTF-8 escaped
  /// (EchoText, not cut), so that what() is safe to print.
  explicit InputError(std::string_view message);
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

/// Input text echoed in a message: 'text' through EchoText (control
/// characters and invalid UTF-8 escaped, cut after kEchoLimit characters).
[[nodiscard]] std::string Quoted(std::string_view text);

/// Shortest round-trip text of a number for messages ("0.1", "nan", "1e+20").
[[nodiscard]] std::string NumberText(double value);

}  // namespace fmpc
