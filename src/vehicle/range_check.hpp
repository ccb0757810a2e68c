// A visitor (fmpc/common/options.hpp) that checks every number of an options
// struct against its FieldSpec range, so that structs built in C++ get the
// same checks as those read from YAML. Throws InputError naming the dotted key.
#pragma once

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/options.hpp"

namespace fmpc::vehicle::internal {

class RangeCheck {
 public:
  explicit RangeCheck(std::string prefix = "") : prefix_(std::move(prefix)) {}

  void Field(const char* key, const double& value, const FieldSpec& spec) const {
    if (!(std::isfinite(value) && value >= spec.min && value <= spec.max)) {
      ThrowInputError(
          {"", 0, prefix_ + key},
          "a finite number in [" + NumberText(spec.min) + ", " + NumberText(spec.max) + "]",
          NumberText(value));
    }
  }
  void Field(const char* key, const std::vector<double>& values, const FieldSpec& spec) const {
    for (const double v : values) Field(key, v, spec);
  }
  void Field(const char*, const bool&, const FieldSpec&) const {}
  void Field(const char*, const int&, const FieldSpec&) const {}
  void Field(const char*, const std::string&, const FieldSpec&) const {}
  template <class E>
  void Choice(const char*, const E&, std::span<const ChoiceName<E>>, const FieldSpec&) const {}
  template <class T>
  void Section(const char* key, T& sub) const {
    RangeCheck inner(prefix_ + key + ".");
    sub.VisitFields(inner);
  }

 private:
  std::string prefix_;
};

/// Checks the ranges of `options` (VisitFields takes a non-const struct, so
/// a copy is visited).
template <class T>
void CheckRanges(T options) {
  RangeCheck check;
  options.VisitFields(check);
}

}  // namespace fmpc::vehicle::internal
