"""report.html of a results folder: one self-contained page (no network).

Scenario and settings from summary.json, the metrics side by side (one column
per run, the better value per row highlighted where "better" is clear), and the
figures referenced by relative path (figures/<name>.png, linking the SVG).
Inline CSS only: no scripts, fonts or files from anywhere else.
"""

import html
import json
import math
import os

# metric key -> (label, unit, better): better is "lower", "higher", "true" or None.
# Keys not listed get a unit from their suffix and no highlight.
METRICS = {
    "rms_lateral_error_m": ("RMS lateral error |e|", "m", "lower"),
    "max_lateral_error_m": ("max lateral error |e|", "m", "lower"),
    "rms_heading_error_rad": ("RMS heading error |\u03c8\u0303|", "rad", "lower"),
    "max_heading_error_rad": ("max heading error |\u03c8\u0303|", "rad", "lower"),
    "rms_speed_error_mps": ("RMS speed error |\u1e7d|", "m/s", "lower"),
    "max_speed_error_mps": ("max speed error |\u1e7d|", "m/s", "lower"),
    "peak_vy_ratio": ("peak |v_y| / v_y,max", "\u2013", "lower"),
    "peak_yaw_rate_ratio": ("peak |\u03b3| / \u03b3_max", "\u2013", "lower"),
    "rms_steer_rate_radps": ("RMS steering rate", "rad/s", "lower"),
    "rms_torque_rate_nmps": ("RMS torque rate", "N m/s", "lower"),
    "solve_time_us.mean": ("QP solve time, mean", "\u00b5s", "lower"),
    "solve_time_us.p50": ("QP solve time, p50", "\u00b5s", "lower"),
    "solve_time_us.p99": ("QP solve time, p99", "\u00b5s", "lower"),
    "solve_time_us.max": ("QP solve time, max", "\u00b5s", "lower"),
    "step_time_us.mean": ("MPC step time, mean", "\u00b5s", "lower"),
    "step_time_us.p50": ("MPC step time, p50", "\u00b5s", "lower"),
    "step_time_us.p99": ("MPC step time, p99", "\u00b5s", "lower"),
    "step_time_us.max": ("MPC step time, max", "\u00b5s", "lower"),
    "qp_iterations.mean": ("QP iterations, mean", "\u2013", "lower"),
    "qp_iterations.max": ("QP iterations, max", "\u2013", "lower"),
    "mpc_steps": ("MPC steps", "count", None),
    "qp_failures": ("QP failures", "count", "lower"),
    "fallbacks": ("fallbacks", "count", "lower"),
    "completed": ("completed", "", "true"),
    "termination": ("termination", "", None),
    "distance_m": ("distance", "m", None),
    "sim_time_s": ("simulated time", "s", None),
    "wall_time_s": ("wall time", "s", "lower"),
}
# Metrics that mean nothing for an open-loop run: shown, never compared.
CONTROLLER_METRICS = ("solve_time_us", "step_time_us", "qp_iterations", "mpc_steps", "qp_failures", "fallbacks")
SUFFIX_UNITS = (("_radps", "rad/s"), ("_nmps", "N m/s"), ("_mps", "m/s"), ("_rad", "rad"),
                ("_us", "\u00b5s"), ("_nm", "N m"), ("_ratio", "\u2013"), ("_m", "m"), ("_s", "s"),
                ("_n", "N"))

CSS = """
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1250px; color: #222; background: #fff; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; } h2 { font-size: 1.2em; margin-top: 1.6em;
  border-bottom: 1px solid #ccc; } h3 { font-size: 1em; margin: 1em 0 0.3em; }
p.description { color: #444; margin-top: 0; }
table { border-collapse: collapse; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f0f0f0; } td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.best { background: #d8f0d8; font-weight: bold; } td.violated { color: #b00000; }
td.unit { color: #555; } .note { color: #777; font-size: 0.85em; } .warn { color: #b00000; }
.swatch { display: inline-block; width: 0.8em; height: 0.8em; margin-right: 0.3em; vertical-align: middle; }
.figures { display: grid; grid-template-columns: repeat(auto-fill, minmax(600px, 1fr)); gap: 1em; }
figure { margin: 0; border: 1px solid #ddd; padding: 6px; } figure img { width: 100%; height: auto; }
figcaption { font-size: 0.85em; color: #444; }
.settings { columns: 2 560px; } .settings table { break-inside: avoid; margin-bottom: 0.8em; width: 100%; }
code { font-size: 0.95em; } .settings td { overflow-wrap: anywhere; }
"""


