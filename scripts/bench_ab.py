#!/usr/bin/python3
"""A/B speed ratio of two fmpc_bench binaries measured in one sitting.

Runs the baseline and the candidate binary alternately (A, B, A, B, ...) for
--rounds rounds, each time with Google Benchmark's --benchmark_repetitions=N,
reads the median CPU time of every benchmark from the JSON output, takes the
median over the rounds per binary and prints one Markdown table: baseline µs,
candidate µs, ratio baseline/candidate (> 1: the candidate is faster) and the
per-round ratios, which show the scatter of a shared machine (docs/qp.md
§6.1). With --statistic min, the fastest repetition instead, and the fastest
over the rounds: on a host whose speed drifts over seconds (a neighbour's
load), the time a benchmark takes when nothing interferes is the stable
figure, where a median moves with the share of disturbed repetitions.

Usage:
  scripts/bench_ab.py --baseline /work/baseline/build/bin/fmpc_bench \\
      --candidate build/bin/fmpc_bench --filter 'BM_LtvStep/50/50$' \\
      [--rounds 3] [--repetitions 5] [--min-time 0.1] [--statistic median|min]
      [--alias NEW=OLD ...]

--alias maps a candidate benchmark name onto the baseline's (e.g. a solver
registered under a new name: BM_Qp/HS21/dual_active_set/min_time:0.100=
BM_Qp/HS21/active_set/min_time:0.100), so both sides of a row need not share
a name. Benchmarks present in only one binary are listed with one side empty.
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile


def run(binary, bench_filter, repetitions, min_time, statistic):
    """{benchmark name: CPU µs}, the median of the repetitions or their minimum."""
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        cmd = [binary, f"--benchmark_filter={bench_filter}",
               f"--benchmark_repetitions={repetitions}",
               f"--benchmark_out={out.name}", "--benchmark_out_format=json"]
        if statistic == "median":
            cmd.append("--benchmark_report_aggregates_only=true")
        if min_time is not None:
            cmd.append(f"--benchmark_min_time={min_time}")
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if proc.returncode != 0:
            sys.exit(f"bench_ab: {binary} failed (exit {proc.returncode}): {proc.stderr.strip()}")
        with open(out.name) as f:
            data = json.load(f)
    times = {}
    for b in data["benchmarks"]:
        if b.get("error_occurred"):
            sys.exit(f"bench_ab: {binary}: {b['run_name']}: {b.get('error_message')}")
        wanted = (b.get("aggregate_name") == "median" if statistic == "median"
                  else b.get("run_type") == "iteration")
        if not wanted:
            continue
        scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[b.get("time_unit", "ns")]
        t = b["cpu_time"] * scale
        times[b["run_name"]] = min(t, times.get(b["run_name"], t))
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", required=True)
    ap.add_argument("--candidate", required=True)
    ap.add_argument("--filter", required=True)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--min-time", type=float, default=None)
    ap.add_argument("--statistic", choices=("median", "min"), default="median")
    ap.add_argument("--alias", action="append", default=[], metavar="NEW=OLD")
    args = ap.parse_args()
    if args.rounds < 1 or args.repetitions < 1:
        sys.exit("bench_ab: --rounds and --repetitions must be >= 1")
    alias = {}
    for a in args.alias:
        new, sep, old = a.partition("=")
        if not sep or not new or not old:
            sys.exit(f"bench_ab: --alias expects NEW=OLD, got {a!r}")
        alias[new] = old
    base_rounds, cand_rounds = [], []
    for _ in range(args.rounds):
        for binary, rounds in ((args.baseline, base_rounds), (args.candidate, cand_rounds)):
            rounds.append(run(binary, args.filter, args.repetitions, args.min_time, args.statistic))
    names = list(dict.fromkeys([*cand_rounds[0], *base_rounds[0]]))
    combine = statistics.median if args.statistic == "median" else min
    print(f"{args.rounds} alternating rounds x {args.statistic} of {args.repetitions}, CPU us, "
          f"{args.statistic} over rounds; ratio = baseline / candidate")
    print()
    print("| benchmark | baseline | candidate | ratio | per round |")
    print("|---|---:|---:|---:|---|")
    for name in names:
        if name in alias.values() and name not in cand_rounds[0]:
            continue  # shown on the row of its alias
        old = alias.get(name, name)
        b = [r[old] for r in base_rounds if old in r]
        c = [r[name] for r in cand_rounds if name in r]
        bm = combine(b) if b else None
        cm = combine(c) if c else None
        ratio = f"{bm / cm:.2f}x" if bm and cm else ""
        per = ", ".join(f"{x / y:.2f}" for x, y in zip(b, c)) if b and c else ""
        label = name if old == name else f"{name} (vs {old})"
        print(f"| {label} | {'' if bm is None else f'{bm:.3g}'} | "
              f"{'' if cm is None else f'{cm:.3g}'} | {ratio} | {per} |")


if __name__ == "__main__":
    main()
