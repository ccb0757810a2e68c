"""fmpc: flatness-based MPC for autonomous vehicles, from Python (docs/python.md).

The scenario API::

    import fmpc
    sc = fmpc.load_scenario("paper", overrides={"road.mu": 0.6})
    result = fmpc.run(sc, "fmpc")          # any name of fmpc.controllers()
    result.metrics["rms_lateral_error_m"]  # the metrics of summary.json
    result.log["e"]                        # numpy arrays, one per CSV column
    result.log_frame()                     # the same as a pandas DataFrame
    results = fmpc.compare(sc, out="out/paper")   # like `fmpc compare`

The embedded API: a controller, the plant, the sensor and the allocator step by
step, so a loop closes in Python (see closed_loop below and docs/python.md).
Bad input raises fmpc.InputError (a ValueError) with the CLI's message.
"""

import json
import os
import pathlib


def _data_dir():
    """The folder of scenarios/, vehicles/, tracks/: $FMPC_DATA_DIR, else the
    source tree of a build-tree package, else <prefix>/share/fmpc of an
    installed one (<prefix>/lib/python3/dist-packages/fmpc)."""
    here = pathlib.Path(__file__).resolve().parent
    marker = here / "_data_dir.txt"
    if marker.is_file():
        return marker.read_text().strip()
    installed = here.parents[3] / "share" / "fmpc" if len(here.parents) > 3 else None
    if installed is not None and (installed / "scenarios").is_dir():
        return str(installed)
    return None


# The C++ core finds shipped scenarios through FMPC_DATA_DIR (io::DataDir):
# set it for this process unless the user did.
if not os.environ.get("FMPC_DATA_DIR") and _data_dir():
    os.environ["FMPC_DATA_DIR"] = _data_dir()

from . import _core  # noqa: E402
from ._core import Allocator, InputError, Sensor  # noqa: E402

__all__ = [
    "InputError", "Scenario", "FmpcController", "LtvController", "RunResult", "load_scenario", "run", "compare", "sweep",
    "controllers", "scenarios", "make_controller", "Controller", "Plant", "Sensor", "Allocator",
    "Simulation", "closed_loop", "MEASUREMENT_FIELDS",
]

Scenario = _core.Scenario
Simulation = _core.Simulation
Controller = _core.Controller
Plant = _core.Plant

#: The order of a measurement vector (Plant.measure, Controller.step/force).
MEASUREMENT_FIELDS = ("x", "y", "psi", "vx", "vy", "yaw_rate")


def _override_text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return str(value)


def load_scenario(name_or_path, overrides=None):
    """Loads a shipped scenario (by name) or a scenario YAML file.

    overrides: {dotted key: value} (as `--set key=value`), or a list of
    "key=value" strings. Raises InputError naming the file, line and key.
    """
    if overrides is None:
        sets = []
    elif isinstance(overrides, dict):
        sets = [f"{k}={_override_text(v)}" for k, v in overrides.items()]
    else:
        sets = list(overrides)
    return _core.load_scenario(str(name_or_path), sets)


def scenarios():
    """The names of the shipped scenarios."""
    return _core.scenario_names()


def controllers():
    """{name: label} of every controller the factory builds (control::Controllers())."""
    return dict(_core.controller_names())


def _scenario(scenario):
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


class RunResult:
    """One run: `.metrics` (dict, summary.json's metrics of the run) and `.log`.

    `.log` is a dict {column: numpy array} in the CSV's column order (float64,
    int32 for counters and flags, str for status), one entry per logged row
    (sim.log_period). The arrays own their memory: the rows are transposed once
    in C++ and handed over without another copy. `.log_frame()` gives the same
    as a pandas DataFrame (a copy; needs pandas).
    """

    def __init__(self, run):
        self._run = run
        self.controller = run.controller
        self.label = run.label
        self.metrics = json.loads(run.metrics_json())
        self.log = run.columns()

    def log_frame(self):
        import pandas  # optional dependency
        return pandas.DataFrame(self.log)

    def __repr__(self):
        return f"<fmpc.RunResult {self.controller}: {len(self.log['t'])} rows, " \
               f"termination {self.metrics['termination']}>"


