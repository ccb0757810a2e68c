"""fmpc.study: the driver of `fmpc sweep`, parameter sweeps and Monte Carlo studies
(docs/sweeps.md). `fmpc.sweep(...)` calls run_study.

    python3 -m fmpc.study STUDY.yaml [--out DIR] [--workers N] [--dask ADDRESS]
                                     [--timeout S] [--no-figures]

(`fmpc sweep` runs this module.) A study file names a base scenario, the
controllers, fixed overrides (`set`), a full-factorial `grid` and `random`
draws (`uniform: [a, b]` or `normal: [mean, std]`), `runs` draws per grid
point and a `seed`. Every run x controller is one row of DIR/results.csv and
DIR/results.sqlite (table `results`): run, controller, the swept keys, status
(ok or failed), error, then every metric of summary.json (nested ones dotted).

Design choices:
- A row is written as soon as its run ends, so an interrupted sweep keeps
  what it finished; rerunning with the same --out skips every recorded row
  (ok or failed: delete a failed row from results.csv to retry it). The folder
  keeps a copy of the study (study.yaml); another study there is an error.
- Draws are a function of (seed, run) only (numpy's default_rng([seed, run])),
  so a run's overrides do not depend on the order runs execute in, the worker
  count or resuming.
- The local pool (run_pool, also the closed-loop campaign's) is one
  long-lived forked process per worker, each holding at most two tasks (the
  running one and the next, while more are pending than there are workers):
  a worker that dies (a crash, a kill) or passes --timeout fails exactly the
  task it was running, with the reason, and is replaced; the task queued
  behind it runs elsewhere.
- On Dask (--dask ADDRESS) every task is one dask task; a task whose worker
  dies is retried by Dask and, if it keeps killing workers, recorded failed
  (KilledWorker). --timeout is not enforced there.
"""

import argparse
import collections
import csv
import hashlib
import json
import math
import multiprocessing
import multiprocessing.connection
import os
import signal
import sqlite3
import sys
import time

STUDY_KEYS = ("scenario", "controllers", "set", "grid", "random", "runs", "seed")
FIXED_COLUMNS = ("run", "controller")
STATUS_COLUMNS = ("status", "error")
# Figures: these metrics' distributions per controller, and the tracking-versus-
# effort trade-off (SWEPT_FIGURE_METRICS) against each swept key.
FIGURE_METRICS = ("rms_lateral_error_m", "max_lateral_error_m", "rms_heading_error_rad",
                  "rms_speed_error_mps", "peak_vy_ratio", "rms_steer_rate_radps",
                  "closed_loop_cost", "solve_time_us.p99")
SWEPT_FIGURE_METRICS = ("rms_lateral_error_m", "max_lateral_error_m", "rms_steer_rate_radps")
# Test hook (docs/sweeps.md): "RUN:CONTROLLER" makes the worker holding that
# task kill itself with SIGKILL, as a crash would.
KILL_HOOK = "FMPC_SWEEP_TEST_KILL"


class StudyError(ValueError):
    """A bad study file; the message names the file and the key."""


# ---- the study -----------------------------------------------------------------

def _fail(path, key, expected, got):
    raise StudyError(f"{path}: {key}: expected {expected}, got {json.dumps(got, default=str)[:80]}")


