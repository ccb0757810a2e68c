"""The figure set of a results folder (docs/figures.md), drawn with matplotlib/Agg.

Each builder takes the Results and returns a matplotlib Figure, or None when
the figure does not apply (no closed-loop run for the solve-time figure). All
compared runs are overlaid in one colour per controller; 1 ms data is reduced
to at most `MAX_POINTS` per trace by a min/max envelope, which keeps every peak
(the FMPC torque spike at the curvature jump survives decimation).
"""

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# Envelope buckets per time trace: 2 points per bucket, so at most ~2400
# points per line whatever the run length (10 s or a 90 s lap at 1 ms).
MAX_BUCKETS = 1200
# Stride-decimated points of a path trace (smooth, so no envelope needed).
MAX_PATH_POINTS = 6000
PNG_DPI = 110

COLOURS = {"fmpc": "#1f77b4", "ltv": "#d62728", "fmpc_paper": "#6baed6", "ltv_paper": "#fc9272",
           "fmpc_paper_held": "#2ca02c", "nmpc_rti": "#e6550d", "open_loop": "#555555"}
CYCLE = ("#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#ff7f0e")
REFERENCE_COLOUR = "#000000"
LIMIT_STYLE = {"linestyle": (0, (4, 3)), "linewidth": 0.9, "alpha": 0.8}
WHEELS = (("fl", "front left"), ("fr", "front right"), ("rl", "rear left"), ("rr", "rear right"))

plt.rcParams.update({
    "figure.dpi": PNG_DPI,
    "font.size": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.titlesize": 10,
    "legend.fontsize": 8,
    "legend.framealpha": 0.85,
    "lines.linewidth": 1.2,
    "svg.fonttype": "path",  # glyphs as paths: the SVG needs no font
    "svg.hashsalt": "fmpc",  # stable element ids: same data, same file
    "path.simplify": True,
})


