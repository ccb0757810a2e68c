#!/usr/bin/python3
"""Randomized closed-loop campaign (docs/reliability.md).

    scripts/campaign.py [--runs N] [--seed S] [--first I] [--out DIR] [--jobs J]
                        [--timeout SECONDS] [--max-duration SECONDS]
                        [--fmpc BIN] [--package DIR]

Draws N random valid scenarios with a fixed seed (run i uses
random.Random(f"{S}:{i}"), so any run can be repeated alone): a shipped
scenario, a controller (every real-time one of the factory, and open-loop;
not the IPOPT reference nmpc), the plant, road mu,
initial offsets up to within the corridor, heading error and speed, the
reference speed, measurement noise and delay, the MPC's horizons and sample
time and QP solver, and a short sim.duration.

The draws run on the sweep tool's local pool (fmpc.study.run_pool: forked
workers, one task per run, a worker that dies or passes --timeout fails its
run and is replaced). By default each worker runs its draws in process
through the Python package (fmpc.load_scenario + Simulation.run, summary
only); with --fmpc BIN each draw is a separate process,
`BIN run SCENARIO --controller C --set ... --no-figures --quiet` (e.g. the
ASan+UBSan binary). Each run is checked:

  - it ends within --timeout (else: hang) and its worker survives (else:
    crash, with the signal);
  - bad input (InputError in process; exit 2 with one clean line "fmpc: ..."
    from BIN) is counted, not a failure; any other exception or exit status
    is a failure, and from BIN nothing on stderr from a sanitizer, the C++
    runtime or an assertion;
  - the metrics (summary.json from BIN) are valid JSON (no NaN or Infinity)
    and every number is finite; `completed` is a bool and `termination` one
    of the named causes, with completed true exactly for finished and
    duration_before_laps;
  - no logged value is non-finite (in process: every float column of the
    log; from BIN: every CSV).

Writes DIR/runs.csv (one row per run: what was drawn, how it ended, its
unsolved QPs and fallbacks, seconds) and DIR/table.md (counts of exit
statuses and terminations by controller, and of unsolved QPs by QP solver:
reported, not failures; the controller falls back),
prints the table and exits 1 if any run failed (the failing runs are listed
with the `fmpc run` command line that repeats them).
"""

import argparse
import collections
import csv
import json
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TERMINATIONS = {"finished": True, "duration_before_laps": True, "diverged": False,
                "left_corridor": False, "non_finite": False, "interrupted": False,
                "nothing_simulated": False}
# Half-width of the corridor of each shipped scenario (track: about 5 m) and
# the speed keys of its speed type.
SCENARIOS = {
    "paper": (3.5, "ramp_time"),
    "paper_clothoid": (3.5, "ramp_time"),
    "double_lane_change": (2.0, "constant"),
    "low_mu_curve": (3.5, "constant"),
    "racetrack": (4.0, "curvature"),
    "step_steer": (None, "constant"),
}
# The controller is drawn in two steps: a family (the first campaign's four-way
# pick, kept so that every other draw of a seed stays what it was), then the
# variant within it from a stream of its own. Every real-time controller of the
# factory is drawn (main() checks the names against fmpc.controllers()): the
# real-time iteration nmpc_rti is the LTV MPC's code, so it is in that family.
FAMILIES = {"fmpc": ["fmpc", "fmpc_paper"], "fmpc_held": ["fmpc_paper_held"],
            "ltv": ["ltv", "ltv_paper", "nmpc_rti"], "open-loop": ["open-loop"]}
CONTROLLERS = [c for variants in FAMILIES.values() for c in variants]
# Not drawn, by choice: the IPOPT reference (tens of ms per sample, it
# allocates; tests/nmpc and scripts/nmpc_results.sh run it).
NOT_DRAWN = {"nmpc"}
BAD_STDERR = re.compile(r"Sanitizer|runtime error:|terminate called|Assertion|"
                        r"Segmentation|core dumped|what\(\)")
