#include "fmpc/io/options_yaml.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>
#include <optional>
#include <sstream>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

#include "fmpc/common/text.hpp"

namespace fmpc::io {

namespace {

// Strict number parse: the whole text must be a finite decimal number.
bool ParseNumber(const std::string& text, double& out) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  const auto res = std::from_chars(first, last, out);
  return res.ec == std::errc() && res.ptr == last && std::isfinite(out);
}

// 1-based line of byte `offset` in `text`.
int LineOf(std::string_view text, std::size_t offset) {
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + offset, '\n'));
}

// Rejects text that is not UTF-8 (it would reach summary.json and the terminal).
void RequireUtf8(std::string_view text, const InputLocation& where, const std::string& what) {
  const std::size_t bad = InvalidUtf8At(text);
  if (bad == std::string_view::npos) return;
  // The line holding the byte: its number and column for a file, and its text
  // (up to 20 bytes either side) for the excerpt.
  const std::size_t newline = text.rfind('\n', bad);
  const std::size_t begin = newline == std::string_view::npos ? 0 : newline + 1;
  const std::size_t end = std::min(text.find('\n', bad), text.size());
  InputLocation at = where;
  std::string column;
  if (!at.file.empty() && at.file != "--set") {
    at.line = LineOf(text, bad);
    column = " at column " + std::to_string(bad - begin + 1);
  }
  const std::size_t first = std::max(begin, bad >= 20 ? bad - 20 : 0);
  ThrowInputError(at, what + " in UTF-8",
                  "the byte " + EchoText(text.substr(bad, 1)) + column + " in " +
                      Quoted(text.substr(first, std::min(end, bad + 20) - first)));
}

// The 1-based line of the `---` that starts the second document: the last
// marker line at or before `limit` (the second document's first token), or 0.
int SecondDocumentLine(std::string_view text, int limit) {
  int found = 0, line = 1;
  for (std::size_t start = 0; start <= text.size() && line <= limit; ++line) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view l = text.substr(start, end - start);
    if (l.substr(0, 3) == "---" && (l.size() == 3 || l[3] == ' ' || l[3] == '\t' || l[3] == '\r')) {
      found = line;
    }
    start = end + 1;
  }
  return found;
}

// What the parser's events tell of a text, read up to the start of its second
// document: that start, and the last quoted scalar of the first document (a
// quoted scalar carries the tag "!", a plain one "?").
class DocumentScan : public YAML::EventHandler {
 public:
  int documents = 0;
  std::optional<YAML::Mark> second_start;
  std::optional<YAML::Mark> last_quoted;
  void OnDocumentStart(const YAML::Mark& at) override {
    if (++documents == 2) second_start = at;
  }
  void OnScalar(const YAML::Mark& at, const std::string& tag, YAML::anchor_t,
                const std::string&) override {
    if (documents == 1 && tag == "!") last_quoted = at;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// Throws InputError unless `text` (no BOM) holds at most one document. Only
// two documents are ever asked of the parser: yaml-cpp 0.7 returns an endless
// run of empty documents after a top-level quoted scalar and a ',' (`"",`),
// on which YAML::LoadAll never ends (found by fuzz_vehicle).
DocumentScan ScanDocuments(std::string_view text, const std::string& file) {
  std::istringstream stream{std::string(text)};
  YAML::Parser parser(stream);
  DocumentScan scan;
  if (parser.HandleNextDocument(scan) && parser.HandleNextDocument(scan) && scan.second_start) {
    const int at = scan.second_start->line + 1;
    const int marker = SecondDocumentLine(text, at);
    if (marker > 0) {
      ThrowInputError({file, marker, ""}, "one YAML document",
                      "a second document starting with '---'");
    }
    ThrowInputError({file, at, ""}, "one YAML document",
                    "text after its end that yaml-cpp reads as another document (at column " +
                        std::to_string(scan.second_start->column + 1) + ")");
  }
  return scan;
}

// yaml-cpp reads a quote that is never closed as a string running to the end
// of the file (so the message would blame a later key). Throws InputError at
// the line of the opening quote `quoted` (the last quoted scalar of `text`, no
// BOM) when it has no closing quote: '"' closes a double-quoted string unless
// escaped by '\\', '\'' a single-quoted one unless doubled.
void RequireClosedQuote(std::string_view text, const YAML::Mark& quoted, const std::string& file) {
  if (quoted.pos < 0) return;
  const auto open = static_cast<std::size_t>(quoted.pos);
  if (open >= text.size() || (text[open] != '"' && text[open] != '\'')) return;
  const char quote = text[open];
  for (std::size_t i = open + 1; i < text.size(); ++i) {
    if (quote == '"' && text[i] == '\\') {
      ++i;
    } else if (text[i] == quote) {
      if (quote == '"' || i + 1 == text.size() || text[i + 1] != '\'') return;
      ++i;  // '' inside a single-quoted string
    }
  }
  ThrowInputError({file, quoted.line + 1, ""},
                  std::string("a closing ") + quote + " for the string opened at column " +
                      std::to_string(quoted.column + 1),
                  "none before the end of the file (an unterminated quoted string)");
}

}  // namespace

YAML::Node ParseYamlFile(const std::string& file) {
  const std::string text = ReadInputFile(file, "YAML file", kMaxYamlFileBytes);
  RequireUtf8(WithoutBom(text), {file, 0, ""}, "text");
  try {
    const DocumentScan scan = ScanDocuments(WithoutBom(text), file);
    if (scan.last_quoted) RequireClosedQuote(WithoutBom(text), *scan.last_quoted, file);
    YAML::Node root = YAML::Load(text);  // the first document only
    if (!root || root.IsNull()) return YAML::Node(YAML::NodeType::Map);
    return root;
  } catch (const YAML::DeepRecursion& e) {
    ThrowInputError({file, e.mark.line >= 0 ? e.mark.line + 1 : 0, ""},
                    "YAML nested less deeply (yaml-cpp's parser stops at a depth of 2000 calls)",
                    "deeper nesting");
  } catch (const YAML::Exception& e) {
    ThrowInputError({file, e.mark.line >= 0 ? e.mark.line + 1 : 0, ""}, "valid YAML",
                    "a syntax error (" + e.msg + ")");
  }
}

void ApplyOverride(YAML::Node& root, const std::string& assignment, YamlSource& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    ThrowInputError({"--set", 0, ""}, "KEY=VALUE with a dotted KEY such as road.mu=0.6",
                    Quoted(assignment));
  }
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  RequireUtf8(key, {"--set", 0, ""}, "a key");
  RequireUtf8(value, {"--set", 0, key}, "a value");
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  // Walk with explicit node handles: yaml-cpp's operator[] on a non-const
  // node creates missing map entries, which is what an override wants.
  YAML::Node node = root;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    if (part.empty()) {
      ThrowInputError({"--set", 0, key}, "a dotted key without empty parts", Quoted(key));
    }
    const bool last = i + 1 == parts.size();
    if (node.IsScalar()) {
      ThrowInputError({"--set", 0, key}, "a path through sections",
                      "a scalar at " + Quoted(parts[i - 1]));
    }
    if (node.IsSequence()) {
      std::size_t index = 0;
      const auto res = std::from_chars(part.data(), part.data() + part.size(), index);
      if (res.ec != std::errc() || res.ptr != part.data() + part.size() || index >= node.size()) {
        ThrowInputError({"--set", 0, key}, "a list index below " + std::to_string(node.size()),
                        Quoted(part));
      }
      YAML::Node child = node[index];
      if (last) {
        node[index] = value;
      } else {
        node.reset(child);
      }
      continue;
    }
    if (last) {
      node[part] = value;
    } else {
      YAML::Node child = node[part];
      if (!child.IsDefined() || child.IsNull()) {
        node[part] = YAML::Node(YAML::NodeType::Map);
        child = node[part];
      }
      node.reset(child);
    }
  }
  source.overridden[key] = value;
}