def envelope_indices(y, buckets=MAX_BUCKETS):
    """Indices of a min/max envelope of y: first, last, and per bucket of
    consecutive samples the arg-min and arg-max, in increasing order. Every
    local extreme that is the extreme of its bucket is kept; NaN samples are
    kept only where a whole bucket is NaN (a gap stays a gap)."""
    n = len(y)
    if n <= 2 * buckets:
        return np.arange(n)
    size = -(-n // buckets)
    padded = np.concatenate([y, np.full(size * buckets - n, y[-1])]).reshape(buckets, size)
    finite = np.isfinite(padded)
    lo = np.where(finite, padded, np.inf).argmin(axis=1)
    hi = np.where(finite, padded, -np.inf).argmax(axis=1)
    offsets = np.arange(buckets) * size
    idx = np.concatenate([[0, n - 1], offsets + lo, offsets + hi])
    return np.unique(np.minimum(idx, n - 1))


def stride_indices(n, points=MAX_PATH_POINTS):
    step = max(1, -(-n // points))
    idx = np.arange(0, n, step)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


def colour_of(results):
    colours, extra = {}, iter(CYCLE * 4)
    for run in results.runs:
        if run.controller not in colours:
            colours[run.controller] = COLOURS.get(run.controller) or next(extra)
    return colours


def _trace(ax, t, y, **kw):
    idx = envelope_indices(y)
    return ax.plot(t[idx], y[idx], **kw)


def _legend(ax, **kw):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc=kw.pop("loc", "best"), **kw)


def _time_axes(axes):
    for ax in np.atleast_1d(axes).ravel():
        ax.set_xlabel("time t [s]")


def _closed_loop(results):
    return [run for run in results.runs if not run.open_loop]


def fig_path(results):
    fig, ax = plt.subplots(figsize=(8.0, 6.0), layout="constrained")
    ref = results.reference
    if ref is not None:
        x, y, psi = ref["x"], ref["y"], ref["psi"]
        wl, wr = ref["width_left"], ref["width_right"]
        ok = np.isfinite(wl) & np.isfinite(wr)
        if ok.any():
            idx = stride_indices(int(ok.sum()))
            xs, ys, ps = x[ok][idx], y[ok][idx], psi[ok][idx]
            lx, ly = xs - wl[ok][idx] * np.sin(ps), ys + wl[ok][idx] * np.cos(ps)
            rx, ry = xs + wr[ok][idx] * np.sin(ps), ys - wr[ok][idx] * np.cos(ps)
            ax.fill(np.r_[lx, rx[::-1]], np.r_[ly, ry[::-1]], color="#d9d9d9", alpha=0.6,
                    linewidth=0, label="road corridor")
            ax.plot(lx, ly, color="#8c8c8c", linewidth=0.7)
            ax.plot(rx, ry, color="#8c8c8c", linewidth=0.7)
        idx = stride_indices(len(x))
        ax.plot(x[idx], y[idx], color=REFERENCE_COLOUR, linestyle="--", linewidth=1.0,
                label="reference path")
    colours = colour_of(results)
    for run in results.runs:
        idx = stride_indices(run.table.rows)
        ax.plot(run["x"][idx], run["y"][idx], color=colours[run.controller], label=run.label)
        ax.plot(run["x"][0], run["y"][0], "o", color=colours[run.controller], markersize=4)
        ax.plot(run["x"][-1], run["y"][-1], "s", color=colours[run.controller], markersize=4)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Path in the plane (o start, \u25a0 end)")
    _legend(ax)
    return fig


def fig_lateral_error(results):
    fig, ax = plt.subplots(figsize=(8.0, 4.0), layout="constrained")
    colours = colour_of(results)
    for run in results.runs:
        _trace(ax, run["t"], run["e"], color=colours[run.controller], label=run.label)
    ax.axhline(0.0, color=REFERENCE_COLOUR, linewidth=0.6)
    ax.set_ylabel("lateral error e [m] (+ left)")
    ax.set_title("Lateral error: distance of the CG from the reference path")
    _time_axes(ax)
    _legend(ax)
    return fig


def _with_reference(results, column, ref_column, scale, ylabel, err_column, err_label, title):
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True, layout="constrained",
                                      height_ratios=(2, 1))
    colours = colour_of(results)
    for run in results.runs:
        c = colours[run.controller]
        _trace(top, run["t"], run[ref_column] * scale, color=c, linestyle="--", linewidth=0.9,
               alpha=0.8)
        _trace(top, run["t"], run[column] * scale, color=c, label=run.label)
        _trace(bottom, run["t"], run[err_column] * scale, color=c, label=run.label)
    top.plot([], [], color=REFERENCE_COLOUR, linestyle="--", linewidth=0.9, label="reference (dashed)")
    top.set_ylabel(ylabel)
    bottom.set_ylabel(err_label)
    bottom.axhline(0.0, color=REFERENCE_COLOUR, linewidth=0.6)
    top.set_title(title)
    _time_axes(bottom)
    _legend(top)
    return fig


def fig_yaw(results):
    return _with_reference(results, "psi", "psi_ref", 180.0 / math.pi, "yaw \u03c8 [deg]",
                           "heading_error", "heading error \u03c8\u0303 [deg]",
                           "Yaw: actual \u03c8 and reference \u03c8_p + \u03c8_pv")


def fig_speed(results):
    return _with_reference(results, "v_tangential", "v_ref", 1.0, "tangential speed V [m/s]",
                           "speed_error", "speed error \u1e7d [m/s]",
                           "Tangential speed: actual V and reference v_r(s)")


def fig_vy_yaw_rate(results):
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True, layout="constrained")
    colours = colour_of(results)
    for run in results.runs:
        c = colours[run.controller]
        for ax, col, lim in ((top, "vy", "vy_limit"), (bottom, "yaw_rate", "yaw_rate_limit")):
            _trace(ax, run["t"], run[col], color=c, label=run.label)
            limit = run[lim]
            if np.any(np.isfinite(limit) & (limit > 0.0)):
                _trace(ax, run["t"], limit, color=c, **LIMIT_STYLE)
                _trace(ax, run["t"], -limit, color=c, **LIMIT_STYLE)
    for ax in (top, bottom):
        ax.plot([], [], color=REFERENCE_COLOUR, **LIMIT_STYLE, label="\u00b1 limit (dashed)")
    top.set_ylabel("lateral velocity v_y [m/s]")
    bottom.set_ylabel("yaw rate \u03b3 [rad/s]")
    top.set_title("Lateral velocity and yaw rate with their limits \u00b1v_y,max and \u00b1\u03b3_max")
    _time_axes(bottom)
    _legend(top)
    _legend(bottom)
    return fig


def _four_wheels(results, prefix, scale, unit_label, title):
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.0), sharex=True, layout="constrained")
    colours = colour_of(results)
    for ax, (wheel, name) in zip(axes.ravel(), WHEELS):
        for run in results.runs:
            _trace(ax, run["t"], run[f"{prefix}_{wheel}"] * scale, color=colours[run.controller],
                   label=run.label)
        ax.set_title(f"{name} ({wheel.upper()})")
        ax.set_ylabel(unit_label)
    _time_axes(axes[1])
    _legend(axes[0, 0])
    fig.suptitle(title)
    return fig


def fig_steering(results):
    return _four_wheels(results, "delta", 180.0 / math.pi, "road-wheel angle \u03b4 [deg]",
                        "Road-wheel steering angles (actual)")


def fig_torques(results):
    return _four_wheels(results, "torque", 1.0, "wheel torque T [N m]", "Wheel torques (actual)")


def fig_forces(results):
    fig, axes = plt.subplots(3, 1, figsize=(8.0, 7.5), sharex=True, layout="constrained")
    colours = colour_of(results)
    rows = (("fx", "F_x [N]"), ("fy", "F_y [N]"), ("mz", "M_z [N m]"))
    any_cmd = False
    for run in results.runs:
        c = colours[run.controller]
        for ax, (col, label) in zip(axes, rows):
            if not run.open_loop:
                _trace(ax, run["t"], run[col + "_cmd"], color=c, linestyle="--", linewidth=0.9)
            _trace(ax, run["t"], run[col], color=c, label=run.label if col == "fx" else None)
            ax.set_ylabel(label)
        any_cmd = any_cmd or not run.open_loop
    if any_cmd:
        axes[0].plot([], [], color=REFERENCE_COLOUR, linestyle="--", linewidth=0.9, label="commanded (dashed)")
    axes[0].set_title("Global forces at the CG: commanded to the allocation vs achieved by the tyres")
    _time_axes(axes[-1])
    _legend(axes[0])
    return fig


