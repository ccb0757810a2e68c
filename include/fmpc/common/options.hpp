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

#include <concepts>
#include <limits>
#include <span>
#include <utility>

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

/// Name of an enum value from the same table the options use; "?" if absent.
template <class E, std::size_t N>
const char* ChoiceToName(E value, std::span<const ChoiceName<E>, N> names) {
  for (const auto& [name, e] : names) {
    if (e == value) return name;
  }
  return "?";
}

}  // namespace fmpc
