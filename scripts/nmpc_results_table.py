"""Prints the six-controller tables of docs/results.md ("Against the nonlinear MPC").

Usage: /usr/bin/python3 scripts/nmpc_results_table.py out/nmpc_results
Reads <root>/<scenario>/summary.json (and the runs' CSVs for the cost terms)
of `fmpc compare <scenario> --controllers fmpc_paper,ltv_paper,fmpc,ltv,nmpc_rti,nmpc`
(scripts/nmpc_results.sh) and <root>/wall_times.txt. Prints:
  1. per scenario and controller: RMS and max e, RMS heading error,
     closed_loop_cost, median and p99 step time;
  2. the project goal per scenario: the FMPC's closed-loop cost relative to
     the nmpc of its own problem (fmpc: nmpc with the full options; fmpc_paper:
     nmpc with the paper variants' options, <root>/<scenario>_nmpc_paper/) and
     its median step time against nmpc_rti's and that nmpc's (goal: cost
     within 10 % of the NMPC's at 1/20 of nmpc_rti's step time);
  3. closed_loop_cost split into its terms (docs/theory.md §11.1), from the
     CSV rows of the MPC samples (mpc_step = 1): ½ q_e e², ½ q_ψ ψ̃², ½ q_v ṽ²,
     the v_y / γ violations times ρ, and the input term ½ (u − u*)ᵀ R (u − u*)
     as the rest (u* is not logged), with the share of the three costliest samples.
"""
import csv
import json
import pathlib
import sys

SCENARIOS = ["paper", "paper_clothoid", "double_lane_change", "low_mu_curve", "gpx_loop",
             "racetrack"]
NMPC_PAPER = "nmpc (paper options)"  # <scenario>_nmpc_paper/: nmpc on the _paper problem
CONTROLLERS = ["fmpc_paper", "ltv_paper", "fmpc", "ltv", "nmpc_rti", "nmpc", NMPC_PAPER]
# Each FMPC against the nmpc of its own problem (the full options, or the paper's).
REFERENCES = {"fmpc": "nmpc", "fmpc_paper": NMPC_PAPER}
COST_GOAL = 0.10  # within 10 % of nmpc's closed-loop cost
TIME_GOAL = 20.0  # at 1/20 of nmpc_rti's step time


def load(root):
    """{scenario: (summary, {controller: run})} for the scenarios present; a
    run's "csv" is made relative to root."""
    out = {}
    for name in SCENARIOS:
        path = root / name / "summary.json"
        if not path.exists():
            continue
        data = json.loads(path.read_text())
        runs = {}
        for r in data["runs"]:
            runs[r["controller"]] = dict(r, csv=f"{name}/{r['csv']}")
        paper = root / f"{name}_nmpc_paper" / "summary.json"
        if paper.exists():
            r = json.loads(paper.read_text())["runs"][0]
            runs[NMPC_PAPER] = dict(r, csv=f"{name}_nmpc_paper/{r['csv']}")
        out[name] = (data, runs)
    return out


def wall_times(root):
    path = root / "wall_times.txt"
    if not path.exists():
        return {}
    times = {}
    for line in path.read_text().split("\n"):
        parts = line.split()
        if len(parts) == 2:
            times[parts[0]] = float(parts[1])
    return times


def metrics_table(data, times):
    print("| scenario | controller | RMS e [m] | max e [m] | RMS ψ̃ [rad] | closed-loop cost |"
          " step p50 [µs] | step p99 [µs] | completed |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---|")
    for name, (_, runs) in data.items():
        simulated = max(r["metrics"]["sim_time_s"] for r in runs.values())
        label = f"{name} ({simulated:.0f} s simulated"
        label += f", {times[name]:.0f} s wall)" if name in times else ")"
        for k, c in enumerate(c for c in CONTROLLERS if c in runs):
            m = runs[c]["metrics"]
            done = "yes" if m["completed"] else f"no ({m['termination']})"
            if m["fallbacks"] or m["qp_failures"]:
                done += f", {m['fallbacks']} fallbacks / {m['qp_failures']} failures"
            print(f"| {label if k == 0 else ''} | {c} | {m['rms_lateral_error_m']:.4f} |"
                  f" {m['max_lateral_error_m']:.4f} | {m['rms_heading_error_rad']:.4f} |"
                  f" {m['closed_loop_cost']:.0f} | {m['step_time_us']['p50']:.1f} |"
                  f" {m['step_time_us']['p99']:.1f} | {done} |")
    print()


