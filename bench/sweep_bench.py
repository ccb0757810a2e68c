"""Sweep throughput against the single-run time (docs/performance.md).

    PYTHONPATH=build/python /usr/bin/python3 bench/sweep_bench.py [--runs 16]

Times `runs` sequential runs of one controller on `paper` in this process
(the single-run time, metrics only, as --summary-only), then the same runs as
a study on the local pool with 1 and with N workers (default: one per core;
figures off). Parallel efficiency = (runs x single-run time) / (N x sweep
wall time). The load average is printed too: the machine may be shared.
"""
import argparse
import json
import os
import tempfile
import time

import fmpc
from fmpc import _core, study


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--controller", default=next(iter(fmpc.controllers())))
    args = parser.parse_args()
    sc = fmpc.load_scenario("paper")
    _core.Simulation(sc).run(args.controller)  # warm up (page cache, imports)
    start = time.perf_counter()
    for _ in range(args.runs):
        _core.Simulation(fmpc.load_scenario("paper")).run(args.controller)
    single = (time.perf_counter() - start) / args.runs
    print(f"load average {os.getloadavg()[0]:.2f}; single run ({args.controller}, paper): "
          f"{single:.3f} s")
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "study.yaml")
        with open(path, "w") as f:
            json.dump({"scenario": "paper", "controllers": [args.controller], "runs": args.runs}, f)
        for workers in sorted({1, args.workers}):
            start = time.perf_counter()
            study.run_study(path, out=os.path.join(tmp, f"w{workers}"), workers=workers,
                            figures=False, progress=False)
            wall = time.perf_counter() - start
            efficiency = args.runs * single / (workers * wall)
            print(f"workers {workers}: {args.runs} runs in {wall:.2f} s = "
                  f"{args.runs / wall / workers:.2f} runs/s per core, parallel efficiency "
                  f"{100 * efficiency:.0f} % (load average {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