namespace internal {

YamlReader::YamlReader(const YAML::Node& map, std::string prefix, const YamlSource& source)
    : node_(map), prefix_(std::move(prefix)), source_(source) {}

std::string YamlReader::Join(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

std::string YamlReader::Where(const YAML::Node& node, const std::string& dotted) const {
  if (!dotted.empty()) {
    const auto it = source_.overridden.find(dotted);
    if (it != source_.overridden.end()) {
      return "--set " + dotted + "=" + EchoText(it->second) + ": ";
    }
    // A section that only an override made (--set nosuch.key=1): blame that override.
    for (const auto& [key, value] : source_.overridden) {
      if (key.rfind(dotted + ".", 0) == 0) return "--set " + key + "=" + EchoText(value) + ": ";
    }
  }
  std::string where = source_.file;
  const int line = node.Mark().line;
  if (line >= 0) where += ":" + std::to_string(line + 1);
  return where.empty() ? "" : where + ": ";
}

std::string YamlReader::OverridesOfSection() const {
  std::string list;
  for (const auto& [key, value] : source_.overridden) {
    if (prefix_.empty() || key.rfind(prefix_ + ".", 0) == 0) {
      list += (list.empty() ? "" : ", ") + ("--set " + key + "=" + EchoText(value));
    }
  }
  return list.empty() ? "" : " (with " + list + ")";
}

void YamlReader::Relocate(const InputError& error, bool keep_unlocated) const {
  const std::string what = error.what();
  const std::size_t colon = what.find(": ");
  const std::string key = colon == std::string::npos ? "" : what.substr(0, colon);
  // Walk KEY's components (".name", ".N" or "[N]") down from this section.
  YAML::Node at, mark;  // mark: the node whose line is shown (a map entry's key)
  at.reset(node_);
  mark.reset(node_);
  std::string dotted = prefix_;  // the override form of KEY (".N" indices)
  const bool found = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '.' || c == '[' ||
           c == ']';
  });
  for (std::size_t i = 0; found && i < key.size();) {
    const std::size_t end = std::min(key.find_first_of(".[]", i), key.size());
    const std::string part = key.substr(i, end - i);
    i = end + 1;
    if (part.empty()) continue;
    const YAML::Node& here = at;  // const: lookups never insert
    bool stepped = false;
    if (here.IsMap()) {
      for (const auto& entry : here) {
        if (entry.first.IsScalar() && entry.first.Scalar() == part) {
          mark.reset(entry.first);
          at.reset(entry.second);
          stepped = true;
          break;
        }
      }
    } else if (here.IsSequence() && part.size() < 9 &&
               part.find_first_not_of("0123456789") == std::string::npos &&
               std::stoul(part) < here.size()) {
      at.reset(here[std::stoul(part)]);
      mark.reset(at);
      stepped = true;
    }
    if (!stepped) break;  // not written (a default): the deepest node that is
    dotted += (dotted.empty() ? "" : ".") + part;
  }
  if (!found) {
    if (keep_unlocated) throw error;
    throw InputError(Where(node_) + (prefix_.empty() ? "" : prefix_ + ": ") + what +
                     OverridesOfSection());
  }
  const std::string where = Where(mark, dotted);
  throw InputError(where + Join(key) + what.substr(colon) +
                   (where.rfind("--set ", 0) == 0 ? "" : OverridesOfSection()));
}