def load_study(path):
    """Reads and checks a study file; returns a dict with every key filled."""
    import yaml
    try:
        with open(path, encoding="utf-8") as f:
            study = yaml.safe_load(f)
    except FileNotFoundError:
        raise StudyError(f"{path}: file not found") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f":{mark.line + 1}" if mark is not None else ""
        raise StudyError(f"{path}{where}: invalid YAML: {getattr(err, 'problem', err)}") from None
    if not isinstance(study, dict):
        _fail(path, "top level", "a mapping of " + ", ".join(STUDY_KEYS), study)
    for key in study:
        if key not in STUDY_KEYS:
            _fail(path, key, "one of " + ", ".join(STUDY_KEYS), key)
    if not isinstance(study.get("scenario"), str) or not study["scenario"]:
        _fail(path, "scenario", "a scenario name or file", study.get("scenario"))
    controllers = study.get("controllers")
    if controllers is None:
        import fmpc
        controllers = list(fmpc.controllers())
    if not isinstance(controllers, list) or not controllers or \
            not all(isinstance(c, str) for c in controllers):
        _fail(path, "controllers", "a list of controller names", controllers)
    fixed = study.get("set") or {}
    if not isinstance(fixed, dict):
        _fail(path, "set", "a mapping of dotted key to value", fixed)
    grid = study.get("grid") or {}
    if not isinstance(grid, dict):
        _fail(path, "grid", "a mapping of dotted key to a list of values", grid)
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            _fail(path, f"grid.{key}", "a non-empty list of values", values)
    random = study.get("random") or {}
    if not isinstance(random, dict):
        _fail(path, "random", "a mapping of dotted key to {uniform: [a, b]} or {normal: [mean, std]}",
              random)
    for key, law in random.items():
        ok = isinstance(law, dict) and len(law) == 1 and next(iter(law)) in ("uniform", "normal")
        params = next(iter(law.values())) if ok else None
        if not ok or not isinstance(params, list) or len(params) != 2 or \
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in params):
            _fail(path, f"random.{key}", "{uniform: [a, b]} or {normal: [mean, std]}", law)
        if next(iter(law)) == "normal" and params[1] < 0:
            _fail(path, f"random.{key}.normal", "a standard deviation >= 0", params[1])
        if key in grid:
            _fail(path, f"random.{key}", "a key not also in grid", key)
    runs = study.get("runs", 1)
    if not isinstance(runs, int) or isinstance(runs, bool) or runs < 1:
        _fail(path, "runs", "a whole number >= 1", runs)
    seed = study.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        _fail(path, "seed", "a whole number >= 0", seed)
    base = os.path.dirname(os.path.abspath(path))
    scenario = study["scenario"]
    if scenario.endswith((".yaml", ".yml")) and not os.path.isabs(scenario) and \
            os.path.exists(os.path.join(base, scenario)):
        scenario = os.path.join(base, scenario)  # relative to the study file
    return {"scenario": scenario, "controllers": controllers, "set": fixed, "grid": grid,
            "random": random, "runs": runs, "seed": seed}


def swept_keys(study):
    return list(study["grid"]) + list(study["random"])


def run_count(study):
    return math.prod(len(v) for v in study["grid"].values()) * study["runs"]


def run_overrides(study, run):
    """The swept values of run `run` (grid point run // runs, draw run % runs)."""
    values = {}
    point = run // study["runs"]
    for key, options in reversed(list(study["grid"].items())):  # the last key varies fastest
        point, i = divmod(point, len(options))
        values[key] = options[i]
    values = {k: values[k] for k in study["grid"]}
    if not study["random"]:
        return values
    import numpy as np  # only for random draws: numpy is most of the driver's start-up
    rng = np.random.default_rng([study["seed"], run])
    for key, law in study["random"].items():
        (kind, (a, b)), = law.items()
        values[key] = float(rng.uniform(a, b) if kind == "uniform" else rng.normal(a, b))
    return values


def metric_columns():
    from . import _core
    return list(_flatten(json.loads(_core.default_metrics_json())))


def _flatten(metrics, prefix=""):
    out = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.update(_flatten(value, prefix + key + "."))
        else:
            out[prefix + key] = value
    return out


# ---- one task ------------------------------------------------------------------

def execute(study, run, controller):
    """Runs one run x controller; returns its row (never raises)."""
    swept = run_overrides(study, run)
    row = {"run": run, "controller": controller, **swept, "status": "ok", "error": ""}
    if os.environ.get(KILL_HOOK) == f"{run}:{controller}":
        os.kill(os.getpid(), signal.SIGKILL)
    try:
        import fmpc
        from . import _core
        scenario = fmpc.load_scenario(study["scenario"], {**study["set"], **swept})
        result = _core.Simulation(scenario).run(controller.replace("-", "_"))
        row.update(_flatten(json.loads(result.metrics_json())))
        if not row.get("completed", True):
            row["status"], row["error"] = "failed", f"run ended: {row.get('termination')}"
    except Exception as err:  # noqa: BLE001 - a failed run is a row, never the sweep's end
        row["status"], row["error"] = "failed", f"{type(err).__name__}: {err}"
    return row


def _execute_task(args):
    study, run, controller = args
    return execute(study, run, controller)


# ---- the local pool ------------------------------------------------------------

# Tasks a worker holds at once while more are pending than there are workers:
# the next task waits in the worker's pipe, so a worker never idles for the
# parent's round trip (receiving a row, writing it, sending the next task).
PIPELINE_DEPTH = 2


def _worker(conn, execute):
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides
    while True:
        task = conn.recv()
        if task is None:
            return
        conn.send(execute(task))


