// The scenario-key reference (docs/scenario_keys.md) generated from the
// options structs' VisitFields, so the documentation lists exactly the keys
// the loader accepts, with their units, defaults, the ranges the loader and
// the checker enforce (RangeText: "[a, b]", "(0, 1]", ">= 0", "> 0") and
// meanings.
#pragma once

#include <cmath>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/common/options.hpp"

namespace fmpc::io {

/// Options visitor (read-only) writing one Markdown table row per field.
class OptionsDocWriter {
 public:
  explicit OptionsDocWriter(std::string prefix, std::string* out)
      : prefix_(std::move(prefix)), out_(out) {}

  void Field(const char* key, const double& v, const FieldSpec& s) {
    Row(key, NumberText(v), s, true);
  }
  void Field(const char* key, const int& v, const FieldSpec& s) {
    Row(key, std::to_string(v), s, true);
  }
  void Field(const char* key, const bool& v, const FieldSpec& s) {
    Row(key, v ? "true" : "false", s, false);
  }
  void Field(const char* key, const std::string& v, const FieldSpec& s) {
    Row(key, v.empty() ? "\"\"" : v, s, false);
  }
  void Field(const char* key, const std::vector<double>& v, const FieldSpec& s) {
    std::string text = "[";
    for (std::size_t i = 0; i < v.size(); ++i) text += (i ? ", " : "") + NumberText(v[i]);
    Row(key, text + "]", s, true);
  }
  template <class E, std::size_t N>
  void Choice(const char* key, const E& v, std::span<const ChoiceName<E>, N> names,
              const FieldSpec& s) {
    std::string all;
    for (const auto& [name, e] : names) all += (all.empty() ? "" : " \\| ") + std::string(name);
    FieldSpec spec = s;
    Row(key, ChoiceToName(v, names), spec, false, all);
  }
  template <class T>
  void Section(const char* key, const T& sub) {
    OptionsDocWriter inner(Join(key), out_);
    fmpc::VisitFields(sub, inner);
  }
  template <class T>
  void List(const char* key, const std::vector<T>&, const FieldSpec& s) {
    Row(key, "[]", s, false, "list of maps:");
    const T item{};
    OptionsDocWriter inner(Join(key) + ".N", out_);
    fmpc::VisitFields(item, inner);
  }

 private:
  std::string Join(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }
  void Row(const char* key, const std::string& def, const FieldSpec& s, bool numeric,
           const std::string& values = "") {
    const std::string range = numeric ? RangeText(s) : values;
    *out_ += "| `" + Join(key) + "` | " + Escape(s.unit ? s.unit : "") + " | " + Escape(def) +
             " | " + range + " | " + Escape(s.doc ? s.doc : "") +
             (s.required ? " (required)" : "") + " |\n";
  }
  static std::string Escape(const std::string& text) {  // '|' would end a table cell
    std::string out;
    for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  }
  std::string prefix_;
  std::string* out_;
};

/// Markdown table of every key of `options` under `prefix`.
template <class T>
std::string OptionsMarkdown(const T& options, const std::string& prefix) {
  std::string out = "| key | unit | default | valid | meaning |\n|---|---|---|---|---|\n";
  OptionsDocWriter writer(prefix, &out);
  fmpc::VisitFields(options, writer);
  return out;
}

}  // namespace fmpc::io