def fig_solve_time(results):
    runs = _closed_loop(results)
    if not runs:
        return None
    fig, (left, right) = plt.subplots(1, 2, figsize=(10.0, 4.2), layout="constrained",
                                      width_ratios=(3, 2))
    colours = colour_of(results)
    all_us = []
    for run in runs:
        c = colours[run.controller]
        steps = run["mpc_step"] == 1.0
        t, us = run["t"][steps], run["solve_time_us"][steps]
        if us.size == 0:
            continue
        left.plot(t, us, ".", color=c, markersize=2.5, label=run.label)
        failed = np.array([s != "solved" for s, k in zip(run["status"], steps) if k], dtype=bool)
        fallback = run["fallback"][steps] == 1.0
        bad = failed | fallback
        if bad.any():
            left.plot(t[bad], us[bad], "x", color=c, markersize=6,
                      label=f"{run.label}: not solved / fallback ({int(bad.sum())})")
        finite = np.sort(us[np.isfinite(us)])
        if finite.size == 0:
            continue
        all_us.append(finite)
        cdf = np.arange(1, finite.size + 1) / finite.size
        right.step(finite, cdf, where="post", color=c, label=run.label)
        for q, style in ((50, ":"), (99, "--")):
            v = float(np.percentile(finite, q))
            right.axvline(v, color=c, linestyle=style, linewidth=0.9)
            right.annotate(f"p{q} {v:.3g} \u00b5s", (v, q / 100.0), xytext=(3, -10 if q == 99 else 4),
                           textcoords="offset points", fontsize=7, color=c)
    left.set_xlabel("time t [s]")
    left.set_ylabel("QP solve time [\u00b5s]")
    left.set_title("Solve time per MPC step")
    right.set_xlabel("QP solve time [\u00b5s]")
    right.set_ylabel("fraction of MPC steps, CDF [-]")
    right.set_title("Distribution (dotted p50, dashed p99)")
    right.set_ylim(0.0, 1.02)
    if all_us:
        joined = np.concatenate(all_us)
        lo, hi = joined[joined > 0].min(initial=np.inf), joined.max()
        if np.isfinite(lo) and hi / lo > 20.0:
            right.set_xscale("log")
            left.set_yscale("log")
    _legend(left, loc="upper right")
    _legend(right, loc="lower right")
    return fig


# (file stem, caption, builder) in report order.
FIGURES = (
    ("path", "Path in the plane: reference, road corridor and each vehicle's CG trace.", fig_path),
    ("lateral_error", "Lateral error e over time (paper Fig. 3).", fig_lateral_error),
    ("yaw", "Yaw \u03c8 against the reference \u03c8_p + \u03c8_pv, and the heading error (paper Fig. 4).", fig_yaw),
    ("speed", "Tangential speed V against the reference v_r, and the speed error (paper Fig. 5).", fig_speed),
    ("vy_yaw_rate", "Lateral velocity v_y and yaw rate \u03b3 with their limits (paper Fig. 6).", fig_vy_yaw_rate),
    ("steering", "Road-wheel steering angles of the four wheels, in degrees (paper Fig. 7).", fig_steering),
    ("torques", "Wheel torques of the four wheels (paper Fig. 8).", fig_torques),
    ("forces", "Global forces F_x, F_y, M_z commanded (dashed) and achieved (solid).", fig_forces),
    ("solve_time", "QP solve time per MPC step and its distribution with p50 and p99 (closed-loop runs only).", fig_solve_time),
)
FORMATS = ("png", "svg")


def _save(fig, directory, stem, formats):
    """Writes stem.<fmt> under a temporary name, then renames it into place."""
    written = []
    for fmt in formats:
        final = os.path.join(directory, f"{stem}.{fmt}")
        tmp = os.path.join(directory, f".{stem}.{fmt}.tmp")
        metadata = {"Date": None} if fmt == "svg" else {"Software": None}
        try:
            fig.savefig(tmp, format=fmt, dpi=PNG_DPI, metadata=metadata)
            os.replace(tmp, final)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        written.append(final)
    return written


def write_figures(results, formats=FORMATS, log=None):
    """Draws the figure set into <dir>/figures/. Returns [(stem, caption)] of
    the figures written; removes stale files of figures that no longer apply."""
    directory = os.path.join(results.directory, "figures")
    os.makedirs(directory, exist_ok=True)
    produced = []
    for stem, caption, build in FIGURES:
        fig = build(results)
        if fig is None:
            for fmt in FORMATS:
                stale = os.path.join(directory, f"{stem}.{fmt}")
                if os.path.exists(stale):
                    os.remove(stale)
            continue
        try:
            files = _save(fig, directory, stem, formats)
        finally:
            plt.close(fig)
        if log:
            log(" ".join(files))
        produced.append((stem, caption))
    return produced
