#include "fmpc/io/results.hpp"

#include <cstdio>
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

}  // namespace fmpc::io
