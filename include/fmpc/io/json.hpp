// A small streaming JSON writer (summary.json, `fmpc qp --json`) and the
// options visitor that writes an options struct as a JSON object. The
// document is built and printed by nlohmann-json (an ordered_json, so members
// keep the order they were written in); nlohmann stays out of this header.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fmpc/common/options.hpp"

namespace fmpc::io {

/// Builds one JSON value (usually an object) call by call; str() prints it
/// with two-space indentation, `"key": value`, one member or element per
/// line, and a final newline after a top-level object.
///
/// Numbers: integers as given. A double is rounded to 10 significant digits
/// (as "%.10g" rounds); below 1e10 an integral result prints as an integer
/// ("3"), any other is printed by nlohmann-json (Grisu2: text that reads back
/// as the rounded value, the same as "%.10g" except that about 1 value in 700
/// prints with 17 digits, e.g. 6.4860174120000004e-12, and 1e10 <= |v| < 1e15
/// prints without exponent, e.g. 12345678900.0). -0 prints as 0. Non-finite
/// doubles are null (JSON has no NaN). Strings are UTF-8; invalid bytes
/// become U+FFFD.
///
/// Misuse (a value without a key inside an object, a key repeated in one
/// object, a key inside an array, unbalanced End, two top-level values,
/// str() before the top-level value is complete) is a programming error
/// (FMPC_DEMAND).
class JsonWriter {
 public:
  JsonWriter();
  ~JsonWriter();
  JsonWriter(JsonWriter&&) noexcept;
  JsonWriter& operator=(JsonWriter&&) noexcept;
  JsonWriter(const JsonWriter&) = delete;
  JsonWriter& operator=(const JsonWriter&) = delete;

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
  /// The JSON text of the complete top-level value.
  [[nodiscard]] const std::string& str() const;

 private:
  struct Document;  // the nlohmann::ordered_json being built (json.cpp)
  std::unique_ptr<Document> doc_;
  mutable std::string text_;  // str()'s result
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
