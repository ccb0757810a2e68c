// fmpc._core: the C++ side of the Python package `fmpc` (docs/python.md).
// One translation unit (pybind11 compiles are slow). The pure-Python part,
// python/fmpc/__init__.py, wraps these into the documented API.
//
// Copies: a run's log is transposed once from rows into columns (LogColumns);
// each numpy array then owns its column's std::vector through a capsule, with
// no further copy. Vectors of 3 or 6 numbers (forces, measurements) are
// returned as new numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "fmpc/common/error.hpp"
#include "fmpc/control/allocation.hpp"
#include "fmpc/control/factory.hpp"
#include "fmpc/io/json.hpp"
#include "fmpc/nmpc/nmpc.hpp"
#include "fmpc/qp/qp_solver.hpp"
#include "fmpc/scenario/results.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/disturbance.hpp"
#include "fmpc/sim/logger.hpp"
#include "fmpc/sim/plant.hpp"
#include "fmpc/sim/runner.hpp"
#include "fmpc/sim/sensor.hpp"

namespace py = pybind11;

using Array = py::array_t<double, py::array::forcecast>;  // any numbers, as float64

namespace fmpc::python {
namespace {

// A scenario with what it was loaded from (so errors found later, when the
// runner checks it, name the file and line as the CLI does).
struct LoadedScenario {
  std::string source;
  std::vector<std::string> overrides;
  sim::Scenario scenario;
};

// The runner of one scenario, shared by the runs, controllers and plants made
// from it (they keep its reference alive).
struct Simulation {
  explicit Simulation(const LoadedScenario& s) : loaded(s), runner(Make(s)) {}
  static sim::ScenarioRunner Make(const LoadedScenario& s) {
    try {
      return sim::ScenarioRunner(s.scenario);
    } catch (const InputError& e) {
      io::LocateScenarioError(s.source, s.overrides, e);  // adds the file and line
    }
  }
  LoadedScenario loaded;
  sim::ScenarioRunner runner;
};
using SimulationPtr = std::shared_ptr<const Simulation>;

template <class T>
py::array_t<T> OwnedArray(std::vector<T>&& v) {
  auto* owned = new std::vector<T>(std::move(v));
  py::capsule free(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(static_cast<py::ssize_t>(owned->size()), owned->data(), free);
}

py::array_t<double> Vector(std::initializer_list<double> values) {
  py::array_t<double> a(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), a.mutable_data());
  return a;
}

// [x, y, psi, vx, vy, yaw_rate] and t as a control::Measurement.
control::Measurement ToMeasurement(const Array& m, double t) {
  if (m.ndim() != 1 || m.shape(0) != 6) {
    throw InputError("measurement: expected 6 numbers [x, y, psi, vx, vy, yaw_rate], got shape (" +
                     std::to_string(m.ndim() > 0 ? m.shape(0) : 0) + ",)");
  }
  const double* d = m.data();
  return {t, {d[0], d[1], d[2], d[3], d[4], d[5]}};
}

py::array_t<double> FromMeasurement(const control::Measurement& m) {
  const model::BodyMeasurement& b = m.body;
  return Vector({b.x, b.y, b.psi, b.vx, b.vy, b.yaw_rate});
}

model::Input ToInput(const Array& u) {
  if (u.ndim() != 1 || u.shape(0) != 3) {
    throw InputError("force: expected 3 numbers [F_x, F_y, M_z]");
  }
  return model::Input(u.data()[0], u.data()[1], u.data()[2]);
}

py::array_t<double> FromInput(const model::Input& u) { return Vector({u.fx(), u.fy(), u.mz()}); }

// One run's output: metrics as summary.json's JSON text, the log as columns.
struct Run {
  sim::RunOutput output;
  std::string MetricsJson() const {
    io::JsonWriter json;
    io::WriteMetricsJson(json, output.metrics);
    return json.str();
  }
  py::dict Columns() const {
    py::dict d;
    for (sim::LogColumn& c : sim::LogColumns(output.rows)) {
      switch (c.kind) {
        case sim::LogColumn::Kind::kReal:
          d[py::str(c.name)] = OwnedArray(std::move(c.real));
          break;
        case sim::LogColumn::Kind::kInteger:
          d[py::str(c.name)] = OwnedArray(std::move(c.integer));
          break;
        case sim::LogColumn::Kind::kText: {
          std::vector<std::string> text(c.text.begin(), c.text.end());
          d[py::str(c.name)] = py::array(py::cast(text));
          break;
        }
      }
    }
    return d;
  }
};

// A controller made by name from the factory, on a simulation's reference.
struct Controller {
  Controller(SimulationPtr s, const std::string& name) : sim(std::move(s)) {
    const sim::Scenario& sc = sim->runner.scenario();
    impl = control::MakeController(name, sc.controller, sim->runner.reference(),
                                   sim::EstimatedMu(sc), sim::CapabilityFor(sc), "controller name");
  }
  SimulationPtr sim;
  std::unique_ptr<control::Controller> impl;

