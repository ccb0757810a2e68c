#!/usr/bin/python3
"""Randomized closed-loop campaign (docs/reliability.md).

    scripts/campaign.py [--runs N] [--seed S] [--fmpc BIN] [--out DIR] [--jobs J]
                        [--timeout SECONDS] [--max-duration SECONDS]

Draws N random valid scenarios with a fixed seed (run i uses
random.Random(f"{S}:{i}"), so any run can be repeated alone): a shipped
scenario, a controller (fmpc, fmpc_held, ltv, open-loop), the plant, road mu,
initial offsets up to within the corridor, heading error and speed, the
reference speed, measurement noise and delay, the MPC's horizons and sample
time and QP solver, and a short sim.duration. Each is run as
`fmpc run SCENARIO --controller C --set ... --no-figures --quiet` and checked:

  - it ends within --timeout (else: hang) with exit status 0, or 2 with one
    clean line "fmpc: ..." on stderr (bad input; counted, not a failure);
  - nothing on stderr from a sanitizer, the C++ runtime or an assertion;
  - summary.json is valid JSON (no NaN or Infinity) and every number in it is
    finite; `completed` is a bool and `termination` one of the named causes,
    with completed true exactly for finished and duration_before_laps;
  - no CSV holds a non-finite number (nan, inf).

Writes DIR/runs.csv (one row per run: what was drawn, how it ended, seconds)
and DIR/table.md (counts of exit statuses and terminations by controller),
prints the table and exits 1 if any run failed (the failing runs are listed
with their command line to repeat them).
"""

import argparse
import collections
import concurrent.futures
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
CONTROLLERS = ["fmpc", "fmpc_held", "ltv", "open-loop"]
BAD_STDERR = re.compile(r"Sanitizer|runtime error:|terminate called|Assertion|"
                        r"Segmentation|core dumped|what\(\)")
NON_FINITE = re.compile(r"(?i)\b-?(nan|inf|infinity)\b")


def draw(seed, index, max_duration):
    """The scenario, controller and --set assignments of run `index`."""
    rng = random.Random(f"{seed}:{index}")
    scenario = rng.choice(sorted(SCENARIOS))
    half_width, speed_type = SCENARIOS[scenario]
    controller = rng.choice(CONTROLLERS)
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
        sets["controller.qp.solver"] = rng.choice(["active_set", "active_set", "interior_point"])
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


def check_results(folder):
    """(problem or "", [(controller, completed, termination)]) of a results folder."""
    try:
        with open(os.path.join(folder, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f, parse_constant=reject_constant)
    except (OSError, ValueError) as e:
        return f"summary.json: {e}", []
    if not finite_numbers(summary):
        return "summary.json: a non-finite number", []
    ends = []
    for run in summary.get("runs", []):
        metrics = run.get("metrics", {})
        completed, termination = metrics.get("completed"), metrics.get("termination")
        if not isinstance(completed, bool) or termination not in TERMINATIONS:
            return f"summary.json: completed {completed!r}, termination {termination!r}", ends
        if completed != TERMINATIONS[termination]:
            return f"summary.json: completed {completed} with termination {termination}", ends
        ends.append((run.get("controller"), completed, termination))
    if not ends:
        return "summary.json: no runs", ends
    for name in sorted(os.listdir(folder)):
        if name.endswith(".csv"):
            with open(os.path.join(folder, name), encoding="utf-8") as f:
                next(f, None)  # the header names columns
                for number, line in enumerate(f, start=2):
                    if NON_FINITE.search(line):
                        return f"{name}:{number}: a non-finite number", ends
    return "", ends


def run_one(args, index):
    scenario, controller, sets = draw(args.seed, index, args.max_duration)
    folder = os.path.join(args.out, "runs", f"{index:05d}")
    command = [args.fmpc, "run", scenario, "--controller", controller, "--out", folder,
               "--no-figures", "--quiet"]
    for key, value in sets.items():
        command += ["--set", f"{key}={value}"]
    row = {"run": index, "scenario": scenario, "controller": controller,
           "plant": sets["sim.plant"], "duration": sets["sim.duration"],
           "mu": sets["road.mu"], "e0": sets["initial.e"], "status": "", "termination": "",
           "completed": "", "seconds": 0.0, "problem": "",
           "command": " ".join(command[:1] + command[1:])}
    start = time.monotonic()
    try:
        done = subprocess.run(command, capture_output=True, text=True, errors="replace",
                              timeout=args.timeout)
    except subprocess.TimeoutExpired:
        row.update(status="timeout", problem=f"hang: no end within {args.timeout} s")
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
        problem, ends = check_results(folder)
        row["problem"] = problem
        if ends:
            row["termination"] = ends[0][2]
            row["completed"] = ends[0][1]
    if not row["problem"] and not args.keep:
        shutil.rmtree(folder, ignore_errors=True)  # our own folder, made by this run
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
    parser.add_argument("--fmpc", default=os.path.join(ROOT, "build", "bin", "fmpc"))
    parser.add_argument("--out", default=os.path.join(ROOT, "out", "campaign"))
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--timeout", type=float, default=120.0, help="per run [s]")
    parser.add_argument("--max-duration", type=float, default=2.0,
                        help="largest sim.duration drawn [s]")
    parser.add_argument("--keep", action="store_true", help="keep every run's folder")
    args = parser.parse_args()
    if not os.access(args.fmpc, os.X_OK):
        sys.exit(f"campaign: no fmpc at {args.fmpc} (build it first)")
    os.makedirs(os.path.join(args.out, "runs"), exist_ok=True)
    os.environ.setdefault("FMPC_DATA_DIR", ROOT)  # also for a copied binary
    start = time.monotonic()
    rows = []
    indices = range(args.first, args.first + args.runs)
    # Rows are appended to runs.partial.jsonl as they come (a campaign stopped
    # by Ctrl-C or SIGTERM still writes its table of the runs done).
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs)
    with open(os.path.join(args.out, "runs.partial.jsonl"), "w", encoding="utf-8") as partial:
        try:
            futures = [pool.submit(run_one, args, i) for i in indices]
            for n, future in enumerate(concurrent.futures.as_completed(futures), start=1):
                rows.append(future.result())
                partial.write(json.dumps(rows[-1]) + "\n")
                partial.flush()
                if n % 100 == 0:
                    print(f"campaign: {n} of {args.runs} runs, {time.monotonic() - start:.0f} s",
                          file=sys.stderr, flush=True)
        except KeyboardInterrupt:
            print(f"campaign: stopped after {len(rows)} runs", file=sys.stderr)
            pool.shutdown(wait=True, cancel_futures=True)
    pool.shutdown()
    rows.sort(key=lambda r: r["run"])
    failures = write_table(args, rows, time.monotonic() - start)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