def goal_table(data):
    print("| scenario | FMPC vs the NMPC of its problem | cost | cost vs nmpc_rti |"
          " step time vs nmpc_rti | step time vs that nmpc |"
          " cost goal (≤ +10 %) | time goal (≤ 1/20 of nmpc_rti) |")
    print("|---|---|---:|---:|---:|---:|---|---|")
    for name, (_, runs) in data.items():
        if "nmpc_rti" not in runs:
            continue
        rti = runs["nmpc_rti"]["metrics"]
        for f, ref in REFERENCES.items():
            if ref not in runs:
                continue
            n = runs[ref]["metrics"]
            m = runs[f]["metrics"]
            gap = m["closed_loop_cost"] / n["closed_loop_cost"] - 1.0
            t = m["step_time_us"]["p50"]
            y_rti = rti["step_time_us"]["p50"] / t
            y_nmpc = n["step_time_us"]["p50"] / t
            # nmpc_rti has the full options: a like-for-like cost for fmpc only.
            gap_rti = m["closed_loop_cost"] / rti["closed_loop_cost"] - 1.0
            rti_cell = f"{100 * gap_rti:+.1f} %" if ref == "nmpc" else "(other problem)"
            print(f"| {name} | {f} vs {ref} | {100 * gap:+.1f} % | {rti_cell} |"
                  f" 1/{y_rti:.1f} | 1/{y_nmpc:.0f} |"
                  f" {'met' if gap <= COST_GOAL else 'not met'} |"
                  f" {'met' if y_rti >= TIME_GOAL else 'not met'} |")
    print()


def cost_terms(summary, csv_path):
    """The terms of closed_loop_cost from the MPC-sample rows of one run's CSV."""
    ltv = summary["settings"]["controller"]["ltv"]
    rho = summary["settings"]["controller"]["limits"]["slack_penalty"]
    terms = {"e": 0.0, "psi": 0.0, "v": 0.0, "limits": 0.0, "total": 0.0}
    stages = []
    with open(csv_path, newline="") as f:
        for row in csv.DictReader(f):
            if row["mpc_step"] != "1":
                continue
            e, psi, v = (float(row[k]) for k in ("e", "heading_error", "speed_error"))
            over = (max(0.0, abs(float(row["vy"])) - float(row["vy_limit"]))
                    + max(0.0, abs(float(row["yaw_rate"])) - float(row["yaw_rate_limit"])))
            stage = float(row["stage_cost"])
            terms["e"] += 0.5 * ltv["q_e"] * e * e
            terms["psi"] += 0.5 * ltv["q_psi"] * psi * psi
            terms["v"] += 0.5 * ltv["q_v"] * v * v
            terms["limits"] += rho * over
            terms["total"] += stage
            stages.append((stage, float(row["t"])))
    terms["input"] = terms["total"] - terms["e"] - terms["psi"] - terms["v"] - terms["limits"]
    stages.sort(reverse=True)
    terms["top3"] = sum(s for s, _ in stages[:3]) / max(terms["total"], 1e-300)
    terms["top_t"] = [t for _, t in stages[:3]]
    return terms


def terms_table(root, data):
    print("| scenario | controller | e | ψ̃ | ṽ | v_y, γ over the limits | input (rest) |"
          " 3 costliest samples: share, t [s] |")
    print("|---|---|---:|---:|---:|---:|---:|---|")
    for name, (summary, runs) in data.items():
        for k, c in enumerate(c for c in CONTROLLERS if c in runs):
            t = cost_terms(summary, root / runs[c]["csv"])
            logged = runs[c]["metrics"]["closed_loop_cost"]
            check = "" if abs(t["total"] - logged) <= 1e-6 * max(1.0, logged) else " (!)"
            when = ", ".join(f"{x:.2f}" for x in sorted(t["top_t"]))
            print(f"| {name if k == 0 else ''} | {c} | {t['e']:.0f} | {t['psi']:.0f} |"
                  f" {t['v']:.0f} | {t['limits']:.0f} | {t['input']:.0f}{check} |"
                  f" {100 * t['top3']:.0f} % at {when} |")
    print()


def main(root):
    root = pathlib.Path(root)
    data = load(root)
    metrics_table(data, wall_times(root))
    goal_table(data)
    terms_table(root, data)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/nmpc_results")