class _Slot:
    """One forked worker and the tasks sent to it, oldest (the running one) first."""

    def __init__(self, ctx, execute):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker, args=(child, execute), daemon=True)
        self.process.start()
        child.close()
        self.tasks = collections.deque()
        self.started = 0.0  # when the oldest task started (the previous one's row came)

    def send(self, task, now):
        if not self.tasks:
            self.started = now
        self.tasks.append(task)
        try:
            self.conn.send(task)
        except (BrokenPipeError, OSError):
            # The worker died since the last wait (a crash while its first task
            # ran): its sentinel reports the death next, and replace() fails the
            # running task and requeues this one. Raising here ended the whole
            # campaign instead (seen under the full ctest -j2 load).
            pass

    def signal_stop(self, kill=False):
        try:
            if kill:
                self.process.kill()
            else:
                self.conn.send(None)
        except (OSError, BrokenPipeError):
            pass

    def join(self):
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()

    def stop(self, kill=False):
        self.signal_stop(kill)
        self.join()


def _death(process):
    process.join(1)
    code = process.exitcode
    if code is not None and code < 0:
        return f"worker died (signal {-code})"
    return f"worker died (exit status {code})"


def run_pool(tasks, execute, failed_row, workers, timeout, on_row):
    """Runs execute(task) -> row for every task on `workers` forked processes
    and calls on_row(row) in the parent as each ends. A worker that dies or
    holds a task past `timeout` seconds is killed: that task's row is
    failed_row(task, reason), the tasks queued behind it go back to the front,
    and a new worker takes its place. `execute` must never raise."""
    ctx = multiprocessing.get_context("fork")
    pending = collections.deque(tasks)
    slots = [_Slot(ctx, execute) for _ in range(max(1, min(workers, len(pending))))]

    def replace(i, reason):
        s = slots[i]
        on_row(failed_row(s.tasks.popleft(), reason))
        pending.extendleft(reversed(s.tasks))
        s.stop(kill=True)
        slots[i] = _Slot(ctx, execute)

    try:
        while pending or any(s.tasks for s in slots):
            now = time.monotonic()
            for s in slots:  # one task each first, then the pipeline's second
                if not s.tasks and pending:
                    s.send(pending.popleft(), now)
            for s in slots:
                if len(s.tasks) < PIPELINE_DEPTH and len(pending) > len(slots):
                    s.send(pending.popleft(), now)
            busy = [s for s in slots if s.tasks]
            ready = multiprocessing.connection.wait(
                [s.conn for s in busy] + [s.process.sentinel for s in busy],
                timeout=min(0.5, timeout / 4) if timeout else 0.5)
            now = time.monotonic()
            for i, s in enumerate(slots):
                if not s.tasks:
                    continue
                if s.conn in ready:
                    try:
                        row = s.conn.recv()
                    except (EOFError, OSError):
                        replace(i, _death(s.process))
                        continue
                    s.tasks.popleft()
                    s.started = now
                    on_row(row)
                elif s.process.sentinel in ready:
                    replace(i, _death(s.process))
                elif timeout and now - s.started > timeout:
                    replace(i, f"timed out after {timeout:g} s")
    finally:
        for s in slots:  # all told first: they exit side by side
            s.signal_stop(kill=bool(s.tasks))
        for s in slots:
            s.join()


def run_local(study, tasks, workers, timeout, on_row):
    """Runs a study's (run, controller) tasks on the local pool."""
    run_pool(tasks, lambda task: execute(study, *task),
             lambda task, reason: _failed_row(study, task, reason), workers, timeout, on_row)


def _failed_row(study, task, reason):
    run, controller = task
    return {"run": run, "controller": controller, **run_overrides(study, run), "status": "failed",
            "error": reason}


def run_dask(study, tasks, address, on_row):
    """Runs tasks on the Dask distributed cluster at `address`."""
    from distributed import Client, as_completed
    with Client(address, timeout=30) as client:
        futures = {client.submit(_execute_task, (study, run, c), pure=False): (run, c)
                   for run, c in tasks}
        for future in as_completed(futures):
            try:
                row = future.result()
            except Exception as err:  # noqa: BLE001 - e.g. KilledWorker
                row = _failed_row(study, futures[future], f"{type(err).__name__}: {err}")
            on_row(row)


# ---- outputs -------------------------------------------------------------------

