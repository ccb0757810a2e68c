// Fills one LogRow (log.hpp lists the columns) from its named sources. Each
// column comes from exactly one source:
//
//   time, truth      t, x, y, psi, vx, vy, yaw_rate      (the plant's true state)
//   location         s, e, heading_error, speed_error, v_tangential, v_ref,
//                    psi_path, psi_ref                   (truth on the reference)
//   limits           vy_limit, yaw_rate_limit            (at the true v_x)
//   command          fx_cmd, fy_cmd, mz_cmd              (the controller's forces)
//   controller       solve_time_us, step_time_us, qp_iterations, status, fallback,
//                    stage_cost (the common cost of its last sample, with `cost`)
//   environment      dist_fy, dist_mz, road_mu, grade, bank   (Disturbances::At)
//   plant            ax, ay, fx, fy, mz and the wheels   (Plant::Log)
//   runner           mpc_step
//
// A new column is its field in LogRow's listing and one line here from its
// source (or in Plant::Log for a plant quantity).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "fmpc/control/common_cost.hpp"
#include "fmpc/control/controller.hpp"
#include "fmpc/model/reference.hpp"
#include "fmpc/model/types.hpp"
#include "fmpc/sim/disturbance.hpp"
#include "fmpc/sim/log.hpp"

namespace fmpc::sim {

struct RowSources {
  double t = 0.0;                               ///< time [s]
  const control::Measurement* truth = nullptr;  ///< true state
  const model::Location* location = nullptr;    ///< truth located on the reference
  std::array<double, 2> limits{};  ///< {v_y,max, γ_max} at the true v_x (estimated μ)
  model::Input command = model::Input::Zero();      ///< commanded global forces
  const control::Controller* controller = nullptr;  ///< nullptr for an open-loop run
  const Environment* environment = nullptr;         ///< the plant's surroundings (nullptr: none)
  control::CommonCostWeights cost;                  ///< weights of the common cost (stage_cost)
};

/// Writes every column but the plant's and mpc_step.
void FillRow(LogRow& row, const RowSources& sources) noexcept;

/// One column of a log, the rows transposed (the npz writer's and the Python
/// bindings' view of the log). Exactly one of the vectors is filled, as
/// `kind` says.
struct LogColumn {
  enum class Kind { kReal, kInteger, kText };
  std::string name;  ///< the CSV column name
  Kind kind = Kind::kReal;
  std::vector<double> real;            ///< kReal
  std::vector<std::int32_t> integer;   ///< kInteger
  std::vector<std::string_view> text;  ///< kText (names with static storage)
};

/// The columns of `rows`, in LogRow::VisitFields (CSV) order.
[[nodiscard]] std::vector<LogColumn> LogColumns(std::span<const LogRow> rows);

}  // namespace fmpc::sim