  py::dict Step(const Array& m, double t) {
    const control::StepResult& r = impl->Step(ToMeasurement(m, t));
    py::dict d;
    d["force"] = FromInput(r.force);
    d["status"] = std::string(qp::ToString(r.qp.status));
    d["fallback"] = r.fallback;
    d["qp_iterations"] = r.qp.iterations;
    d["solve_time_us"] = r.qp.solve_time_us;
    d["step_time_us"] = r.step_time_us;
    d["s"] = r.location.projection.s;
    d["e"] = r.location.projection.e;
    return d;
  }
};

// The plant sim.plant names, with the runner's environment (disturbances at
// the station the truth projects to, located as the runner does).
struct Plant {
  explicit Plant(SimulationPtr s)
      : sim(std::move(s)),
        rates(sim::RatesOf(sim->runner.scenario())),
        impl(sim::MakePlant(sim->runner.scenario(), sim->runner.reference(), rates)),
        disturbances(sim->runner.scenario()) {
    Reset();
  }
  SimulationPtr sim;
  sim::Rates rates;
  std::unique_ptr<sim::Plant> impl;
  sim::Disturbances disturbances;
  double s_log = 0.0;
  long k = 0;  // allocation periods since reset: t = k T_a, as the runner counts

  [[nodiscard]] double t() const { return static_cast<double>(k) * rates.allocation_period; }

