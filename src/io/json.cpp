#include "fmpc/io/json.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <system_error>
#include <utility>

#include "fmpc/common/demand.hpp"

namespace fmpc::io {

// The document being built: members keep the order they were written in.
struct JsonWriter::Document {
  using Json = nlohmann::ordered_json;

  Json root;
  std::vector<Json*> open;         // containers begun and not ended, innermost last
  std::optional<std::string> key;  // the key written last, awaiting its value

  // Places `value` where the next value goes; returns it in its place.
  Json& Add(Json value) {
    if (open.empty()) {
      FMPC_DEMAND(root.is_null() && !key);  // one top-level value
      root = std::move(value);
      return root;
    }
    Json& parent = *open.back();
    if (parent.is_object()) {
      FMPC_DEMAND(key && !parent.contains(*key));  // a member needs a new key
      Json& member = parent[*key];
      key.reset();
      member = std::move(value);
      return member;
    }
    FMPC_DEMAND(!key);  // array elements have no key
    parent.push_back(std::move(value));
    return parent.back();
  }
};

JsonWriter::JsonWriter() : doc_(std::make_unique<Document>()) {}
JsonWriter::~JsonWriter() = default;
JsonWriter::JsonWriter(JsonWriter&&) noexcept = default;
JsonWriter& JsonWriter::operator=(JsonWriter&&) noexcept = default;

JsonWriter& JsonWriter::BeginObject() {
  doc_->open.push_back(&doc_->Add(Document::Json::object()));
  return *this;
}

JsonWriter& JsonWriter::BeginArray() {
  doc_->open.push_back(&doc_->Add(Document::Json::array()));
  return *this;
}

JsonWriter& JsonWriter::EndObject() {
  FMPC_DEMAND(!doc_->open.empty() && doc_->open.back()->is_object() && !doc_->key);
  doc_->open.pop_back();
  return *this;
}

JsonWriter& JsonWriter::EndArray() {
  FMPC_DEMAND(!doc_->open.empty() && doc_->open.back()->is_array());
  doc_->open.pop_back();
  return *this;
}

JsonWriter& JsonWriter::Key(std::string_view key) {
  FMPC_DEMAND(!doc_->open.empty() && doc_->open.back()->is_object() && !doc_->key);
  doc_->key = std::string(key);
  return *this;
}

JsonWriter& JsonWriter::Value(double v) {
  if (!std::isfinite(v)) return Null();
  // 10 significant digits: the value rounded as "%.10g" would print it. An
  // integral result is written as an integer ("3", not "3.0").
  char buf[32];
  const auto printed = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, 10);
  FMPC_DEMAND(printed.ec == std::errc());
  double rounded = 0.0;
  FMPC_DEMAND(std::from_chars(buf, printed.ptr, rounded).ec == std::errc());
  constexpr double kIntegerLimit = 1e10;  // "%.10g" switches to an exponent from here
  if (rounded == std::trunc(rounded) && std::abs(rounded) < kIntegerLimit) {
    doc_->Add(static_cast<std::int64_t>(rounded));
  } else {
    doc_->Add(rounded);
  }
  return *this;
}

JsonWriter& JsonWriter::Value(int v) { return Value(static_cast<long long>(v)); }

JsonWriter& JsonWriter::Value(long long v) {
  doc_->Add(static_cast<std::int64_t>(v));
  return *this;
}

JsonWriter& JsonWriter::Value(bool v) {
  doc_->Add(v);
  return *this;
}

JsonWriter& JsonWriter::Value(std::string_view v) {
  doc_->Add(std::string(v));
  return *this;
}

JsonWriter& JsonWriter::Null() {
  doc_->Add(nullptr);
  return *this;
}

const std::string& JsonWriter::str() const {
  FMPC_DEMAND(doc_->open.empty());  // the top-level value is complete
  // Two-space indentation; bytes that are not UTF-8 become U+FFFD. An object
  // at top level ends with a newline (a file's last line).
  text_ = doc_->root.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  if (doc_->root.is_object()) text_ += '\n';
  return text_;
}

}  // namespace fmpc::io