NON_FINITE = re.compile(r"(?i)\b-?(nan|inf|infinity)\b")


def draw(seed, index, max_duration):
    """The scenario, controller and --set assignments of run `index`."""
    rng = random.Random(f"{seed}:{index}")
    scenario = rng.choice(sorted(SCENARIOS))
    half_width, speed_type = SCENARIOS[scenario]
    family = rng.choice(list(FAMILIES))
    controller = random.Random(f"{seed}:{index}:variant").choice(FAMILIES[family])
    plant = "twin_track" if controller == "open-loop" else rng.choice(
        ["twin_track", "twin_track", "kinodynamic"])
    sets = {
        "sim.duration": round(rng.uniform(0.1, max_duration), 3),
        "sim.plant": plant,
        "road.mu": round(rng.uniform(0.3, 1.2), 3),
        "initial.heading_error": round(rng.uniform(-0.1, 0.1), 4),
        "initial.vy": round(rng.uniform(-0.3, 0.3), 3),
        "initial.yaw_rate": round(rng.uniform(-0.1, 0.1), 3),
        "sim.computation_delay": rng.choice(["true", "false"]),
        "sim.noise.seed": rng.randrange(0, 2**31 - 1),
    }
    offset = 0.9 * half_width if half_width else 2.0
    sets["initial.e"] = round(rng.uniform(-offset, offset), 3)
    if rng.random() < 0.5:
        sets["sim.noise.position"] = round(rng.uniform(0.0, 0.05), 4)
        sets["sim.noise.heading"] = round(rng.uniform(0.0, 0.01), 5)
        sets["sim.noise.velocity"] = round(rng.uniform(0.0, 0.1), 4)
        sets["sim.noise.yaw_rate"] = round(rng.uniform(0.0, 0.01), 5)
    if speed_type == "constant":
        sets["speed.v0"] = round(rng.uniform(3.0, 30.0), 2)
    elif speed_type == "ramp_time":
        sets["speed.v0"] = round(rng.uniform(5.0, 15.0), 2)
        sets["speed.v1"] = round(sets["speed.v0"] + rng.uniform(0.5, 10.0), 2)
    else:
        sets["speed.v_max"] = round(rng.uniform(10.0, 40.0), 2)
        sets["speed.ay_max"] = round(rng.uniform(2.0, 8.0), 2)
    if rng.random() < 0.5:
        sets["initial.vx"] = round(rng.uniform(2.0, 30.0), 2)
    if controller != "open-loop":
        prediction = rng.randint(3, 30)
        sets["controller.horizon.prediction_steps"] = prediction
        sets["controller.horizon.control_steps"] = rng.randint(1, min(prediction, 5))
        sets["controller.horizon.sample_time"] = rng.choice([0.01, 0.02, 0.025, 0.05, 0.1])
        sets["controller.qp.solver"] = rng.choice(
            ["active_set", "active_set", "interior_point", "dual_active_set"])
    return scenario, controller, sets


def finite_numbers(value):
    """True when every number in a parsed JSON value is finite."""
    if isinstance(value, dict):
        return all(finite_numbers(v) for v in value.values())
    if isinstance(value, list):
        return all(finite_numbers(v) for v in value)
    if isinstance(value, float):
        return math.isfinite(value)
    return True


def reject_constant(name):
    raise ValueError(f"non-standard JSON constant {name}")


def check_metrics(metrics):
    """(problem or "", completed, termination) of one run's parsed metrics."""
    if not finite_numbers(metrics):
        return "metrics: a non-finite number", None, None
    completed, termination = metrics.get("completed"), metrics.get("termination")
    if not isinstance(completed, bool) or termination not in TERMINATIONS:
        return f"metrics: completed {completed!r}, termination {termination!r}", None, None
    if completed != TERMINATIONS[termination]:
        return f"metrics: completed {completed} with termination {termination}", None, None
    return "", completed, termination


