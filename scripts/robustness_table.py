"""Prints the grid of scripts/robustness.sh as one Markdown table per scenario.

Usage: /usr/bin/python3 scripts/robustness_table.py out/robustness
Columns per controller: RMS and max |e| [m], peak |v_y|/v_y,max, peak
|γ|/γ_max, peak friction use (max over MPC samples of the commanded
sqrt(F_x² + F_y²) / (μ_est m g), from the CSV), and completed.
"""
import csv
import json
import math
import pathlib
import sys

MASS = 1412.0  # the C-class hatchback of every shipped scenario here [kg]


def friction_use(csv_path, mu, mass):
    peak = 0.0
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            if row.get("mpc_step") == "1":
                peak = max(peak, math.hypot(float(row["fx_cmd"]), float(row["fy_cmd"])))
    return peak / (mu * mass * 9.81)


def main(root):
    tables = {}
    for summary in sorted(pathlib.Path(root).glob("*/summary.json")):
        data = json.loads(summary.read_text())
        scenario = summary.parent.name.split("__")[0].replace("_mu_patch", "")
        label = (summary.parent / "cell.txt").read_text().strip()
        settings = data["settings"]
        mu = settings["controller"]["mu_estimate"] or settings["road"]["mu"]
        mass = data["vehicle"]["mass"] if isinstance(data.get("vehicle"), dict) else MASS
        cells = []
        for run in data["runs"]:
            m = run["metrics"]
            use = friction_use(summary.parent / run["csv"], mu, mass)
            cells.append((run["controller"], m, use))
        tables.setdefault(scenario, []).append((label, cells))
    for scenario, rows in tables.items():
        names = [c[0] for c in rows[0][1]]
        print(f"### `{scenario}`: RMS e / max e [m], peak v_y ratio / peak γ ratio, peak friction use\n")
        print("| cell | " + " | ".join(f"`{n}`" for n in names) + " |")
        print("|---|" + "---|" * len(names))
        for label, cells in rows:
            out = []
            for _, m, use in cells:
                done = "" if m["completed"] else f" **{m['termination']}**"
                out.append(f"{m['rms_lateral_error_m']:.3f} / {m['max_lateral_error_m']:.3f}, "
                           f"{m['peak_vy_ratio']:.2f} / {m['peak_yaw_rate_ratio']:.2f}, "
                           f"{use:.2f}{done}")
            print(f"| {label} | " + " | ".join(out) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/robustness")