  void Reset() {
    const sim::Scenario& sc = sim->runner.scenario();
    const model::Reference& ref = sim->runner.reference();
    const model::ReferencePoint r0 = ref.At(sc.initial.s);
    impl->Reset(sc.initial, r0, sc.initial.vx < 0 ? r0.v : sc.initial.vx);
    s_log = ref.LocateGlobal(impl->Measure(0.0).body).projection.s;
    k = 0;
  }
  bool Advance(const Array& u, Controller* controller, bool continuous) {
    const model::Reference& ref = sim->runner.reference();
    const control::Measurement truth = impl->Measure(t());
    const model::Location loc = ref.Locate(truth.body, s_log);
    s_log = loc.projection.s;
    const bool per_stage = continuous && controller != nullptr;
    const bool ok =
        impl->Advance({per_stage ? controller->impl.get() : nullptr, ToInput(u), per_stage},
                      disturbances.At(t(), s_log, loc.ref.psi_p));
    ++k;
    return ok;
  }
};

py::dict AllocationToDict(const control::AllocationResult& r) {
  py::dict d;
  d["steer"] =
      Vector({r.command.steer[0], r.command.steer[1], r.command.steer[2], r.command.steer[3]});
  d["torque"] =
      Vector({r.command.torque[0], r.command.torque[1], r.command.torque[2], r.command.torque[3]});
  d["residual"] = Vector({r.residual(0), r.residual(1), r.residual(2)});
  d["ok"] = r.status == control::AllocationStatus::kOk;
  d["solves"] = r.solves;
  return d;
}

// Feedback as a (4, 8) array: per wheel [steer, omega, fz, kappa, alpha, fy, u, v].
control::AllocationFeedback ToFeedback(const Array& f) {
  if (f.ndim() != 2 || f.shape(0) != 4 || f.shape(1) != 8) {
    throw InputError(
        "feedback: expected a (4, 8) array, per wheel [steer, omega, fz, kappa, alpha, fy, u, v]");
  }
  control::AllocationFeedback fb;
  auto a = f.unchecked<2>();
  for (py::ssize_t w = 0; w < 4; ++w) {
    fb.wheels[static_cast<std::size_t>(w)] = {a(w, 0), a(w, 1), a(w, 2), a(w, 3),
                                              a(w, 4), a(w, 5), a(w, 6), a(w, 7)};
  }
  return fb;
}

void BindScenario(py::module_& module) {
  py::class_<LoadedScenario>(module, "Scenario",
                             "A loaded, validated scenario (fmpc.load_scenario).")
      .def_readonly("source", &LoadedScenario::source, "the name or file it was loaded from")
      .def_readonly("overrides", &LoadedScenario::overrides, "the KEY=VALUE overrides applied")
      .def_property_readonly("name", [](const LoadedScenario& s) { return s.scenario.name; })
      .def_property_readonly("description",
                             [](const LoadedScenario& s) { return s.scenario.description; })
      .def(
          "settings_json",
          [](const LoadedScenario& s) {
            io::JsonWriter json;
            io::WriteOptionsJson(json, s.scenario);
            return json.str();
          },
          "summary.json's `settings` (every key, effective values) as JSON text");
  module.def(
      "load_scenario",
      [](const std::string& name, const std::vector<std::string>& overrides) {
        return LoadedScenario{name, overrides, io::LoadScenario(name, overrides)};
      },
      py::arg("name_or_path"), py::arg("overrides") = std::vector<std::string>{},
      "Loads a shipped scenario name or YAML file with KEY=VALUE overrides (as --set).");
  module.def("scenario_names", [] {
    std::vector<std::string> names;
    for (const auto& info : io::ListScenarios()) names.push_back(info.name);
    return names;
  });
}

void BindRuns(py::module_& module) {
  py::class_<Run>(module, "Run")
      .def_property_readonly("controller", [](const Run& r) { return r.output.controller; })
      .def_property_readonly("label", [](const Run& r) { return r.output.label; })
      .def("metrics_json", &Run::MetricsJson)
      .def("columns", &Run::Columns)
      .def_property_readonly("rows", [](const Run& r) { return r.output.rows.size(); });
  py::class_<Simulation, std::shared_ptr<Simulation>>(module, "Simulation")
      .def(py::init<const LoadedScenario&>(), py::arg("scenario"))
      .def(
          "run",
          [](const Simulation& s, const std::string& name) {
            s.runner.Check(name, "controller");
            py::gil_scoped_release release;  // a run holds no Python object
            return Run{s.runner.Run(name)};
          },
          py::arg("controller"))
      .def_property_readonly(
          "allocation_period",
          [](const Simulation& s) { return sim::RatesOf(s.runner.scenario()).allocation_period; })
      .def_property_readonly(
          "mpc_every",
          [](const Simulation& s) { return sim::RatesOf(s.runner.scenario()).mpc_every; })
      .def_property_readonly(
          "steps", [](const Simulation& s) { return sim::RatesOf(s.runner.scenario()).steps; })
      .def_property_readonly(
          "noisy", [](const Simulation& s) { return s.runner.scenario().sim.noise.enabled(); })
      .def_property_readonly("computation_delay", [](const Simulation& s) {
        return s.runner.scenario().sim.computation_delay;
      });
  module.def(
      "write_results",
      [](const std::string& dir, const Simulation& s, const std::vector<const Run*>& runs,
         const std::string& log_format, bool summary_only) {
        io::ResultsOptions options{io::LogFormat::kCsv, summary_only};
        bool known = false;
        for (const auto& [name, format] : io::kLogFormatNames) {
          if (log_format == name) options.log_format = format, known = true;
        }
        if (!known) {
          ThrowInputError({"", 0, "log_format"}, "csv or npz", Quoted(log_format));
        }
        std::vector<sim::RunOutput> outputs;
        for (const Run* r : runs) outputs.push_back(r->output);
        io::WriteResults(dir, s.runner, outputs, options);
      },
      py::arg("dir"), py::arg("simulation"), py::arg("runs"), py::arg("log_format") = "csv",
      py::arg("summary_only") = false);
  module.def(
      "default_metrics_json",
      [] {
        io::JsonWriter json;
        io::WriteMetricsJson(json, sim::Metrics{});
        return json.str();
      },
      "summary.json's metrics object of an empty run (the metric names, in order)");
  module.def("run_names", [] {
    std::vector<std::string> names;
    for (const std::string_view n : sim::RunNames()) names.emplace_back(n);
    return names;
  });
  module.def("controller_names", [] {
    std::vector<std::pair<std::string, std::string>> names;
    for (const control::ControllerEntry& e : control::Controllers())
      names.emplace_back(e.name, e.label);
    return names;
  });
}

void BindLoopParts(py::module_& module) {
  py::class_<Controller>(module, "Controller")
      .def(py::init([](const std::shared_ptr<Simulation>& s, const std::string& name) {
             return std::make_unique<Controller>(s, name);
           }),
           py::arg("simulation"), py::arg("name"))
      .def_property_readonly("name",
                             [](const Controller& c) { return std::string(c.impl->name()); })
      .def(
          "reset",
          [](Controller& c, const Array& m, double t) { c.impl->Reset(ToMeasurement(m, t)); },
          py::arg("measurement"), py::arg("t") = 0.0)
      .def("step", &Controller::Step, py::arg("measurement"), py::arg("t"))
      .def(
          "force",
          [](Controller& c, const Array& m, double t) {
            return FromInput(c.impl->Force(ToMeasurement(m, t)));
          },
          py::arg("measurement"), py::arg("t"));
  py::class_<Plant>(module, "Plant")
      .def(
          py::init([](const std::shared_ptr<Simulation>& s) { return std::make_unique<Plant>(s); }),
          py::arg("simulation"))
      .def("reset", &Plant::Reset)
      .def_property_readonly("t", &Plant::t,
                             "the plant's time [s]: allocation periods advanced x T_a")
      .def("measure", [](const Plant& p) { return FromMeasurement(p.impl->Measure(p.t())); })
      .def(
          "command",
          [](Plant& p, const Array& u, bool open_loop) {
            p.impl->Command(ToInput(u), open_loop, p.t());
          },
          py::arg("force"), py::arg("open_loop") = false)
      .def("advance", &Plant::Advance, py::arg("force"), py::arg("controller") = nullptr,
           py::arg("continuous") = false);
  py::class_<sim::Sensor>(module, "Sensor")
      .def(py::init([](const LoadedScenario& s) { return sim::Sensor(s.scenario.sim); }))
      .def("noisy", [](sim::Sensor& s, const Array& m,
                       double t) { return FromMeasurement(s.Noisy(ToMeasurement(m, t))); })
      .def("for_step", [](sim::Sensor& s, const Array& m, double t) {
        return FromMeasurement(s.ForStep(ToMeasurement(m, t)));
      });
  py::class_<control::Allocator>(module, "Allocator")
      .def(py::init([](const LoadedScenario& s) {
        return control::Allocator(s.scenario.vehicle, s.scenario.allocation,
                                  s.scenario.sim.allocation_period);
      }))
      .def("reset", &control::Allocator::Reset)
      .def(
          "allocate",
          [](control::Allocator& a, const Array& u, const Array& feedback, double mu) {
            const model::Input in = ToInput(u);
            return AllocationToDict(
                a.Allocate(Eigen::Vector3d(in.fx(), in.fy(), in.mz()), ToFeedback(feedback), mu));
          },
          py::arg("force"), py::arg("feedback"), py::arg("mu"));
}

}  // namespace
}  // namespace fmpc::python

PYBIND11_MODULE(_core, m) {
  m.doc() = "fmpc's C++ core (use the package fmpc, docs/python.md)";
  py::register_exception<fmpc::InputError>(m, "InputError", PyExc_ValueError);
  fmpc::nmpc::RegisterNmpc();  // `nmpc` in the controller table (fmpc::nmpc, IPOPT)
  fmpc::python::BindScenario(m);
  fmpc::python::BindRuns(m);
  fmpc::python::BindLoopParts(m);
}
