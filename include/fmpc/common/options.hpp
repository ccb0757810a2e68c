// Options structs and the one visitor style that names each field once.
//
// Every component has one options struct with in-class defaults, SI units and
// a one-line meaning per field. The struct lists its fields exactly once, in a
// static member template `VisitFields(self, v)`, where `Self` is `T` or
// `const T`; the same listing drives YAML loading, range checking,
// `--set KEY=VALUE` overrides, the effective-settings dump in the results
// folder, and the docs. Example:
//
//   struct RoadOptions {
//     double mu = 1.0;            ///< tyre-road friction coefficient [-]
//     double width = 7.0;         ///< road corridor width [m]
//     template <class Self, class V>
//     static void VisitFields(Self& self, V& v) {  // Self = RoadOptions or const RoadOptions
//       v.Field("mu", self.mu, {.unit = "-", .doc = "tyre-road friction", .min = 0.05, .max
//       = 2.0}); v.Field("width", self.width, {.unit = "m", .doc = "corridor width", .min = 0.0,
//                                     .min_exclusive = true});
//     }
//     void Validate() const;      ///< optional: cross-field checks only, throws InputError
//   };
//
// Callers write `fmpc::VisitFields(options, visitor)`: with a const struct for
// the visitors that only read (the checker, the JSON and Markdown writers),
// with a mutable one for those that write (the YAML reader, `--set`).
//
// A visitor `V` provides these members. A read-only visitor takes the values
// by const reference (`const double&`, `const E&`, `const T&`, ...); a writing
// one by reference. (The YAML reader, the checker and the writers in fmpc/io
// implement all of them; lower layers only call them.)
//
//   v.Field(key, double&, FieldSpec)               number in the FieldSpec range, finite
//   v.Field(key, int&, FieldSpec)                  integer in the FieldSpec range
//   v.Field(key, bool&, FieldSpec)                 true/false
//   v.Field(key, std::string&, FieldSpec)          text (a file path, a name)
//   v.Field(key, std::vector<double>&, FieldSpec)  list of numbers, each in range
//   v.Choice(key, E&, kNames, FieldSpec)           enum by name, where
//       static constexpr ChoiceName<E> kNames[] = {{"fmpc", E::kFmpc}, ...};
//       (the same table serves ChoiceToName for logs and messages)
//   v.Section(key, T&)                             nested options (T::VisitFields)
//   v.List(key, std::vector<T>&, FieldSpec)        list of nested options
//
// Output records use the same style with the types they hold: the log row
// (fmpc/sim/log.hpp: Field of double, int, std::string_view) and the run
// metrics (fmpc/sim/metrics.hpp: Field of double, int, bool, std::string, and
// Section for statistics).
//
// Keys are snake_case. A key missing from a file keeps the default; a key in
// a file that no visitor call names is an error. Ranges live only in the
// listing (FieldSpec min/max, inclusive unless min_exclusive/max_exclusive);
// `Validate()` does cross-field checks only and is called after the fields
// are read or checked, if the struct has one (it names the bad field in its
// InputError). Structs of lower layers (geometry, qp, ...) only include this
// header: they never see YAML.
#pragma once

#include <cmath>
#include <concepts>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "fmpc/common/error.hpp"

