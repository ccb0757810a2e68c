#include "fmpc/scenario/results.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string_view>

#include "fmpc/io/files.hpp"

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
                      std::span<const sim::RunOutput> runs) {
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
    json.BeginObject()
        .Field("controller", run.controller)
        .Field("label", run.label)
        .Field("csv", run.controller + ".csv");
    json.Key("metrics");
    WriteMetricsJson(json, run.metrics);
    json.EndObject();
  }
  json.EndArray();
  json.EndObject();
  WriteFileAtomic(path, json.str());
}

void WriteResults(const std::string& dir, const sim::ScenarioRunner& runner,
                  std::span<const sim::RunOutput> runs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir + ": " + ec.message());
  // A reused folder must not describe earlier runs: the summary goes first (its
  // absence says "incomplete"), then the report, the figures and the CSVs of
  // controllers not in this run. Only files of the results format are touched.
  fs::remove(fs::path(dir) / "summary.json", ec);
  fs::remove(fs::path(dir) / "report.html", ec);
  fs::remove_all(fs::path(dir) / "figures", ec);
  for (const std::string_view name : sim::RunNames()) {
    fs::remove(fs::path(dir) / (std::string(name) + ".csv"), ec);
  }
  for (const sim::RunOutput& run : runs) WriteRunCsv(dir + "/" + run.controller + ".csv", run.rows);
  WriteReferenceCsv(dir + "/reference.csv", runner.ReferenceTable());
  // summary.json last: its presence says the folder is complete.
  WriteSummaryJson(dir + "/summary.json", runner.scenario(), runs);
}

}  // namespace fmpc::io