def run(scenario, controller):
    """Runs one controller (a name of controllers(), or "open_loop") on a scenario.

    scenario: a Scenario, or a name/path for load_scenario. Returns a RunResult
    whose metrics equal the CLI's summary.json bit for bit (but for the
    measured times: solve_time_us, step_time_us, wall_time_s).
    """
    return RunResult(Simulation(_scenario(scenario)).run(controller.replace("-", "_")))


def compare(scenario, controllers=None, out=None, log_format="csv", summary_only=False):
    """Runs several controllers on one scenario; returns {name: RunResult}.

    controllers: a list of names (default: every controller of the factory).
    out: a folder to write as `fmpc compare --out` does (logs, reference.csv,
    summary.json; no figures: call `fmpc plot DIR` for those).
    """
    sim = Simulation(_scenario(scenario))
    names = list(controllers) if controllers is not None else [n for n, _ in _core.controller_names()]
    runs = [sim.run(n.replace("-", "_")) for n in names]
    if out is not None:
        _core.write_results(str(out), sim, runs, log_format, summary_only)
    return {r.controller: RunResult(r) for r in runs}


def make_controller(name, scenario):
    """A controller of the factory by name, built on the scenario's reference.

    Returns (controller, simulation): controller.reset(m, t), controller.step(m, t)
    -> dict(force, status, fallback, ...), controller.force(m, t) -> [F_x, F_y, M_z].
    """
    sim = Simulation(_scenario(scenario))
    return Controller(sim, name), sim


class _NamedController(Controller):
    default_name = ""

    def __init__(self, scenario, name=None):
        sc = _scenario(scenario)
        self.simulation = Simulation(sc)  # holds the reference; also the loop's rates
        super().__init__(self.simulation, name or self.default_name)


class FmpcController(_NamedController):
    """The FMPC (`fmpc`, DESIGN.md §12) on a scenario's reference, options and
    vehicle. name: another FMPC variant of controllers() (e.g. a paper one)."""
    default_name = "fmpc"


class LtvController(_NamedController):
    """The LTV MPC (`ltv`, DESIGN.md §12) on a scenario's reference, options and
    vehicle. name: another LTV variant of controllers()."""
    default_name = "ltv"


def closed_loop(scenario, controller_name, steps=None):
    """The runner's loop written in Python with the step-by-step parts.

    Returns {"truth": (n, 6) array, "force": (n, 3) array} per allocation
    step: the same numbers as run(...).log with sim.log_period =
    sim.allocation_period (the test of docs/python.md checks it). An example to
    copy: swap Plant for your own plant model.
    """
    import numpy as np
    sc = _scenario(scenario)
    sim = Simulation(sc)
    controller, plant, sensor = Controller(sim, controller_name), Plant(sim), Sensor(sc)
    ta = sim.allocation_period
    controller.reset(sensor.noisy(plant.measure(), 0.0), 0.0)
    n = sim.steps + 1 if steps is None else steps
    truth, force = np.zeros((n, 6)), np.zeros((n, 3))
    for k in range(n):
        t = k * ta
        truth[k] = plant.measure()
        m = sensor.noisy(truth[k], t)
        if k % sim.mpc_every == 0:
            controller.step(sensor.for_step(m, t), t)
        force[k] = controller.force(m, t)
        plant.command(force[k])
        # per-stage flat feedforward as the runner does (held forces with noise)
        plant.advance(force[k], controller, continuous=not sim.noisy)
    return {"truth": truth, "force": force}


def sweep(study, out=None, workers=None, dask=None, timeout=None, figures=True, progress=True):
    """Runs (or resumes) a study file as `fmpc sweep` does (docs/sweeps.md).

    Returns the rows of out/results.csv as dicts (numbers parsed). The driver
    is the module fmpc.study (`python3 -m fmpc.study STUDY.yaml ...`).
    """
    from . import study as _study
    return _study.run_study(str(study), out=None if out is None else str(out), workers=workers,
                            dask=dask, timeout=timeout, figures=figures, progress=progress)
