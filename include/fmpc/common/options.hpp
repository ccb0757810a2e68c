// Options structs and the one visitor that names each field once.
//
// Every component has one options struct with in-class defaults, SI units and
// a one-line meaning per field. The struct lists its fields exactly once, in a
// member template `VisitFields`; the same listing drives YAML loading, range
// validation, `--set KEY=VALUE` overrides, the effective-settings dump in the
// results folder, and the docs. Example:
//
//   struct RoadOptions {
//     double mu = 1.0;            ///< tyre-road friction coefficient [-]
//     double width = 7.0;         ///< road corridor width [m]
//     template <class V>
//     void VisitFields(V& v) {
//       v.Field("mu", mu, {.unit = "-", .doc = "tyre-road friction", .min = 0.05, .max = 2.0});
//       v.Field("width", width, {.unit = "m", .doc = "corridor width", .min = 0.5});
//     }
//     void Validate() const;      ///< optional: cross-field checks, throws InputError
//   };
//
// A visitor `V` provides these members (the YAML reader, the validator and the
// writer in fmpc/io implement all of them; lower layers only call them):
//
//   v.Field(key, double&, FieldSpec)               number in [min, max], finite
//   v.Field(key, int&, FieldSpec)                  integer in [min, max]
//   v.Field(key, bool&, FieldSpec)                 true/false
//   v.Field(key, std::string&, FieldSpec)          text (a file path, a name)
//   v.Field(key, std::vector<double>&, FieldSpec)  list of numbers, each in range
//   v.Choice(key, E&, kNames, FieldSpec)           enum by name, where
//       static constexpr ChoiceName<E> kNames[] = {{"fmpc", E::kFmpc}, ...};
//       (the same table serves ChoiceToName for logs and messages)
//   v.Section(key, T&)                             nested options (T::VisitFields)
//   v.List(key, std::vector<T>&, FieldSpec)        list of nested options
//
// Keys are snake_case. A key missing from a file keeps the default; a key in
// a file that no visitor call names is an error. After the fields are read,
// `Validate()` is called if the struct has one (it names the bad field in its
// InputError). Structs of lower layers (geometry, qp, ...) only include this
// header: they never see YAML.
#pragma once

#include <cmath>
#include <concepts>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "fmpc/common/error.hpp"

namespace fmpc {

/// Describes one option field for loading, validation and documentation.
struct FieldSpec {
  const char* unit = "";  ///< SI unit ("m", "m/s", "rad", "-"); "" for text/flags
  const char* doc = "";   ///< one-line meaning
  double min = -std::numeric_limits<double>::infinity();  ///< inclusive lower bound
  double max = std::numeric_limits<double>::infinity();   ///< inclusive upper bound
  bool required = false;                                  ///< the key must be present in the file
};

/// One named value of an enum option.
template <class E>
using ChoiceName = std::pair<const char*, E>;

/// An options struct: has `template <class V> void VisitFields(V&)`.
template <class T>
concept HasValidate = requires(const T& t) {
  t.Validate();
};

/// Calls t.Validate() when T has one.
template <class T>
void ValidateIfPresent(const T& t) {
  if constexpr (HasValidate<T>) t.Validate();
}

/// Checks options built in code the way the YAML loader checks a file: every
/// number finite and within its FieldSpec range, and every struct's Validate().
/// Throws InputError naming the dotted key. Construction of a component calls
/// it, so a component never runs with values its file loader would reject.
class OptionsChecker {
 public:
  explicit OptionsChecker(std::string prefix = "") : prefix_(std::move(prefix)) {}
  void Field(const char* key, double& v, const FieldSpec& s) const { Check(key, v, s); }
  void Field(const char* key, int& v, const FieldSpec& s) const {
    Check(key, static_cast<double>(v), s);
  }
  void Field(const char* key, std::vector<double>& v, const FieldSpec& s) const {
    for (std::size_t i = 0; i < v.size(); ++i)
      Check(Join(key) + "." + std::to_string(i), v[i], s, true);
  }
  void Field(const char*, bool&, const FieldSpec&) const {}
  void Field(const char*, std::string&, const FieldSpec&) const {}
  template <class E, std::size_t N>
  void Choice(const char*, E&, std::span<const ChoiceName<E>, N>, const FieldSpec&) const {}
  template <class T>
  void Section(const char* key, T& sub) const {
    OptionsChecker(Join(key)).Run(sub);
  }
  template <class T>
  void List(const char* key, std::vector<T>& items, const FieldSpec&) const {
    for (std::size_t i = 0; i < items.size(); ++i) {
      OptionsChecker(Join(key) + "." + std::to_string(i)).Run(items[i]);
    }
  }
  template <class T>
  void Run(T& options) const {
    options.VisitFields(*this);
    ValidateIfPresent(options);
  }

 private:
  std::string Join(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  void Check(const std::string& key, double v, const FieldSpec& s, bool joined = false) const {
    if (!(std::isfinite(v) && v >= s.min && v <= s.max)) {
      ThrowInputError({"", 0, joined ? key : Join(key)},
                      "a number in [" + NumberText(s.min) + ", " + NumberText(s.max) + "]",
                      NumberText(v));
    }
  }
  std::string prefix_;
};

/// OptionsChecker(prefix).Run on a copy of `options`.
template <class T>
void CheckOptions(T options, const std::string& prefix = "") {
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
