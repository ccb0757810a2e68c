#include "fmpc/scenario/results.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <vector>

#include "fmpc/io/files.hpp"
#include "fmpc/scenario/npz.hpp"
#include "fmpc/sim/logger.hpp"

namespace fmpc::io {

namespace {

// Read-only visitors of sim::LogRow::VisitFields.
struct HeaderWriter {
  std::string* out;
  template <class T>
  void Field(const char* name, const T&, const FieldSpec&) const {
    if (!out->empty()) *out += ',';
    *out += name;
  }
};

struct ValueWriter {
  std::string* out;
  bool first = true;
  void Sep() {
    if (!first) *out += ',';
    first = false;
  }
  void Field(const char*, const double& v, const FieldSpec&) {
    Sep();
    char buf[32];
    const int n = std::snprintf(buf, sizeof(buf), "%.9g", v);
    out->append(buf, static_cast<std::size_t>(n));
  }
  void Field(const char*, const int& v, const FieldSpec&) {
    Sep();
    *out += std::to_string(v);
  }
  void Field(const char*, const std::string_view& v, const FieldSpec&) {
    Sep();
    *out += v;
  }
};

}  // namespace

std::string RunCsvHeader() {
  std::string header;
  HeaderWriter writer{&header};
  const sim::LogRow row{};
  fmpc::VisitFields(row, writer);
  return header;
}

void WriteRunCsv(const std::string& path, std::span<const sim::LogRow> rows) {
  AtomicFile file(path);
  constexpr std::size_t kChunk = 1 << 20;  // write in 1 MiB pieces, not one string per run
  std::string text = RunCsvHeader();
  text += '\n';
  text.reserve(kChunk + 4096);
  for (const sim::LogRow& row : rows) {
    ValueWriter writer{&text};
    fmpc::VisitFields(row, writer);
    text += '\n';
    if (text.size() >= kChunk) {
      file.Write(text);
      text.clear();
    }
  }
  file.Write(text);
  file.Commit();
}

std::string LogFileName(const sim::RunOutput& run, const ResultsOptions& options) {
  if (options.summary_only) return {};
  return run.controller + (options.log_format == LogFormat::kNpz ? ".npz" : ".csv");
}

namespace {

// Appends v as little-endian bytes (the npy data of one element).
template <class T>
void AppendLittleEndian(std::string& out, T v) {
  static_assert(std::endian::native == std::endian::little, "npz writer assumes little-endian");
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  out.append(bytes, sizeof(T));
}

NpyArray ToNpy(const sim::LogColumn& c) {
  NpyArray a{c.name, "", 0, {}};
  switch (c.kind) {
    case sim::LogColumn::Kind::kReal:
      a = {c.name, "<f8", c.real.size(), {}};
      for (const double v : c.real) AppendLittleEndian(a.bytes, v);
      break;
    case sim::LogColumn::Kind::kInteger:
      a = {c.name, "<i4", c.integer.size(), {}};
      for (const std::int32_t v : c.integer) AppendLittleEndian(a.bytes, v);
      break;
    case sim::LogColumn::Kind::kText: {
      std::size_t width = 1;  // numpy's "<U0" is not a valid element type
      for (const std::string_view v : c.text) width = std::max(width, v.size());
      a = {c.name, "<U" + std::to_string(width), c.text.size(), {}};
      for (const std::string_view v : c.text) {  // UTF-32 code units; the names are ASCII
        for (std::size_t i = 0; i < width; ++i) {
          AppendLittleEndian(a.bytes, static_cast<std::uint32_t>(
                                          i < v.size() ? static_cast<unsigned char>(v[i]) : 0));
        }
      }
      break;
    }
  }
  return a;
}

}  // namespace

void WriteRunNpz(const std::string& path, std::span<const sim::LogRow> rows) {
  std::vector<NpyArray> arrays;
  for (const sim::LogColumn& column : sim::LogColumns(rows)) arrays.push_back(ToNpy(column));
  WriteNpz(path, arrays);
}

void WriteMetricsJson(JsonWriter& json, const sim::Metrics& m) { WriteOptionsJson(json, m); }

void WriteReferenceCsv(const std::string& path, std::span<const sim::ReferenceRow> rows) {
  std::string text = "s,x,y,psi,kappa,v_ref,width_left,width_right\n";
  char buf[64];
  auto put = [&](double v, bool last) {
    if (std::isfinite(v)) {
      const int n = std::snprintf(buf, sizeof(buf), "%.9g", v);
      text.append(buf, static_cast<std::size_t>(n));
    }
    text += last ? '\n' : ',';
  };
  for (const sim::ReferenceRow& r : rows) {
    put(r.s, false);
    put(r.x, false);
    put(r.y, false);
    put(r.psi, false);
    put(r.kappa, false);
    put(r.v_ref, false);
    put(r.width_left, false);
    put(r.width_right, true);
  }
  WriteFileAtomic(path, text);
}

void WriteSummaryJson(const std::string& path, const sim::Scenario& scenario,
                      std::span<const sim::RunOutput> runs, const ResultsOptions& options) {
  JsonWriter json;
  json.BeginObject();
  json.Field("scenario", scenario.name).Field("description", scenario.description);
  json.Field("vehicle_file", scenario.vehicle_file);
  json.Key("vehicle");
  WriteOptionsJson(json, scenario.vehicle);
  json.Key("settings");
  WriteOptionsJson(json, scenario);
  json.Key("runs").BeginArray();
  for (const sim::RunOutput& run : runs) {
    json.BeginObject().Field("controller", run.controller).Field("label", run.label);
    if (const std::string log = LogFileName(run, options); !log.empty()) {
      json.Field(options.log_format == LogFormat::kNpz ? "npz" : "csv", log);
    }
    json.Key("metrics");
    WriteMetricsJson(json, run.metrics);
    json.EndObject();
  }
  json.EndArray();
  json.EndObject();
  WriteFileAtomic(path, json.str());
}

namespace {

namespace fs = std::filesystem;

// True for a manifest entry the tool may remove: a relative path of plain
// names (no "..", ".", root or empty part), not the manifest itself.
bool IsSafeEntry(const fs::path& rel) {
  if (rel.empty() || rel.has_root_path() || rel == kManifestName) return false;
  for (const fs::path& part : rel) {
    if (part.empty() || part == "." || part == "..") return false;
  }
  return true;
}

// True when every folder between `dir` and `dir/rel` is a real folder (no
// symbolic link), so that removing `dir/rel` cannot reach outside `dir`.
bool ParentsAreFolders(const fs::path& dir, const fs::path& rel) {
  fs::path at = dir;
  for (const fs::path& part : rel.parent_path()) {
    at /= part;
    std::error_code ec;
    if (fs::symlink_status(at, ec).type() != fs::file_type::directory) return false;
  }
  return true;
}

// The entries of dir/.fmpc-manifest ("#" lines are comments); none when the
// manifest is missing or not a regular file.
std::vector<std::string> ReadManifest(const fs::path& dir) {
  std::vector<std::string> entries;
  const fs::path path = dir / kManifestName;
  std::error_code ec;
  if (fs::symlink_status(path, ec).type() != fs::file_type::regular) return entries;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] != '#') entries.push_back(line);
  }
  return entries;
}