def _text(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return "" if value is None else str(value)


class Results:
    """DIR/results.csv, appended one row at a time (flushed), and its header."""

    def __init__(self, out, study):
        self.path = os.path.join(out, "results.csv")
        self.columns = list(FIXED_COLUMNS) + swept_keys(study) + list(STATUS_COLUMNS) + \
            metric_columns()
        self.done = set()
        if os.path.exists(self.path):
            with open(self.path, newline="", encoding="utf-8") as f:
                reader = csv.DictReader(f)
                if reader.fieldnames != self.columns:
                    raise StudyError(f"{self.path}: columns differ from this study's "
                                     "(another study or fmpc version): use another --out")
                self.done = {(int(r["run"]), r["controller"]) for r in reader}
            self.file = open(self.path, "a", newline="", encoding="utf-8")
        else:
            self.file = open(self.path, "w", newline="", encoding="utf-8")
            self.file.write(",".join(self.columns) + "\n")
        self.writer = csv.writer(self.file, lineterminator="\n")
        self.added = 0
        self.failed = 0

    def add(self, row):
        self.writer.writerow([_text(row.get(c)) for c in self.columns])
        self.file.flush()
        self.done.add((row["run"], row["controller"]))
        self.added += 1
        self.failed += row["status"] != "ok"

    def close(self):
        self.file.close()


def read_results(path):
    """results.csv as a list of dicts with numbers parsed (docs/sweeps.md)."""
    def parse(v):
        if v in ("true", "false"):
            return v == "true"
        try:
            return int(v)
        except ValueError:
            pass
        try:
            return float(v)
        except ValueError:
            return v
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: (parse(v) if v != "" else None) for k, v in r.items()} for r in csv.DictReader(f)]


def write_sqlite(out, columns, rows):
    """DIR/results.sqlite: table `results`, the columns of results.csv (rebuilt)."""
    path = os.path.join(out, "results.sqlite")
    temp = path + f".tmp-{os.getpid()}"
    if os.path.exists(temp):
        os.remove(temp)
    db = sqlite3.connect(temp)
    # A scratch file renamed when complete, rebuilt from results.csv by every
    # sweep: no journal and no fsync (the commit's fsync was most of its time).
    db.execute("PRAGMA journal_mode = OFF")
    db.execute("PRAGMA synchronous = OFF")
    quoted = ", ".join('"' + c.replace('"', '""') + '"' for c in columns)
    db.execute(f"CREATE TABLE results ({quoted}, PRIMARY KEY (run, controller))")
    db.executemany(f"INSERT OR REPLACE INTO results VALUES ({', '.join('?' * len(columns))})",
                   [[r.get(c) for c in columns] for r in rows])
    db.commit()
    db.close()
    os.replace(temp, path)