def controller_counts(metrics):
    """The row's QP failures and fallbacks of one run's parsed metrics."""
    return {key: metrics.get(key, "") for key in ("qp_failures", "fallbacks")}


def check_results(folder, row):
    """(problem or "", completed, termination) of a results folder of `fmpc run`;
    the metrics' QP failures and fallbacks into row."""
    try:
        with open(os.path.join(folder, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f, parse_constant=reject_constant)
    except (OSError, ValueError) as e:
        return f"summary.json: {e}", None, None
    runs = summary.get("runs", [])
    if len(runs) != 1:
        return f"summary.json: {len(runs)} runs, expected 1", None, None
    metrics = runs[0].get("metrics", {})
    row.update(controller_counts(metrics))
    problem, completed, termination = check_metrics(metrics)
    if problem:
        return "summary.json: " + problem, completed, termination
    for name in sorted(os.listdir(folder)):
        if name.endswith(".csv"):
            with open(os.path.join(folder, name), encoding="utf-8") as f:
                next(f, None)  # the header names columns
                for number, line in enumerate(f, start=2):
                    if NON_FINITE.search(line):
                        return f"{name}:{number}: a non-finite number", completed, termination
    return "", completed, termination


def command_line(fmpc_bin, scenario, controller, sets, folder):
    command = [fmpc_bin, "run", scenario, "--controller", controller, "--out", folder,
               "--no-figures", "--quiet"]
    for key, value in sets.items():
        command += ["--set", f"{key}={value}"]
    return command


def new_row(args, index):
    """The row of run `index` before it runs (what was drawn, how to repeat it)."""
    scenario, controller, sets = draw(args.seed, index, args.max_duration)
    folder = os.path.join(args.out, "runs", f"{index:05d}")
    command = command_line(args.fmpc or args.repeat_with, scenario, controller, sets, folder)
    row = {"run": index, "scenario": scenario, "controller": controller,
           "plant": sets["sim.plant"], "duration": sets["sim.duration"],
           "mu": sets["road.mu"], "e0": sets["initial.e"],
           "solver": sets.get("controller.qp.solver", ""), "status": "", "termination": "",
           "completed": "", "qp_failures": "", "fallbacks": "", "seconds": 0.0, "problem": "",
           "command": " ".join(command)}
    return row, (scenario, controller, sets, folder, command)


def run_in_process(args, index):
    """Run `index` through the Python package in this (worker) process."""
    import fmpc
    import numpy as np
    row, (scenario, controller, sets, _, _) = new_row(args, index)
    start = time.monotonic()
    try:
        loaded = fmpc.load_scenario(scenario, [f"{k}={v}" for k, v in sets.items()])
        run = fmpc.Simulation(loaded).run(controller.replace("-", "_"))
        metrics = json.loads(run.metrics_json(), parse_constant=reject_constant)
        log = run.columns()
    except fmpc.InputError as err:
        row.update(status=2, termination="bad_input: " + str(err)[:84])
        return row
    except Exception as err:  # noqa: BLE001 - any other escape is the finding
        row.update(status="exception", problem=f"{type(err).__name__}: {str(err)[:200]}")
        return row
    row["seconds"] = round(time.monotonic() - start, 3)
    row["status"] = 0
    row.update(controller_counts(metrics))
    problem, completed, termination = check_metrics(metrics)
    if not problem:
        bad = [k for k, v in log.items() if v.dtype.kind == "f" and not np.isfinite(v).all()]
        problem = f"log column {bad[0]}: a non-finite number" if bad else ""
    row.update(problem=problem, termination=termination or "", completed=completed
               if completed is not None else "")
    return row


def run_process(args, index):
    """Run `index` as its own `fmpc run` process (--fmpc BIN)."""
    row, (_, _, _, folder, command) = new_row(args, index)
    start = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True, errors="replace",
                              timeout=args.timeout)
    except subprocess.TimeoutExpired:
        row.update(status="timeout", problem=f"hang: no end within {args.timeout:g} s")
        return row
    row["seconds"] = round(time.monotonic() - start, 3)
    row["status"] = done.returncode
    stderr = done.stderr.strip()
    if BAD_STDERR.search(stderr):
        row["problem"] = "stderr: " + stderr.splitlines()[0][:200]
    elif done.returncode == 2:
        lines = stderr.splitlines()
        if len(lines) != 1 or not lines[0].startswith("fmpc: "):
            row["problem"] = f"exit 2 without one clean line: {stderr[:200]!r}"
        else:
            row["termination"] = "bad_input: " + lines[0][6:90]
    elif done.returncode != 0:
        row["problem"] = f"exit {done.returncode}: {stderr[:200]!r}"
    else:
        problem, completed, termination = check_results(folder, row)
        row.update(problem=problem, termination=termination or "",
                   completed=completed if completed is not None else "")
    if not row["problem"] and not args.keep:
        shutil.rmtree(folder, ignore_errors=True)  # our own folder, made by this run
    return row


