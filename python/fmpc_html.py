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
    "solve_time_us.max": ("QP solve time, max (one step; see note)", "\u00b5s", None),
    "step_time_us.p50": ("MPC step time, p50", "\u00b5s", "lower"),
    "step_time_us.p99": ("MPC step time, p99", "\u00b5s", "lower"),
    "step_time_us.mean": ("MPC step time, mean", "\u00b5s", "lower"),
    "step_time_us.max": ("MPC step time, max (one step; see note)", "\u00b5s", None),
    "qp_iterations.mean": ("QP iterations per solve, mean", "\u2013", "lower"),
    "qp_iterations.p50": ("QP iterations per solve, p50", "\u2013", "lower"),
    "qp_iterations.p99": ("QP iterations per solve, p99", "\u2013", "lower"),
    "qp_iterations.max": ("QP iterations per solve, max", "\u2013", "lower"),
    "mpc_steps": ("MPC steps", "count", None),
    "qp_failures": ("QP failures", "count", "lower"),
    "fallbacks": ("fallbacks", "count", "lower"),
    "completed": ("completed", "", "true"),
    "termination": ("termination", "", None),
    "distance_m": ("distance", "m", None),
    "sim_time_s": ("simulated time", "s", None),
    "wall_time_s": ("wall time", "s", "lower"),
    "closed_loop_cost": ("closed-loop tracking cost (common weights)", "\u2013", "lower"),
}
# A row's best value is highlighted only when it beats the next-best compared
# run by more than this fraction of the larger magnitude: 0.5 % between two
# runs is noise, not a result.
BEST_THRESHOLD = 0.05
# Notes under the metrics table, shown when the row is present.
METRIC_NOTES = {
    "qp_iterations.mean": (
        "<b>QP iterations</b> count the active-set changes a solve needs after its warm start "
        "(the previous step's active set and solution). 0 means the warm-started active set was "
        "already optimal and the solve was one factorisation; a mean of 0.00995 over 201 steps "
        "is 2 changes in the whole run."),
    "step_time_us.max": (
        "<b>Max times</b> are one step each, usually the first (cold caches, first use of the "
        "workspace) or one the operating system preempted on a loaded machine; they are not "
        "compared. p50 and p99 are the figures to hold against the sample time."),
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
code { font-size: 0.95em; }
td, th { overflow-wrap: normal; word-break: normal; hyphens: manual; }
td code, th code, .settings td:first-child { white-space: nowrap; }
.settings-wrap { overflow-x: auto; } .defaults { margin-top: 0.8em; }
#what-this-shows { max-width: 60em; line-height: 1.45; }
#what-this-shows li { margin-bottom: 0.3em; }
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
    runner_up = max((s for s in scores if s != top), default=top)
    if not clearly_different(top, runner_up):
        return []
    return [i for (i, _), s in zip(candidates, scores) if s == top]


def relative_difference(a, b):
    """|a - b| over the larger magnitude (0 when both are 0)."""
    scale = max(abs(a), abs(b))
    return abs(a - b) / scale if scale > 0.0 else 0.0


def clearly_different(a, b):
    return relative_difference(a, b) > BEST_THRESHOLD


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


# The generated key reference (`fmpc keys`): its `default` column is what
# "differs from the defaults" compares against. Looked for next to the script.
KEYS_FILES = (os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "scenario_keys.md"),
              os.path.join(os.path.dirname(os.path.abspath(__file__)), "docs", "scenario_keys.md"))


def load_defaults(paths=KEYS_FILES):
    """{key: default text} from docs/scenario_keys.md, or {} when not found."""
    for path in paths:
        try:
            with open(path, encoding="utf-8") as f:
                lines = f.read().splitlines()
        except OSError:
            continue
        defaults = {}
        for line in lines:
            cells = [c.strip() for c in line.split(" | ")]
            if len(cells) >= 3 and cells[0].startswith("| `") and cells[0].endswith("`"):
                defaults[cells[0][3:-1]] = cells[2]
        return defaults
    return {}


def is_default(value, default):
    """Does a settings value equal the key reference's default text?"""
    if isinstance(value, bool):
        return default in ("true", "false") and (default == "true") == value
    if isinstance(value, (int, float)):
        try:
            return float(default) == float(value)
        except ValueError:
            return False
    if isinstance(value, (list, dict)):
        return default == json.dumps(value)
    if value is None:
        return default in ("", '""')
    return default.strip('"') == str(value)


def section_applies(section, runs, settings):
    """(applies, why not): settings sections that cannot affect these runs are left out."""
    controllers = [run.controller for run in runs]
    if section == "maneuver" and not any(run.open_loop for run in runs):
        return False, "the open-loop manoeuvre (no open-loop run here)"
    if section == "controller.fmpc" and not any(c.startswith("fmpc") for c in controllers):
        return False, "FMPC weights (no FMPC run here)"
    if section == "controller.ltv" and not any(c.startswith("ltv") for c in controllers):
        return False, "LTV MPC weights (no LTV MPC run here)"
    if section == "disturbance":
        d = settings.get("disturbance") or {}
        if not any(_number(d.get(k)) for k in ("side_force", "yaw_moment")):
            return False, "disturbance timing (no side force or yaw moment)"
    return True, ""