def write_figures(out, study, rows):
    """DIR/figures/: distribution_<metric>.png per controller, <key>.png per swept key."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    folder = os.path.join(out, "figures")
    os.makedirs(folder, exist_ok=True)
    ok = [r for r in rows if r["status"] == "ok"]
    metrics = [m for m in FIGURE_METRICS if any(isinstance(r.get(m), (int, float)) for r in ok)]
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    written = []
    for metric in metrics:
        fig, ax = plt.subplots(figsize=(6, 4))
        data = [[r[metric] for r in ok if r["controller"] == c and r.get(metric) is not None]
                for c in controllers]
        ax.boxplot([d if d else [np.nan] for d in data], labels=controllers, showmeans=True)
        ax.set_ylabel(metric)
        ax.set_title(f"{metric} per controller ({len(ok)} ok rows)")
        written.append(_save(fig, folder, f"distribution_{metric}.png"))
    shown = [m for m in SWEPT_FIGURE_METRICS if m in metrics] or metrics[:1]
    for key in swept_keys(study):
        fig, axes = plt.subplots(1, len(shown), figsize=(4.5 * len(shown), 3.8), squeeze=False)
        for ax, metric in zip(axes[0], shown):
            for c in controllers:
                pts = [(r[key], r[metric]) for r in ok if r["controller"] == c
                       and isinstance(r.get(key), (int, float)) and r.get(metric) is not None]
                if pts:
                    xs, ys = zip(*sorted(pts))
                    ax.plot(xs, ys, "o" if study["random"] else "o-", label=c, alpha=0.7, ms=4)
                    if min(xs) > 0 and max(xs) / min(xs) > 30:
                        ax.set_xscale("log")  # a tuning weight over decades
            ax.set_xlabel(key)
            ax.set_ylabel(metric)
            ax.grid(alpha=0.3)
        axes[0][0].legend()
        written.append(_save(fig, folder, f"{key}.png"))
    return written


def _save(fig, folder, name):
    import matplotlib.pyplot as plt
    path = os.path.join(folder, name)
    fig.tight_layout()
    fig.savefig(path + ".tmp.png", dpi=110)
    plt.close(fig)
    os.replace(path + ".tmp.png", path)
    return path


class Progress:
    """Rows done of the total on stderr: one updating line on a terminal, else a
    line every 10 s (and at the end)."""

    def __init__(self, total, skipped, enabled):
        self.total, self.skipped, self.enabled = total, skipped, enabled
        self.tty = sys.stderr.isatty()
        self.start = self.last = time.monotonic()

    def update(self, results, final=False):
        if not self.enabled:
            return
        now = time.monotonic()
        if not final and not self.tty and now - self.last < 10:
            return
        self.last = now
        done = results.added + self.skipped
        if final and results.added == 0:
            sys.stderr.write(f"sweep: all {done} rows already in the results (nothing to run)\n")
            return
        rate = results.added / max(now - self.start, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else float("nan")
        line = (f"sweep: {done}/{self.total} rows ({results.failed} failed, {self.skipped} "
                f"resumed), {rate:.2f} rows/s, eta {eta:.0f} s")
        sys.stderr.write(("\r" + line + ("\n" if final else "")) if self.tty else line + "\n")
        sys.stderr.flush()


def _study_digest(study):
    return hashlib.sha256(json.dumps(study, sort_keys=True, default=str).encode()).hexdigest()


def run_study(study_path, out=None, workers=None, dask=None, timeout=None, figures=True,
              progress=True):
    """Runs (or resumes) a study; returns the rows of results.csv (dicts)."""
    study = load_study(study_path)
    if out is None:
        out = os.path.join("out", os.path.splitext(os.path.basename(study_path))[0])
    os.makedirs(out, exist_ok=True)
    stamp = os.path.join(out, "study.json")
    digest = _study_digest(study)
    if os.path.exists(stamp):
        with open(stamp, encoding="utf-8") as f:
            if json.load(f).get("digest") != digest:
                raise StudyError(f"{out}: holds the results of another study "
                                 f"({stamp} differs from {study_path}): use another --out")
    else:
        with open(stamp, "w", encoding="utf-8") as f:
            json.dump({"digest": digest, "study": study}, f, indent=1, default=str)
    results = Results(out, study)
    tasks = [(run, c) for run in range(run_count(study)) for c in study["controllers"]
             if (run, c) not in results.done]
    total = run_count(study) * len(study["controllers"])
    bar = Progress(total, total - len(tasks), progress)

    def on_row(row):
        results.add(row)
        bar.update(results)

    if study["random"]:
        import numpy  # noqa: F401 - once, before the workers fork, not in each
    try:
        if dask:
            run_dask(study, tasks, dask, on_row)
        else:
            run_local(study, tasks, workers or os.cpu_count() or 1, timeout, on_row)
    finally:
        results.close()
        bar.update(results, final=True)
    rows = read_results(results.path)
    rows.sort(key=lambda r: (r["run"], study["controllers"].index(r["controller"])
                             if r["controller"] in study["controllers"] else 0))
    write_sqlite(out, results.columns, rows)
    if figures and rows:
        write_figures(out, study, rows)
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(prog="fmpc sweep", description=__doc__.split("\n\n")[0])
    parser.add_argument("study", help="study YAML file (docs/sweeps.md)")
    parser.add_argument("--out", help="results folder (default out/<study name>)")
    parser.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    parser.add_argument("--dask", metavar="ADDRESS", help="run on this Dask scheduler instead")
    parser.add_argument("--timeout", type=float, help="seconds a run may take (local pool)")
    parser.add_argument("--no-figures", action="store_true", help="results.csv and .sqlite only")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers: expected a whole number >= 1, got {args.workers}")
    try:
        rows = run_study(args.study, out=args.out, workers=args.workers, dask=args.dask,
                         timeout=args.timeout, figures=not args.no_figures,
                         progress=not args.quiet)
    except (StudyError, ValueError) as err:
        print(f"fmpc: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fmpc: sweep interrupted: finished rows kept; rerun to resume", file=sys.stderr)
        return 130
    failed = sum(r["status"] != "ok" for r in rows)
    if not args.quiet:
        out = args.out or os.path.join("out", os.path.splitext(os.path.basename(args.study))[0])
        print(f"results: {os.path.join(out, 'results.csv')} ({len(rows)} rows, {failed} failed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