void YamlReader::Fail(const std::string& dotted, const YAML::Node& node,
                      const std::string& expected, const std::string& found) const {
  throw InputError(Where(node, dotted) + dotted + ": expected " + expected + ", got " + found);
}

std::string YamlReader::Describe(const YAML::Node& node) {
  if (!node || node.IsNull()) return "nothing";
  if (node.IsScalar()) return Quoted(node.Scalar());
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "an unknown node";
}

YAML::Node YamlReader::Take(const char* key, const FieldSpec& spec) {
  seen_.insert(key);
  const YAML::Node& map = node_;
  YAML::Node child = map[key];
  if (!child.IsDefined() || child.IsNull()) {
    if (spec.required) {
      throw InputError(Where(node_) + Join(key) + ": expected a value (the key is required)" +
                       ", got nothing");
    }
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return child;
}

std::string YamlReader::ScalarText(const std::string& key, const YAML::Node& node,
                                   const std::string& expected) const {
  if (!node.IsScalar()) Fail(Join(key), node, expected, Describe(node));
  return node.Scalar();
}

double YamlReader::Number(const std::string& key, const YAML::Node& node,
                          const FieldSpec& spec) const {
  const std::string expected = ExpectedNumberText(spec, "a number");
  const std::string text = ScalarText(key, node, expected);
  double value = 0.0;
  if (!ParseNumber(text, value)) Fail(Join(key), node, expected, Quoted(text));
  if (!InRange(value, spec)) Fail(Join(key), node, expected, EchoText(text));
  return value;
}

void YamlReader::Field(const char* key, double& value, const FieldSpec& spec) {
  const YAML::Node node = Take(key, spec);
  if (node) value = Number(key, node, spec);
}

void YamlReader::Field(const char* key, int& value, const FieldSpec& spec) {
  const YAML::Node node = Take(key, spec);
  if (!node) return;
  const std::string expected = ExpectedNumberText(spec, "an integer");
  const double number = Number(key, node, spec);
  if (number != std::floor(number) || std::abs(number) > std::numeric_limits<int>::max()) {
    Fail(Join(key), node, expected, Quoted(node.Scalar()));
  }
  value = static_cast<int>(number);
}

void YamlReader::Field(const char* key, bool& value, const FieldSpec& spec) {
  const YAML::Node node = Take(key, spec);
  if (!node) return;
  const std::string text = ScalarText(key, node, "true or false");
  if (text == "true") {
    value = true;
  } else if (text == "false") {
    value = false;
  } else {
    Fail(Join(key), node, "true or false", Quoted(text));
  }
}

void YamlReader::Field(const char* key, std::string& value, const FieldSpec& spec) {
  const YAML::Node node = Take(key, spec);
  if (node) value = ScalarText(key, node, "text");
}

void YamlReader::Field(const char* key, std::vector<double>& value, const FieldSpec& spec) {
  const YAML::Node node = Take(key, spec);
  if (!node) return;
  if (!node.IsSequence()) Fail(Join(key), node, "a list of numbers", Describe(node));
  std::vector<double> read;
  read.reserve(node.size());
  for (std::size_t i = 0; i < node.size(); ++i) {
    read.push_back(Number(std::string(key) + "." + std::to_string(i), node[i], spec));
  }
  value = std::move(read);
}

void YamlReader::Finish() const {
  std::set<std::string> keys;
  for (const auto& entry : node_) {
    const std::string key = entry.first.Scalar();
    if (!keys.insert(key).second) {  // yaml-cpp keeps the first of repeated keys silently
      throw InputError(Where(entry.first, Join(key)) + Join(key) +
                       ": expected each key once in a section, got " + Quoted(key) + " again");
    }
    if (seen_.count(key) == 0) {
      std::string known;
      for (const auto& k : seen_) known += (known.empty() ? "" : ", ") + k;
      throw InputError(Where(entry.first, Join(key)) + Join(key) +
                       ": expected a known key (one of: " + known + "), got unknown key " +
                       Quoted(key));
    }
  }
}

}  // namespace internal
}  // namespace fmpc::io