def flatten(value, prefix=""):
    """{"a": {"b": 1}} -> [("a.b", 1)]; lists stay values."""
    if isinstance(value, dict):
        items = []
        for key, sub in value.items():
            items.extend(flatten(sub, f"{prefix}.{key}" if prefix else str(key)))
        return items
    return [(prefix, value)]


def unit_of(key):
    if key in METRICS:
        return METRICS[key][1]
    base = key.split(".")[0]
    for suffix, unit in SUFFIX_UNITS:
        if base.endswith(suffix):
            return unit
    return ""


def format_value(value, unit=""):
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value) or math.isinf(value):
            return str(value)
        text = f"{value:.4g}"
        if unit in ("rad", "rad/s") and value != 0.0:
            text += f" ({math.degrees(value):.3g}\u00b0{'/s' if unit == 'rad/s' else ''})"
        return text
    if value is None:
        return "\u2013"
    if isinstance(value, (list, dict)):
        return json.dumps(value)
    return str(value)


def _number(value):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    return float(value) if math.isfinite(value) else None


def best_runs(key, values, runs):
    """Indices of the runs holding the better value of metric `key`, or [] when
    "better" is not clear: unknown direction, fewer than two comparable runs,
    or all equal. Runs that did not complete and (for controller metrics)
    open-loop runs are not compared."""
    better = METRICS.get(key, (None, None, None))[2]
    if better is None:
        return []
    candidates = []
    for i, (value, run) in enumerate(zip(values, runs)):
        if run.metrics.get("completed") is False and key != "completed":
            continue
        if run.open_loop and key.split(".")[0] in CONTROLLER_METRICS:
            continue
        if better == "true":
            if isinstance(value, bool):
                candidates.append((i, 1.0 if value else 0.0))
        elif _number(value) is not None:
            candidates.append((i, _number(value)))
    if len(candidates) < 2:
        return []
    scores = [v if better == "higher" or better == "true" else -v for _, v in candidates]
    top = max(scores)
    if all(s == top for s in scores):
        return []
    return [i for (i, _), s in zip(candidates, scores) if s == top]