# Test hook (python/tests/test_campaign.py): "INDEX:crash,INDEX:hang" makes the
# worker that takes run INDEX kill itself with SIGSEGV, or sleep past any limit.
FAULT_HOOK = "FMPC_CAMPAIGN_TEST_FAULT"


def execute(args, index):
    """The pool's task: one run, its row; never raises."""
    fault = dict(f.split(":", 1) for f in os.environ.get(FAULT_HOOK, "").split(",") if f)
    if fault.get(str(index)) == "crash":
        os.kill(os.getpid(), signal.SIGSEGV)
    elif fault.get(str(index)) == "hang":
        time.sleep(3600)
    try:
        return (run_process if args.fmpc else run_in_process)(args, index)
    except Exception as err:  # noqa: BLE001 - e.g. the results folder vanished
        row, _ = new_row(args, index)
        row.update(status="exception", problem=f"campaign: {type(err).__name__}: {err}")
        return row


def failed_row(args, index, reason):
    """The row of a run whose worker died or passed the time limit."""
    row, _ = new_row(args, index)
    if reason.startswith("timed out"):
        row.update(status="timeout", problem=f"hang: no end within {args.timeout:g} s")
    else:
        row.update(status="crash", problem=reason)
    return row


def write_table(args, rows, seconds):
    by_controller = collections.defaultdict(collections.Counter)
    for row in rows:
        end = row["termination"] or f"exit {row['status']}"
        if end.startswith("bad_input"):
            end = "exit 2 (bad input)"
        by_controller[row["controller"]][end] += 1
    ends = sorted({e for c in by_controller.values() for e in c})
    controllers = sorted(by_controller)
    failures = [r for r in rows if r["problem"]]
    lines = [f"Campaign: {len(rows)} of {args.runs} runs, seed {args.seed}, sim.duration up to "
             f"{args.max_duration} s, {seconds:.0f} s wall with {args.jobs} jobs; "
             f"{len(failures)} failed.", "",
             "| termination | " + " | ".join(controllers) + " | all |",
             "|---|" + "---|" * (len(controllers) + 1)]
    for end in ends:
        counts = [by_controller[c][end] for c in controllers]
        lines.append(f"| {end} | " + " | ".join(map(str, counts)) + f" | {sum(counts)} |")
    totals = [sum(by_controller[c].values()) for c in controllers]
    lines.append("| **all** | " + " | ".join(map(str, totals)) + f" | {sum(totals)} |")
    # Unsolved QPs are no failure of a run (the controller falls back, the run
    # goes on) but are what a solver or controller defect shows first.
    by_solver = collections.defaultdict(lambda: [0, 0, 0])  # MPC runs, with a failed QP, QPs
    for row in rows:
        if row["solver"] and isinstance(row["qp_failures"], int):
            counts = by_solver[row["solver"]]
            counts[0] += 1
            counts[1] += row["qp_failures"] > 0
            counts[2] += row["qp_failures"]
    if by_solver:
        lines += ["", "| QP solver | MPC runs | runs with an unsolved QP | unsolved QPs |",
                  "|---|---|---|---|"]
        lines += [f"| {k} | {v[0]} | {v[1]} | {v[2]} |" for k, v in sorted(by_solver.items())]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(args.out, "table.md"), "w", encoding="utf-8") as f:
        f.write(text)
    with open(os.path.join(args.out, "runs.csv"), "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(text)
    for row in failures:
        print(f"FAILED run {row['run']}: {row['problem']}\n  {row['command']}")
    return failures


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--first", type=int, default=0, help="index of the first run")
    parser.add_argument("--fmpc", metavar="BIN",
                        help="run each draw as its own process of this fmpc binary")
    parser.add_argument("--package", default=os.path.join(ROOT, "build", "python"),
                        help="folder holding the fmpc Python package (the pool, in-process runs)")
    parser.add_argument("--out", default=os.path.join(ROOT, "out", "campaign"))
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--timeout", type=float, default=120.0, help="per run [s]")
    parser.add_argument("--max-duration", type=float, default=2.0,
                        help="largest sim.duration drawn [s]")
    parser.add_argument("--keep", action="store_true", help="keep every run's folder (--fmpc)")
    args = parser.parse_args()
    if args.fmpc and not os.access(args.fmpc, os.X_OK):
        sys.exit(f"campaign: no fmpc at {args.fmpc} (build it first)")
    os.environ.setdefault("FMPC_DATA_DIR", ROOT)  # also for a copied binary
    sys.path.insert(0, os.path.abspath(args.package))
    try:
        import fmpc  # noqa: F401 - imported before the workers fork
        from fmpc import study
    except ImportError as err:
        sys.exit(f"campaign: no fmpc Python package in {args.package} (build it first): {err}")
    unknown = sorted(set(CONTROLLERS) - set(fmpc.controllers()) - {"open-loop"})
    if unknown:
        sys.exit(f"campaign: controllers {', '.join(unknown)} are not in fmpc.controllers() "
                 f"({', '.join(fmpc.controllers())}): update FAMILIES")
    undrawn = sorted(set(fmpc.controllers()) - set(CONTROLLERS) - NOT_DRAWN)
    if undrawn:
        print(f"campaign: not drawn (add them to FAMILIES): {', '.join(undrawn)}", file=sys.stderr)
    repeat = os.path.join(os.path.dirname(os.path.abspath(args.package)), "bin", "fmpc")
    args.repeat_with = repeat if os.path.exists(repeat) else "fmpc"
    args.out = os.path.abspath(args.out)  # the repeat command lines work from anywhere
    os.makedirs(os.path.join(args.out, "runs"), exist_ok=True)
    start = time.monotonic()
    rows = []
    # Rows are appended to runs.partial.jsonl as they come (a campaign stopped
    # by Ctrl-C or SIGTERM still writes its table of the runs done).
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    with open(os.path.join(args.out, "runs.partial.jsonl"), "w", encoding="utf-8") as partial:
        def on_row(row):
            rows.append(row)
            partial.write(json.dumps(row) + "\n")
            partial.flush()
            if len(rows) % 100 == 0:
                print(f"campaign: {len(rows)} of {args.runs} runs, "
                      f"{time.monotonic() - start:.0f} s", file=sys.stderr, flush=True)
        # A process per draw (--fmpc) enforces --timeout itself; the pool's limit,
        # later, only catches a worker stuck around it.
        limit = args.timeout + 30 if args.fmpc else args.timeout
        try:
            study.run_pool(range(args.first, args.first + args.runs),
                           lambda index: execute(args, index),
                           lambda index, reason: failed_row(args, index, reason),
                           args.jobs, limit, on_row)
        except KeyboardInterrupt:
            print(f"campaign: stopped after {len(rows)} runs", file=sys.stderr)
    rows.sort(key=lambda r: r["run"])
    failures = write_table(args, rows, time.monotonic() - start)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
