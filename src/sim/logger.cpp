#include "fmpc/sim/logger.hpp"

#include <tuple>
#include <type_traits>

#include "fmpc/qp/qp_solver.hpp"

namespace fmpc::sim {

void FillRow(LogRow& row, const RowSources& src) noexcept {
  const model::BodyMeasurement& b = src.truth->body;
  row.t = src.t;
  std::tie(row.x, row.y, row.psi, row.vx, row.vy, row.yaw_rate) =
      std::tie(b.x, b.y, b.psi, b.vx, b.vy, b.yaw_rate);

  const model::Location& loc = *src.location;
  row.s = loc.projection.s;
  row.e = loc.projection.e;
  row.heading_error = loc.states.x.psi();
  row.speed_error = loc.states.x.v();
  row.v_tangential = loc.states.x.v() + loc.ref.v;
  row.v_ref = loc.ref.v;
  row.psi_path = loc.ref.psi_p;
  row.psi_ref = loc.ref.psi_p + loc.ref.psi_pv;

  row.vy_limit = src.limits[0];
  row.yaw_rate_limit = src.limits[1];

  row.fx_cmd = src.command.fx();
  row.fy_cmd = src.command.fy();
  row.mz_cmd = src.command.mz();

  if (src.environment != nullptr) {
    const Environment& env = *src.environment;
    row.dist_fy = env.side_force;
    row.dist_mz = env.yaw_moment;
    row.road_mu = env.mu;
    row.grade = env.grade;
    row.bank = env.bank;
  }

  if (src.controller != nullptr) {
    const control::StepResult& last = src.controller->last();
    row.solve_time_us = last.qp.solve_time_us;
    row.step_time_us = last.step_time_us;
    row.qp_iterations = last.qp.iterations;
    row.status = qp::ToString(last.qp.status);
    row.fallback = last.fallback ? 1 : 0;
    row.stage_cost =
        control::ClosedLoopStageCost(src.cost, last.location.states.x, last.model_force,
                                     last.reference_force, {last.vy_limit, last.yaw_rate_limit});
  }
}

namespace {

// Read-only visitors of LogRow::VisitFields: one declares the columns, the
// other appends one row's values to them in the same order.
struct ColumnDeclarer {
  std::vector<LogColumn>* columns;
  std::size_t rows;
  template <class T>
  void Field(const char* name, const T&, const FieldSpec&) {
    LogColumn& c = columns->emplace_back();
    c.name = name;
    if constexpr (std::is_same_v<T, double>) {
      c.kind = LogColumn::Kind::kReal;
      c.real.reserve(rows);
    } else if constexpr (std::is_same_v<T, int>) {
      c.kind = LogColumn::Kind::kInteger;
      c.integer.reserve(rows);
    } else {
      c.kind = LogColumn::Kind::kText;
      c.text.reserve(rows);
    }
  }
};

struct ColumnAppender {
  std::vector<LogColumn>* columns;
  std::size_t i = 0;
  void Field(const char*, const double& v, const FieldSpec&) { (*columns)[i++].real.push_back(v); }
  void Field(const char*, const int& v, const FieldSpec&) { (*columns)[i++].integer.push_back(v); }
  void Field(const char*, const std::string_view& v, const FieldSpec&) {
    (*columns)[i++].text.push_back(v);
  }
};

}  // namespace

std::vector<LogColumn> LogColumns(std::span<const LogRow> rows) {
  std::vector<LogColumn> columns;
  ColumnDeclarer declarer{&columns, rows.size()};
  const LogRow empty{};
  fmpc::VisitFields(empty, declarer);
  for (const LogRow& row : rows) {
    ColumnAppender appender{&columns};
    fmpc::VisitFields(row, appender);
  }
  return columns;
}

}  // namespace fmpc::sim