def metrics_table(runs, colours):
    keys = []
    for run in runs:
        for key, _ in flatten(run.metrics):
            if key not in keys:
                keys.append(key)
    order = {k: n for n, k in enumerate(METRICS)}
    keys.sort(key=lambda k: order.get(k, len(order)))
    out = ['<table id="metrics"><thead><tr><th>metric</th><th>unit</th>']
    for run in runs:
        out.append(f'<th><span class="swatch" style="background:{colours[run.controller]}"></span>'
                   f"{html.escape(run.label)}<br><code>{html.escape(run.controller)}</code></th>")
    out.append("</tr></thead><tbody>")
    for key in keys:
        flat = [dict(flatten(run.metrics)) for run in runs]
        values = [f.get(key) for f in flat]
        best = set(best_runs(key, values, runs))
        unit = unit_of(key)
        label = METRICS.get(key, (key,))[0]
        out.append(f'<tr data-key="{html.escape(key)}"><th title="{html.escape(key)}">{html.escape(label)}'
                   f'<br><code class="note">{html.escape(key)}</code></th><td class="unit">{html.escape(unit)}</td>')
        for i, value in enumerate(values):
            classes = []
            if _number(value) is not None:
                classes.append("num")
            if i in best:
                classes.append("best")
            title = ""
            if key.endswith("_ratio") and _number(value) is not None and value > 1.0:
                classes.append("violated")
                title = ' title="exceeds the limit"'
            if key == "completed" and value is False:
                classes.append("violated")
            cls = f' class="{" ".join(classes)}"' if classes else ""
            out.append(f"<td{cls}{title}>{html.escape(format_value(value, unit))}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def settings_section(settings):
    if not settings:
        return '<p class="note">No settings recorded in summary.json.</p>'
    groups = {"scenario": []}
    for key, value in settings.items():
        if isinstance(value, dict):
            groups[key] = flatten(value)
        else:
            groups["scenario"].append((key, value))
    out = ['<div class="settings">']
    for name, items in groups.items():
        if not items:
            continue
        out.append(f'<table class="settings-group"><thead><tr><th colspan="2">{html.escape(name)}</th>'
                   "</tr></thead><tbody>")
        for key, value in items:
            out.append(f"<tr><td><code>{html.escape(key)}</code></td>"
                       f"<td>{html.escape(format_value(value))}</td></tr>")
        out.append("</tbody></table>")
    out.append("</div>")
    return "".join(out)


def runs_section(results, colours):
    out = ['<table id="runs"><thead><tr><th>run</th><th>controller</th><th>CSV</th><th>rows</th>'
           "<th>simulated</th><th>completed</th><th>termination</th></tr></thead><tbody>"]
    for run in results.runs:
        t = run["t"]
        csv = os.path.basename(run.table.path)
        completed = run.metrics.get("completed")
        termination = str(run.metrics.get("termination", "\u2013"))
        out.append(
            f'<tr><td><span class="swatch" style="background:{colours[run.controller]}"></span>'
            f"{html.escape(run.label)}</td><td><code>{html.escape(run.controller)}</code></td>"
            f'<td><a href="{html.escape(csv)}">{html.escape(csv)}</a></td><td class="num">{run.table.rows}</td>'
            f'<td class="num">{t[0]:.3f}\u2013{t[-1]:.3f} s</td>'
            f"<td>{html.escape(format_value(completed))}</td>"
            f"<td>{html.escape(termination)}</td></tr>")
    out.append("</tbody></table>")
    return "".join(out)


def write_report(results, figures, colours):
    """Writes <dir>/report.html (temporary name, then rename); returns its path.
    `figures` is [(stem, caption)] as returned by fmpc_figures.write_figures."""
    summary = results.summary or {}
    scenario = summary.get("scenario", os.path.basename(os.path.abspath(results.directory)))
    title = f"fmpc report: {scenario}"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{html.escape(str(title))}</title><style>{CSS}</style></head><body>",
        f"<h1>{html.escape(str(title))}</h1>",
    ]
    parts.append('<p class="note"><a href="#runs">Runs</a> \u00b7 <a href="#metrics">Metrics</a> \u00b7 '
                 '<a href="#figures">Figures</a> \u00b7 <a href="#settings">Settings</a> '
                 "(scenario, vehicle, controllers)</p>")
    if summary.get("description"):
        parts.append(f'<p class="description">{html.escape(str(summary["description"]))}</p>')
    if results.summary is None:
        parts.append('<p class="warn">summary.json not found: settings and metrics are not available; '
                     "the figures come from the CSV files.</p>")
    if results.reference is None:
        parts.append('<p class="note">reference.csv not found: the path figure has no reference.</p>')
    parts.append('<h2 id="runs-title">Runs</h2>')
    parts.append(runs_section(results, colours))
    parts.append('<h2 id="metrics-title">Metrics</h2>')
    if any(run.metrics for run in results.runs):
        parts.append(metrics_table(results.runs, colours))
        parts.append('<p class="note">Highlighted: the better value of a row (lower errors, ratios, '
                     "rates, times and counts). Runs that did not complete are not compared; "
                     "open-loop runs are not compared on solver metrics. Ratios above 1 "
                     "(limit exceeded) in red.</p>")
    else:
        parts.append('<p class="note">No metrics (summary.json missing or without metrics).</p>')
    parts.append('<h2 id="figures">Figures</h2><div class="figures">')
    for stem, caption in figures:
        png, svg = f"figures/{stem}.png", f"figures/{stem}.svg"
        link = f' <a href="{svg}">SVG</a>' if os.path.exists(os.path.join(results.directory, svg)) else ""
        parts.append(f'<figure id="fig-{stem}"><a href="{png}"><img src="{png}" alt="{html.escape(caption)}">'
                     f"</a><figcaption>{html.escape(caption)}{link}</figcaption></figure>")
    parts.append("</div>")
    parts.append('<h2 id="settings">Settings</h2>')
    parts.append(settings_section(summary.get("settings")))
    parts.append('<p class="note">Written by python/fmpc_report.py from the files of this folder '
                 "(regenerate with <code>fmpc plot DIR</code>).</p></body></html>")
    path = os.path.join(results.directory, "report.html")
    tmp = os.path.join(results.directory, ".report.html.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write("\n".join(parts) + "\n")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path
