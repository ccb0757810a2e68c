"""Sweep throughput against the single-run time (docs/performance.md, issue 13).

    PYTHONPATH=build/python /usr/bin/python3 bench/sweep_bench.py [--runs 64] [--repeat 3]

One repetition, each part right after the other so that they share the
machine's load:

  single   `runs` runs of one controller on `paper` one after the other in
           this process, each as a sweep row is made (load_scenario,
           Simulation, run, metrics; summary only): the single-run time t1;
  pair     the same runs split over N forked processes with no pool (each a
           loop like `single`): what N cores give with no sweep machinery;
  sweep    the same runs as a study (`fmpc sweep`'s run_study, figures off)
           on the local pool with 1 and with N workers (default: one per core).

Parallel efficiency = runs * t1 / (workers * sweep wall). On a loaded
machine the wall times mean little; the CPU efficiency (runs x CPU seconds
of a single run / CPU seconds of the whole sweep, driver and workers) shows
what the sweep machinery costs whatever the load. For each sweep the
wall time is split into where it goes: before the first task starts (study
file, results table, forking the workers), the workers' busy time in the
run itself and in the rest of the task (overrides, the row), their idle time
between tasks (the parent's round trip), the tail (one worker done, the other
still running) and after the last row (reading the table back, sqlite).
Prints the best and the median over `--repeat` repetitions, and the load
average (1 min) with each: the machine may be shared.
"""
import argparse
import json
import multiprocessing
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import fmpc
from fmpc import _core, study

CLOCK = time.perf_counter


def one_run(controller):
    """One row's work in process (as study.execute does): seconds in the run."""
    sc = fmpc.load_scenario("paper", {})
    start = CLOCK()
    result = _core.Simulation(sc).run(controller)
    ran = CLOCK() - start
    study._flatten(json.loads(result.metrics_json()))
    return ran


def _cpu_now():
    """CPU seconds of this process and of its waited-for children so far."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def single(args):
    """(wall, CPU) seconds per run, one after the other in this process."""
    start, cpu = CLOCK(), _cpu_now()
    for _ in range(args.runs):
        one_run(args.controller)
    return (CLOCK() - start) / args.runs, (_cpu_now() - cpu) / args.runs


def _loop(controller, runs):
    for _ in range(runs):
        one_run(controller)


def pair(args):
    """Wall time of the runs split over N plain forked processes (no pool)."""
    ctx = multiprocessing.get_context("fork")
    shares = [args.runs // args.workers + (i < args.runs % args.workers)
              for i in range(args.workers)]
    start = CLOCK()
    procs = [ctx.Process(target=_loop, args=(args.controller, n)) for n in shares]
    for p in procs:
        p.start()
    for p in procs:
        p.join()
    return CLOCK() - start


class Trace:
    """Times of every task in the workers (appended to a file by each worker)."""

    def __init__(self, folder):
        self.path = os.path.join(folder, "trace.txt")
        self.original = study.execute

    def __enter__(self):
        path, original = self.path, self.original

        def traced(s, run, controller):
            begin, cpu = CLOCK(), time.process_time()
            row = original(s, run, controller)
            end, cpu = CLOCK(), time.process_time() - cpu
            with open(path, "a", encoding="utf-8") as f:  # one short line: atomic append
                f.write(f"{os.getpid()} {begin} {end} {row.get('wall_time_s', 0.0)} {cpu}\n")
            return row

        study.execute = traced
        return self

    def __exit__(self, *_):
        study.execute = self.original

    def tasks(self):
        with open(self.path, encoding="utf-8") as f:
            return [(int(p), float(b), float(e), float(w), float(c))
                    for p, b, e, w, c in (line.split() for line in f)]


def sweep(args, workers, folder):
    path = os.path.join(folder, "study.yaml")
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"scenario": "paper", "controllers": [args.controller], "runs": args.runs}, f)
    with Trace(folder) as trace:
        start, cpu = CLOCK(), _cpu_now()
        study.run_study(path, out=os.path.join(folder, "out"), workers=workers, figures=False,
                        progress=False)
        wall, cpu = CLOCK() - start, _cpu_now() - cpu
    tasks = trace.tasks()
    first, last = min(t[1] for t in tasks), max(t[2] for t in tasks)
    by_worker = {}
    for pid, begin, end, _, _ in tasks:
        by_worker.setdefault(pid, []).append((begin, end))
    busy = sum(e - b for b, e in sum(by_worker.values(), []))
    run = sum(t[3] for t in tasks)  # the C++ run's own wall_time_s
    spans = [(min(b for b, _ in v), max(e for _, e in v)) for v in by_worker.values()]
    idle = sum((e - b) for b, e in spans) - busy  # between a worker's tasks
    tail = sum(last - e for _, e in spans)  # one worker finished, another not
    task_cpu = sum(t[4] for t in tasks) / len(tasks)  # a task's CPU in its worker
    return {"wall": wall, "cpu": cpu, "task_cpu": task_cpu, "span": last - first,
            "before": first - start, "run": run, "task": busy - run, "idle": idle, "tail": tail, "after": start + wall - last, "workers": len(by_worker)}


def cli(args, folder):
    """Wall time of the whole `fmpc sweep` command (python3 -m fmpc.study, as
    `fmpc sweep` execs it): the sweep plus the interpreter's start and imports."""
    path = os.path.join(folder, "study.yaml")
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"scenario": "paper", "controllers": [args.controller], "runs": args.runs}, f)
    start = CLOCK()
    subprocess.run([sys.executable, "-m", "fmpc.study", path, "--out", os.path.join(folder, "o"),
                    "--workers", str(args.workers), "--no-figures", "--quiet"], check=True)
    return CLOCK() - start