void WriteManifest(const fs::path& dir, const std::vector<std::string>& entries) {
  std::string text =
      "# fmpc results manifest (docs/outputs.md): the files fmpc wrote in this folder.\n"
      "# A later run into this folder removes only these; anything else is never touched.\n";
  for (const std::string& entry : entries) text += entry + '\n';
  WriteFileAtomic((dir / kManifestName).string(), text);
}

// Removes dir/<entry> for each safe entry naming a regular file reached
// through real folders only; then each folder an entry lay in, if empty.
void RemoveListed(const fs::path& dir, std::vector<std::string> entries) {
  // summary.json first: its absence says the folder is incomplete.
  std::stable_partition(entries.begin(), entries.end(),
                        [](const std::string& e) { return e == "summary.json"; });
  std::vector<fs::path> folders;
  for (const std::string& entry : entries) {
    const fs::path rel = fs::path(entry).lexically_normal();
    if (!IsSafeEntry(rel) || !ParentsAreFolders(dir, rel)) continue;
    std::error_code ec;
    if (fs::symlink_status(dir / rel, ec).type() != fs::file_type::regular) continue;
    fs::remove(dir / rel, ec);
    for (fs::path p = rel.parent_path(); !p.empty(); p = p.parent_path()) folders.push_back(p);
  }
  std::sort(folders.begin(), folders.end(), [](const fs::path& a, const fs::path& b) {
    return std::distance(a.begin(), a.end()) > std::distance(b.begin(), b.end());
  });
  for (const fs::path& folder : folders) {
    std::error_code ec;
    if (fs::is_empty(dir / folder, ec) && !ec) fs::remove(dir / folder, ec);  // only if empty
  }
}

}  // namespace

void WriteResults(const std::string& dir, const sim::ScenarioRunner& runner,
                  std::span<const sim::RunOutput> runs, const ResultsOptions& options) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir + ": " + ec.message());
  // This run's files, in writing order (summary.json last: its presence says
  // the folder is complete).
  std::vector<std::string> outputs;
  for (const sim::RunOutput& run : runs) {
    if (const std::string log = LogFileName(run, options); !log.empty()) outputs.push_back(log);
  }
  if (!options.summary_only) outputs.emplace_back("reference.csv");
  outputs.emplace_back("summary.json");
  // A reused folder must not describe earlier runs, and must keep every file
  // the tool did not write: remove exactly what the manifest lists, and
  // summary.json (an output name, replaced anyway) first even when unlisted,
  // so no old summary describes new CSVs. The manifest names the union before
  // writing, so an interruption before the end leaves nothing of ours unlisted.
  std::vector<std::string> listed = ReadManifest(dir);
  std::vector<std::string> doomed = listed;
  doomed.emplace_back("summary.json");
  RemoveListed(dir, doomed);
  for (const std::string& output : outputs) {
    if (std::find(listed.begin(), listed.end(), output) == listed.end()) listed.push_back(output);
  }
  WriteManifest(dir, listed);
  for (const sim::RunOutput& run : runs) {
    const std::string log = LogFileName(run, options);
    if (log.empty()) continue;
    if (options.log_format == LogFormat::kNpz) {
      WriteRunNpz(dir + "/" + log, run.rows);
    } else {
      WriteRunCsv(dir + "/" + log, run.rows);
    }
  }
  if (!options.summary_only) WriteReferenceCsv(dir + "/reference.csv", runner.ReferenceTable());
  WriteSummaryJson(dir + "/summary.json", runner.scenario(), runs, options);
  WriteManifest(dir, outputs);
}

}  // namespace fmpc::io