namespace fmpc {

/// Describes one field (of options, a log row or the metrics) for loading,
/// checking and documentation.
struct FieldSpec {
  const char* unit = "";  ///< SI unit ("m", "m/s", "rad", "-"); "" for text/flags
  const char* doc = "";   ///< one-line meaning
  double min = -std::numeric_limits<double>::infinity();  ///< lower bound
  double max = std::numeric_limits<double>::infinity();   ///< upper bound
  bool min_exclusive = false;  ///< true: value > min; false: value >= min
  bool max_exclusive = false;  ///< true: value < max; false: value <= max
  bool required = false;       ///< the key must be present in the file
};

/// Whether `v` is finite and within the bounds of `s` (honouring exclusivity).
inline bool InRange(double v, const FieldSpec& s) {
  return std::isfinite(v) && (s.min_exclusive ? v > s.min : v >= s.min) &&
         (s.max_exclusive ? v < s.max : v <= s.max);
}

/// The bounds of `s` as text: "[0.05, 2]", "(0, 1]" when both are finite;
/// ">= 0", "> 0", "<= 1", "< 1" when one is; "" when neither is.
inline std::string RangeText(const FieldSpec& s) {
  const bool lo = std::isfinite(s.min), hi = std::isfinite(s.max);
  if (lo && hi) {
    return (s.min_exclusive ? "(" : "[") + NumberText(s.min) + ", " + NumberText(s.max) +
           (s.max_exclusive ? ")" : "]");
  }
  if (lo) return (s.min_exclusive ? "> " : ">= ") + NumberText(s.min);
  if (hi) return (s.max_exclusive ? "< " : "<= ") + NumberText(s.max);
  return "";
}

/// What a number field expects, for messages: `kind` ("a number", "an
/// integer"), then "in [a, b]" / ">= a" ..., then the unit unless "" or "-":
/// "a number in [0.05, 2] [m]".
inline std::string ExpectedNumberText(const FieldSpec& s, const char* kind) {
  std::string text = kind;
  const std::string range = RangeText(s);
  if (!range.empty()) text += (range[0] == '[' || range[0] == '(' ? " in " : " ") + range;
  if (s.unit != nullptr && s.unit[0] != '\0' && std::string(s.unit) != "-") {
    text += std::string(" [") + s.unit + "]";
  }
  return text;
}

/// Throws InputError naming `key` unless InRange(v, s): the checker's test of
/// one number, for the rare function that takes a listed value outside its
/// struct.
inline void CheckNumber(const std::string& key, double v, const FieldSpec& s) {
  if (!InRange(v, s))
    ThrowInputError({"", 0, key}, ExpectedNumberText(s, "a number"), NumberText(v));
}

/// Visits the fields of `options` with `visitor` (T may be const).
template <class T, class V>
void VisitFields(T& options, V& visitor) {
  std::remove_const_t<T>::VisitFields(options, visitor);
}

/// One named value of an enum option.
template <class E>
using ChoiceName = std::pair<const char*, E>;

/// An options struct with cross-field checks: has `void Validate() const`.
template <class T>
concept HasValidate = requires(const T& t) {
  t.Validate();
};

/// Calls t.Validate() when T has one.
template <class T>
void ValidateIfPresent(const T& t) {
  if constexpr (HasValidate<T>) t.Validate();
}

/// THE checker of options: checks options built in code the way the YAML
/// loader checks a file. Every number finite and within its FieldSpec range,
/// then every struct's Validate() (innermost first). Throws InputError naming
/// the dotted key (a nested struct's Validate() message is prefixed with its
/// section, "horizon: control_steps: ...", as the YAML loader does). Every
/// component constructor that takes options calls it, so a component never
/// runs with values its file loader would reject. A read-only visitor.
class OptionsChecker {
 public:
  explicit OptionsChecker(std::string prefix = "") : prefix_(std::move(prefix)) {}
  // The dotted key is built only for the message: a check that passes uses no
  // heap (a solver set up in the caller's memory, qp::QpSolver, relies on it).
  void Field(const char* key, const double& v, const FieldSpec& s) const {
    if (!InRange(v, s)) CheckNumber(Join(key), v, s);
  }
  void Field(const char* key, const int& v, const FieldSpec& s) const {
    if (!InRange(static_cast<double>(v), s)) CheckNumber(Join(key), static_cast<double>(v), s);
  }
  void Field(const char* key, const std::vector<double>& v, const FieldSpec& s) const {
    for (std::size_t i = 0; i < v.size(); ++i)
      CheckNumber(Join(key) + "." + std::to_string(i), v[i], s);
  }
  void Field(const char*, const bool&, const FieldSpec&) const {}
  void Field(const char*, const std::string&, const FieldSpec&) const {}
  template <class E, std::size_t N>
  void Choice(const char*, const E&, std::span<const ChoiceName<E>, N>, const FieldSpec&) const {}
  template <class T>
  void Section(const char* key, const T& sub) const {
    OptionsChecker(Join(key)).Run(sub);
  }
  template <class T>
  void List(const char* key, const std::vector<T>& items, const FieldSpec&) const {
    for (std::size_t i = 0; i < items.size(); ++i) {
      OptionsChecker(Join(key) + "." + std::to_string(i)).Run(items[i]);
    }
  }
  /// Checks the fields of `options`, then its Validate().
  template <class T>
  void Run(const T& options) const {
    fmpc::VisitFields(options, *this);
    if (prefix_.empty()) {
      ValidateIfPresent(options);
      return;
    }
    try {
      ValidateIfPresent(options);
    } catch (const InputError& e) {  // name the section, as the YAML loader does
      throw InputError(prefix_ + ": " + e.what());
    }
  }

 private:
  std::string Join(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  std::string prefix_;
};

/// OptionsChecker(prefix).Run(options).
template <class T>
void CheckOptions(const T& options, const std::string& prefix = "") {
  OptionsChecker(prefix).Run(options);
}

/// Name of an enum value from the same table the options use; "?" if absent.
template <class E, std::size_t N>
const char* ChoiceToName(E value, std::span<const ChoiceName<E>, N> names) {
  for (const auto& [name, e] : names) {
    if (e == value) return name;
  }
  return "?";
}

}  // namespace fmpc