def _cpu(fn, repeat):
    """CPU seconds of one call of fn (this process), the median of `repeat`."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return statistics.median(times)


def pieces(args):
    """The pieces of a sweep, each alone, in CPU time (steady under load)."""
    import pickle
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "study.yaml")
        with open(path, "w", encoding="utf-8") as f:
            json.dump({"scenario": "paper", "controllers": [args.controller], "runs": args.runs}, f)
        st = study.load_study(path)
        sc = fmpc.load_scenario("paper", {})
        sim = _core.Simulation(sc)
        result = sim.run(args.controller)
        row = study.execute(st, 0, args.controller)
        results = study.Results(tmp, st)
        rows = [dict(row, run=i) for i in range(args.runs)]
        ctx = multiprocessing.get_context("fork")

        def fork_one():
            p = ctx.Process(target=lambda: None)
            p.start()
            p.join()
        per_run = {
            "load_scenario (the paper file and its vehicle)": _cpu(
                lambda: fmpc.load_scenario("paper", {}), 20),
            "Simulation (reference: path, speed profile)": _cpu(
                lambda: _core.Simulation(sc), 20),
            "the run (C++)": _cpu(lambda: sim.run(args.controller), 5),
            "metrics to a row (JSON, flatten)": _cpu(
                lambda: study._flatten(json.loads(result.metrics_json())), 50),
            "run_overrides (the draw)": _cpu(lambda: study.run_overrides(st, 7), 50),
            "pickling the task and the row, both ways": _cpu(
                lambda: pickle.loads(pickle.dumps(row)) and pickle.loads(pickle.dumps((7, "x"))),
                50),
            "results.csv: one row written and flushed": _cpu(lambda: results.add(row), 50),
        }
        results.close()
        fixed = {
            "python3 -m fmpc.study: interpreter, numpy, fmpc, yaml (wall)": _wall_startup(),
            "load_study (the study file)": _cpu(lambda: study.load_study(path), 5),
            "forking a worker (start and join)": _wall(fork_one, 5),
            f"read_results + write_sqlite ({args.runs} rows)": _cpu(
                lambda: study.write_sqlite(tmp, results.columns, rows), 5),
        }
    return per_run, fixed


def _wall(fn, repeat):
    times = []
    for _ in range(repeat):
        start = CLOCK()
        fn()
        times.append(CLOCK() - start)
    return min(times)


def _wall_startup():
    return _wall(lambda: subprocess.run([sys.executable, "-c", "import fmpc.study, yaml"],
                                        check=True), 3)


def report(name, values, unit="s"):
    """Best (least time, highest percentage) and median of the repetitions."""
    best = max(values) if unit == "%" else min(values)
    median = statistics.median(values)
    return f"{name}: best {best:.3f} {unit}, median {median:.3f} {unit}"


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=64)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--controller", default=next(iter(fmpc.controllers())))
    parser.add_argument("--pieces-only", action="store_true", help="the pieces' CPU times only")
    parser.add_argument("--depth", type=int, default=study.PIPELINE_DEPTH,
                        help="tasks a worker holds at once (1: no pipeline, as before)")
    args = parser.parse_args()
    study.PIPELINE_DEPTH = args.depth
    one_run(args.controller)  # warm up (page cache, imports)
    per_run, fixed = pieces(args)
    print(f"load {os.getloadavg()[0]:.2f}; per run (CPU ms, median):")
    for name, seconds in per_run.items():
        print(f"  {1e3 * seconds:9.3f}  {name}")
    print("once per sweep (ms):")
    for name, seconds in fixed.items():
        print(f"  {1e3 * seconds:9.3f}  {name}")
    if args.pieces_only:
        return
    results = {"single": [], "pair": [], "cli": [], 1: [], args.workers: []}
    for rep in range(args.repeat):
        load = os.getloadavg()[0]
        t1, c1 = single(args)
        results["single"].append(t1)
        t_pair = pair(args)
        results["pair"].append(t_pair)
        line = [f"rep {rep}: load {load:.2f}; single run {t1:.4f} s; "
                f"{args.workers} plain processes {args.runs * t1 / (args.workers * t_pair):.1%}"]
        for workers in sorted({1, args.workers}):
            with tempfile.TemporaryDirectory() as tmp:
                s = sweep(args, workers, tmp)
            s["efficiency"] = args.runs * t1 / (workers * s["wall"])
            s["load"] = os.getloadavg()[0]
            results[workers].append(s)
            s["steady"] = args.runs * t1 / (workers * s["span"])
            s["cpu_efficiency"] = args.runs * c1 / s["cpu"]
            line.append(f"  {workers} worker(s): {s['wall']:.2f} s, {s['efficiency']:.1%} "
                        f"(first task to last row: {s['steady']:.1%}; CPU: "
                        f"{s['cpu_efficiency']:.1%} of {s['cpu']:.2f} s; a task's CPU in "
                        f"its worker {s['task_cpu'] / c1:.1%} of a single run's) "
                        f"(load {s['load']:.2f}); per worker: before {s['before']:.3f}, "
                        f"run {s['run'] / workers:.3f}, rest of task {s['task'] / workers:.3f}, "
                        f"idle {s['idle'] / workers:.3f}, tail {s['tail'] / workers:.3f}, "
                        f"after {s['after']:.3f} s")
        with tempfile.TemporaryDirectory() as tmp:
            wall = cli(args, tmp)
        results["cli"].append(args.runs * t1 / (args.workers * wall))
        line.append(f"  fmpc sweep --workers {args.workers} (the whole command): {wall:.2f} s, "
                    f"{results['cli'][-1]:.1%} (load {os.getloadavg()[0]:.2f})")
        print("\n".join(line), flush=True)
    print(f"\n{args.runs} runs of {args.controller} on paper, {args.repeat} repetitions")
    print(report("single run", results["single"]))
    effs = [args.runs * t / (args.workers * p) for t, p in zip(results["single"], results["pair"])]
    print(report(f"{args.workers} plain processes, efficiency", [100 * e for e in effs], "%"))
    for workers in sorted({1, args.workers}):
        rows = results[workers]
        print(report(f"sweep, {workers} worker(s), efficiency",
                     [100 * r["efficiency"] for r in rows], "%") +
              f"; runs/s per core: best {max(args.runs / r['wall'] / workers for r in rows):.2f}"
              f"; load {min(r['load'] for r in rows):.2f}-{max(r['load'] for r in rows):.2f}")
        print(report(f"  first task to last row, {workers} worker(s), efficiency",
                     [100 * r["steady"] for r in rows], "%"))
        print(report(f"  CPU, {workers} worker(s): the runs' share of the sweep's CPU time",
                     [100 * r["cpu_efficiency"] for r in rows], "%"))
    print(report(f"fmpc sweep --workers {args.workers}, efficiency",
                 [100 * e for e in results["cli"]], "%"))


if __name__ == "__main__":
    main()
