// A small streaming JSON writer (summary.json, `fmpc qp --json`) and the
// options visitor that writes an options struct as a JSON object.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fmpc/common/options.hpp"

namespace fmpc::io {

/// Appends compact-but-readable JSON text to a string. Non-finite numbers are
/// written as null (JSON has no NaN). Misuse (a value without a key inside an
/// object, unbalanced End) is a programming error.
class JsonWriter {
 public:
  JsonWriter& BeginObject();
  JsonWriter& EndObject();
  JsonWriter& BeginArray();
  JsonWriter& EndArray();
  JsonWriter& Key(std::string_view key);
  JsonWriter& Value(double v);
  JsonWriter& Value(int v);
  JsonWriter& Value(long long v);
  JsonWriter& Value(std::size_t v) { return Value(static_cast<long long>(v)); }
  JsonWriter& Value(bool v);
  JsonWriter& Value(std::string_view v);
  JsonWriter& Value(const char* v) { return Value(std::string_view(v)); }
  JsonWriter& Null();
  /// Key(key).Value(v) in one call.
  template <class T>
  JsonWriter& Field(std::string_view key, const T& v) {
    Key(key);
    return Value(v);
  }
  [[nodiscard]] const std::string& str() const { return out_; }

 private:
  void BeforeValue();
  void WriteString(std::string_view v);
  void Newline();
  std::string out_;
  std::vector<bool> first_;  // per open container: no element written yet
  bool after_key_ = false;
};

/// Visitor (read-only) writing each field of an options struct, or of any
/// record listed the same way (sim::Metrics), as a JSON member; a Section is a
/// nested object.
class OptionsJsonWriter {
 public:
  explicit OptionsJsonWriter(JsonWriter& json) : json_(json) {}
  void Field(const char* key, const double& v, const FieldSpec&) { json_.Field(key, v); }
  void Field(const char* key, const int& v, const FieldSpec&) { json_.Field(key, v); }
  void Field(const char* key, const bool& v, const FieldSpec&) { json_.Field(key, v); }
  void Field(const char* key, const std::string& v, const FieldSpec&) { json_.Field(key, v); }
  void Field(const char* key, const std::vector<double>& v, const FieldSpec&) {
    json_.Key(key).BeginArray();
    for (double x : v) json_.Value(x);
    json_.EndArray();
  }
  template <class E, std::size_t N>
  void Choice(const char* key, const E& v, std::span<const ChoiceName<E>, N> names,
              const FieldSpec&) {
    json_.Field(key, ChoiceToName(v, names));
  }
  template <class T>
  void Section(const char* key, const T& sub) {
    json_.Key(key);
    WriteObject(sub);
  }
  template <class T>
  void List(const char* key, const std::vector<T>& items, const FieldSpec&) {
    json_.Key(key).BeginArray();
    for (const T& item : items) WriteObject(item);
    json_.EndArray();
  }
  template <class T>
  void WriteObject(const T& options) {
    json_.BeginObject();
    fmpc::VisitFields(options, *this);
    json_.EndObject();
  }

 private:
  JsonWriter& json_;
};

/// The options struct (or record) as a JSON object value (after a Key, or at
/// top level).
template <class T>
void WriteOptionsJson(JsonWriter& json, const T& options) {
  OptionsJsonWriter(json).WriteObject(options);
}

}  // namespace fmpc::io