def _section_of(key):
    """'controller.fmpc.q_e' -> 'controller.fmpc'; 'road.mu' -> 'road'; 'name' -> 'scenario'."""
    parts = key.split(".")
    if len(parts) == 1:
        return "scenario"
    if parts[0] == "controller" and len(parts) > 2 and parts[1] in ("fmpc", "ltv"):
        return ".".join(parts[:2])
    return parts[0]


def _settings_table(name, rows, with_default):
    head = "<th>default</th>" if with_default else ""
    out = [f'<table class="settings-group"><thead><tr><th colspan="{3 if with_default else 2}">'
           f"{html.escape(name)}</th></tr>"
           f"<tr><th>key</th><th>value</th>{head}</tr></thead><tbody>"]
    for key, value, default in rows:
        cell = f"<td>{html.escape(default)}</td>" if with_default else ""
        out.append(f"<tr><td><code>{html.escape(key)}</code></td>"
                   f"<td>{html.escape(format_value(value))}</td>{cell}</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def settings_section(settings, runs=(), defaults=None):
    """What differs from the defaults first (one table), then the other
    settings of the sections that apply, folded; sections that cannot affect
    these runs are named, not listed."""
    if not settings:
        return '<p class="note">No settings recorded in summary.json.</p>'
    defaults = load_defaults() if defaults is None else defaults
    changed, rest, skipped = [], {}, {}
    for key, value in flatten(settings):
        section = _section_of(key)
        applies, why = section_applies(section, runs, settings)
        if not applies:
            skipped[section] = why
            continue
        default = defaults.get(key)
        if default is not None and not is_default(value, default):
            changed.append((key, value, default))
        else:
            rest.setdefault(section, []).append((key, value, ""))
    out = ['<div class="settings-wrap">']
    if defaults:
        out.append('<h3 id="settings-changed">Differs from the defaults</h3>')
        out.append(_settings_table("setting", changed, True) if changed else
                   '<p class="note">Every setting is at its default.</p>')
        out.append('<details class="defaults"><summary>The other settings (at their defaults)</summary>')
    out.append('<div class="settings">')
    out += [_settings_table(name, rows, False) for name, rows in rest.items()]
    out.append("</div>")
    if defaults:
        out.append("</details>")
    else:
        out.append('<p class="note">docs/scenario_keys.md not found: the defaults are unknown, '
                   "so every setting is listed.</p>")
    if skipped:
        out.append('<p class="note">Not shown, as they do not apply: ' + "; ".join(
            f"<code>{html.escape(k)}</code> ({html.escape(v)})" for k, v in skipped.items()) + ".</p>")
    out.append("</div>")
    return "".join(out)


# The headline metrics of "what this shows", in order: key, what a lower value means.
HEADLINE = (
    ("rms_lateral_error_m", "RMS lateral error"),
    ("max_lateral_error_m", "largest lateral error"),
    ("rms_heading_error_rad", "RMS heading error"),
    ("rms_speed_error_mps", "RMS speed error"),
    ("peak_vy_ratio", "peak |v_y| relative to its limit"),
    ("peak_yaw_rate_ratio", "peak yaw rate relative to its limit"),
    ("solve_time_us.p99", "p99 QP solve time"),
)
# The paper's claims (§V, docs/results.md), as "the FMPC (or LTV MPC) has the lower value".
PAPER_CLAIMS = (
    ("rms_lateral_error_m", "fmpc", "the FMPC has the smaller lateral error"),
    ("rms_heading_error_rad", "fmpc", "the FMPC has the smaller heading error"),
    ("rms_speed_error_mps", "ltv", "the LTV MPC tracks the speed slightly better"),
    ("peak_vy_ratio", "fmpc", "the FMPC stays farther from the v_y limit"),
    ("peak_yaw_rate_ratio", "fmpc", "the FMPC stays farther from the yaw-rate limit"),
)
PAIRS = (("fmpc_paper", "ltv_paper"), ("fmpc", "ltv"))


def _compared(runs, key):
    """[(run, value)] of the runs whose metric `key` is compared (best_runs' rules)."""
    out = []
    for run in runs:
        value = _number(dict(flatten(run.metrics)).get(key))
        if value is None or run.metrics.get("completed") is False:
            continue
        if run.open_loop and key.split(".")[0] in CONTROLLER_METRICS:
            continue
        out.append((run, value))
    return out


def amount(value, unit):
    """'0.0046 rad (0.26°)', '0.0654 m', '0.494' (ratios): for sentences."""
    text = f"{value:.3g}"
    if unit == "rad":
        return f"{text} rad ({math.degrees(value):.2g}\u00b0)"
    return text if unit in ("", "\u2013") else f"{text} {unit}"


def _winner_sentence(key, what, runs):
    pairs = sorted(_compared(runs, key), key=lambda rv: rv[1])
    if len(pairs) < 2:
        return None
    unit = unit_of(key)
    (best, v0), (second, v1) = pairs[0], pairs[1]
    values = f"{amount(v0, unit)} against {amount(v1, unit)} for {second.label}"
    if not clearly_different(v0, v1):
        return (f"{what}: no clear winner, the best two are within {100 * BEST_THRESHOLD:.0f} % "
                f"({html.escape(best.label)} {html.escape(values)}).")
    return (f"{what}: <b>{html.escape(best.label)}</b>, {100 * relative_difference(v0, v1):.0f} % lower "
            f"({html.escape(values)}).")


def _claim_sentences(runs):
    """{pair title: [sentence]} for each FMPC / LTV MPC pair of the folder."""
    by_name = {run.controller: run for run in runs}
    out = {}
    for fmpc_name, ltv_name in PAIRS:
        if fmpc_name not in by_name or ltv_name not in by_name:
            continue
        pair = {"fmpc": by_name[fmpc_name], "ltv": by_name[ltv_name]}
        sentences = out.setdefault(f"{pair['fmpc'].label} against {pair['ltv'].label}", [])
        for key, claimed, claim in PAPER_CLAIMS:
            got = dict(_compared(pair.values(), key))
            if len(got) < 2:
                continue
            f, l = got[pair["fmpc"]], got[pair["ltv"]]
            winner = "fmpc" if f < l else "ltv"
            if not clearly_different(f, l):
                verdict = f"not resolved here: within {100 * BEST_THRESHOLD:.0f} %"
            elif winner == claimed:
                verdict = "holds"
            else:
                verdict = "<b>differs</b>: here the other controller is lower"
            unit = unit_of(key)
            sentences.append(f"{html.escape(claim)}: {verdict} ({html.escape(amount(f, unit))} "
                             f"against {html.escape(amount(l, unit))}).")
    return out


def what_this_shows(runs):
    """A short generated paragraph: who wins which headline metric by how much,
    and where the paper's claims hold or differ. None without metrics."""
    items = [s for s in (_winner_sentence(k, w, runs) for k, w in HEADLINE) if s]
    if not items:
        return None
    claims = _claim_sentences(runs)
    out = ['<div id="what-this-shows"><h2 id="what-this-shows-title">What this shows</h2>',
           f'<p class="note">Generated from the metrics below; lower is better for each, and a '
           f'difference of {100 * BEST_THRESHOLD:.0f} % or less is called no clear winner.</p><ul>']
    out += [f"<li>{item}</li>" for item in items]
    out.append("</ul>")
    for title, sentences in claims.items():
        out.append(f"<p>The paper's claims (its \u00a7V; docs/results.md explains the differences), "
                   f"{html.escape(title)}:</p><ul>")
        out += [f"<li>{c}</li>" for c in sentences]
        out.append("</ul>")
    out.append("</div>")
    return "".join(out)


def metric_notes(runs):
    keys = {k for run in runs for k, _ in flatten(run.metrics)}
    notes = [text for key, text in METRIC_NOTES.items() if key in keys]
    return "".join(f'<p class="note">{n}</p>' for n in notes)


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
    shows = what_this_shows(results.runs)
    parts.append('<p class="note">' + ('<a href="#what-this-shows">What this shows</a> \u00b7 ' if shows else "")
                 + '<a href="#runs">Runs</a> \u00b7 <a href="#metrics">Metrics</a> \u00b7 '
                 '<a href="#figures">Figures</a> \u00b7 <a href="#settings">Settings</a> '
                 "(scenario, vehicle, controllers)</p>")
    if summary.get("description"):
        parts.append(f'<p class="description">{html.escape(str(summary["description"]))}</p>')
    if results.summary is None:
        parts.append('<p class="warn">summary.json not found: settings and metrics are not available; '
                     "the figures come from the CSV files.</p>")
    if results.reference is None:
        parts.append('<p class="note">reference.csv not found: the path figure has no reference.</p>')
    if shows:
        parts.append(shows)
    parts.append('<h2 id="runs-title">Runs</h2>')
    parts.append(runs_section(results, colours))
    parts.append('<h2 id="metrics-title">Metrics</h2>')
    if any(run.metrics for run in results.runs):
        parts.append(metrics_table(results.runs, colours))
        parts.append('<p class="note">Highlighted: the best value of a row (lower errors, ratios, '
                     "rates, times and counts) when it beats the next-best run by more than "
                     f"{100 * BEST_THRESHOLD:.0f} %; closer values are not highlighted. Runs that did "
                     "not complete are not compared; open-loop runs are not compared on solver "
                     "metrics; max times are not compared. Ratios above 1 (limit exceeded) in red.</p>")
        parts.append(metric_notes(results.runs))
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
    parts.append(settings_section(summary.get("settings"), results.runs))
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
