#include "fmpc/io/results.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string_view>

#include "fmpc/io/files.hpp"

namespace fmpc::io {

namespace {

struct HeaderWriter {
  std::string* out;
  template <class T>
  void operator()(std::string_view name, const T&) const {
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
  void operator()(std::string_view, double v) {
    Sep();
    char buf[32];
    const int n = std::snprintf(buf, sizeof(buf), "%.9g", v);
    out->append(buf, static_cast<std::size_t>(n));
  }
  void operator()(std::string_view, int v) {
    Sep();
    *out += std::to_string(v);
  }
  void operator()(std::string_view, std::string_view v) {
    Sep();
    *out += v;
  }
};

}  // namespace

std::string RunCsvHeader() {
  std::string header;
  sim::LogRow{}.VisitColumns(HeaderWriter{&header});
  return header;
}

void WriteRunCsv(const std::string& path, std::span<const sim::LogRow> rows) {
  AtomicFile file(path);
  std::string text = RunCsvHeader();
  text += '\n';
  text.reserve(rows.size() * 700);
  for (const sim::LogRow& row : rows) {
    ValueWriter writer{&text};
    row.VisitColumns(writer);
    text += '\n';
  }
  file.Write(text);
  file.Commit();
}

void WriteMetricsJson(JsonWriter& json, const sim::Metrics& m) {
  json.BeginObject()
      .Field("rms_lateral_error_m", m.rms_lateral_error_m)
      .Field("max_lateral_error_m", m.max_lateral_error_m)
      .Field("rms_heading_error_rad", m.rms_heading_error_rad)
      .Field("max_heading_error_rad", m.max_heading_error_rad)
      .Field("rms_speed_error_mps", m.rms_speed_error_mps)
      .Field("max_speed_error_mps", m.max_speed_error_mps)
      .Field("peak_vy_ratio", m.peak_vy_ratio)
      .Field("peak_yaw_rate_ratio", m.peak_yaw_rate_ratio)
      .Field("rms_steer_rate_radps", m.rms_steer_rate_radps)
      .Field("rms_torque_rate_nmps", m.rms_torque_rate_nmps);
  json.Key("solve_time_us")
      .BeginObject()
      .Field("mean", m.solve_time_us.mean)
      .Field("p50", m.solve_time_us.p50)
      .Field("p99", m.solve_time_us.p99)
      .Field("max", m.solve_time_us.max)
      .EndObject();
  json.Key("qp_iterations")
      .BeginObject()
      .Field("mean", m.qp_iterations_mean)
      .Field("max", m.qp_iterations_max)
      .EndObject();
  json.Field("mpc_steps", m.mpc_steps)
      .Field("qp_failures", m.qp_failures)
      .Field("fallbacks", m.fallbacks)
      .Field("completed", m.completed)
      .Field("termination", m.termination)
      .Field("distance_m", m.distance_m)
      .Field("sim_time_s", m.sim_time_s)
      .Field("wall_time_s", m.wall_time_s)
      .EndObject();
}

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
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir + ": " + ec.message());
  for (const sim::RunOutput& run : runs) WriteRunCsv(dir + "/" + run.controller + ".csv", run.rows);
  WriteReferenceCsv(dir + "/reference.csv", runner.ReferenceTable());
  // summary.json last: its presence says the folder is complete.
  WriteSummaryJson(dir + "/summary.json", runner.scenario(), runs);
}

}  // namespace fmpc::io
