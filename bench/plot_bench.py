"""Wall and CPU time of the user-facing path: `fmpc compare paper` and a Monza
lap with figures, and `fmpc plot` alone on both folders (docs/performance.md).

    /usr/bin/python3 bench/plot_bench.py build/bin/fmpc [--before DATA_DIR] [--repeat 3]

--before DATA_DIR: also time the same binary with FMPC_DATA_DIR=DATA_DIR, a
tree holding an older python/ (and scenarios/, tracks/, vehicles/), e.g.
`git archive 93bac1a python scenarios tracks vehicles | tar -x -C /tmp/before`.
The two variants are run alternately, so both see the same machine load.
CPU is user + system time of the processes started (fmpc and its Python
child and workers). Medians over --repeat; the load average is printed since
the machine may be shared.
"""
import argparse
import os
import resource
import shutil
import statistics
import subprocess
import tempfile
import time

CASES = (
    ("compare paper", ["compare", "paper"]),
    ("Monza lap (run racetrack)", ["run", "racetrack"]),
)


def timed(cmd, env):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("fmpc")
    parser.add_argument("--before", help="FMPC_DATA_DIR of the older python/ to compare with")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    variants = [("after", dict(os.environ))]
    if args.before:
        variants.insert(0, ("before", dict(os.environ, FMPC_DATA_DIR=os.path.abspath(args.before))))
    work = tempfile.mkdtemp(prefix="fmpc_plot_bench_")
    times = {}
    try:
        for _ in range(args.repeat):
            for name, env in variants:
                for case, argv in CASES:
                    out = os.path.join(work, f"{name}_{argv[-1]}")
                    shutil.rmtree(out, ignore_errors=True)
                    times.setdefault((case, name), []).append(
                        timed([args.fmpc, *argv, "--quiet", "--out", out], env))
                    times.setdefault((f"fmpc plot ({argv[-1]} folder)", name), []).append(
                        timed([args.fmpc, "plot", out], env))
        print(f"load average {os.getloadavg()[0]:.1f} (1 min) at the end; {os.cpu_count()} cores")
        print("| case | variant | wall (median) | CPU user+sys (median) |")
        print("|---|---|---:|---:|")
        for (case, name), samples in times.items():
            wall = statistics.median(w for w, _ in samples)
            cpu = statistics.median(c for _, c in samples)
            print(f"| {case} | {name} | {wall:.2f} s | {cpu:.2f} s |")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
