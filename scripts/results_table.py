"""Prints the metrics of results folders (summary.json) as Markdown tables.

Usage: /usr/bin/python3 scripts/results_table.py out/results
One table per folder: a row per metric, a column per controller run.
"""
import json
import pathlib
import sys

ROWS = [
    ("rms_lateral_error_m", "RMS lateral error [m]", "{:.4f}"),
    ("max_lateral_error_m", "max lateral error [m]", "{:.4f}"),
    ("rms_heading_error_rad", "RMS heading error [rad]", "{:.4f}"),
    ("max_heading_error_rad", "max heading error [rad]", "{:.4f}"),
    ("rms_speed_error_mps", "RMS speed error [m/s]", "{:.4f}"),
    ("max_speed_error_mps", "max speed error [m/s]", "{:.4f}"),
    ("peak_vy_ratio", "peak abs(v_y) / v_y,max", "{:.3f}"),
    ("peak_yaw_rate_ratio", "peak abs(yaw rate) / limit", "{:.3f}"),
    ("rms_steer_rate_radps", "RMS steering rate [rad/s]", "{:.4f}"),
    ("rms_torque_rate_nmps", "RMS torque rate [N m/s]", "{:.0f}"),
    ("qp_iterations.mean", "QP iterations, mean", "{:.2f}"),
    ("qp_iterations.max", "QP iterations, max", "{:.0f}"),
    ("qp_failures", "QP failures", "{:.0f}"),
    ("fallbacks", "fallbacks", "{:.0f}"),
    ("distance_m", "distance [m]", "{:.1f}"),
    ("completed", "completed", "{}"),
]


def value(metrics, key):
    for part in key.split("."):
        metrics = metrics[part]
    return metrics


def main(root):
    for summary in sorted(pathlib.Path(root).glob("*/summary.json")):
        data = json.loads(summary.read_text())
        runs = data["runs"]
        print(f"### `{summary.parent.name}`\n")
        print("| metric | " + " | ".join(r["controller"] for r in runs) + " |")
        print("|---|" + "---:|" * len(runs))
        for key, label, fmt in ROWS:
            cells = []
            for r in runs:
                v = value(r["metrics"], key)
                cells.append("yes" if v is True else "no" if v is False else fmt.format(v))
            print(f"| {label} | " + " | ".join(cells) + " |")
        print()


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "out/results")
