"""The figure set of a results folder (docs/figures.md), drawn with matplotlib/Agg.

Each builder takes the Results and a Style and returns a matplotlib Figure, or
None when the figure does not apply (no closed-loop run for the solve-time
figure). All compared runs are overlaid, each controller with its own colour,
line style, width and z-order (RUN_STYLES). 1 ms data is reduced to at most
~2 * MAX_BUCKETS points per trace by a min/max envelope, which keeps every
peak.

Speed (docs/performance.md, "Figures"): the time goes into matplotlib's text
and layout work, not into the lines. So the layout is fixed margins in inches
(no constrained layout, which measures every tick label twice per save), each
figure is drawn once per requested format (PNG by default, SVG on request),
and the figures are drawn in parallel by forked worker processes that share
the loaded Results.
"""

import math
import multiprocessing
import os
import signal
from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

# Envelope buckets per time trace: 2 points per bucket, so at most ~2400
# points per line whatever the run length (10 s or a 90 s lap at 1 ms).
MAX_BUCKETS = 1200
# Stride-decimated points of a path trace (smooth, so no envelope needed).
MAX_PATH_POINTS = 6000
PNG_DPI = 110
# zlib level of the PNGs: the default 6 spent a quarter of the drawing time in
# the encoder; 1 makes them about a tenth larger (docs/performance.md).
PNG_COMPRESS_LEVEL = 1
DEG = 180.0 / math.pi

# Draw order by purpose (docs/figures.md, "Line styles and z-order"): the road
# and the references at the bottom, then the open-loop manoeuvre, then the
# full controllers (thick: what fmpc ships), then the paper-faithful runs
# (thin, on top: a thin line inside a thick one of the same colour family
# reads as "these two coincide", and neither hides the other). Within a layer
# dashed and dash-dotted lines lie above the solid one, so the solid line shows
# through their gaps where two runs coincide.
Z_ROAD, Z_REFERENCE, Z_OPEN_LOOP, Z_FULL, Z_PAPER, Z_MARKERS = 1, 2, 3, 4, 6, 8


@dataclass(frozen=True)
class RunStyle:
    colour: str
    linestyle: object
    linewidth: float
    zorder: float


RUN_STYLES = {
    "fmpc": RunStyle("#1f77b4", "-", 2.4, Z_FULL),
    "ltv": RunStyle("#d62728", (0, (5, 2)), 2.4, Z_FULL + 0.2),
    "fmpc_paper": RunStyle("#6baed6", "-", 0.9, Z_PAPER),
    "ltv_paper": RunStyle("#fc9272", (0, (5, 2)), 0.9, Z_PAPER + 0.2),
    "fmpc_paper_held": RunStyle("#2ca02c", (0, (6, 2, 1, 2)), 0.9, Z_PAPER + 0.4),
    "nmpc_rti": RunStyle("#e6550d", (0, (3, 1, 1, 1)), 1.8, Z_FULL + 0.4),
    "nmpc": RunStyle("#7f2704", (0, (1, 1)), 2.0, Z_FULL + 0.6),
    "open_loop": RunStyle("#555555", (0, (1, 1.5)), 1.2, Z_OPEN_LOOP),
}
COLOURS = {name: s.colour for name, s in RUN_STYLES.items()}
CYCLE = ("#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#ff7f0e")
CYCLE_LINESTYLES = ("-", (0, (5, 2)), (0, (6, 2, 1, 2)), (0, (1, 1.5)))
REFERENCE_COLOUR = "#000000"
LIMIT_STYLE = {"color": "#444444", "linestyle": (0, (4, 3)), "linewidth": 0.8, "zorder": Z_REFERENCE}
# A run's reference: a wide pale band in the run's colour under its trace.
REFERENCE_BAND = {"linewidth": 4.0, "alpha": 0.25, "solid_capstyle": "butt", "zorder": Z_REFERENCE}
WHEELS = (("fl", "front left"), ("fr", "front right"), ("rl", "rear left"), ("rr", "rear right"))
# A wheel whose trace stays within this of zero in every run is "not used"
# (rear steering of a front-steered car): its panel is left out and said so.
UNUSED_WHEEL_TOL = 1e-9
# A path whose ends are closer than this is a closed track: traces against station.
CLOSED_PATH_TOL_M = 1.0

SCREEN_RC = {
    "figure.dpi": PNG_DPI,
    "font.size": 10,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.titlesize": 10.5,
    "legend.fontsize": 9,
    "legend.framealpha": 0.85,
    "lines.linewidth": 1.2,
    "svg.fonttype": "path",  # glyphs as paths: the SVG needs no font
    "svg.hashsalt": "fmpc",  # stable element ids: same data, same file
    "pdf.fonttype": 42,
    "path.simplify": True,
}
PAPER_RC = dict(SCREEN_RC, **{
    "font.family": "serif",
    "font.size": 8,
    "axes.titlesize": 8,
    "axes.labelsize": 8,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 7.5,
    "ytick.labelsize": 7.5,
    "lines.linewidth": 1.0,
})


@dataclass(frozen=True)
class Style:
    """How a figure set looks: `screen` (the report) or `paper` (docs/figures.md)."""
    name: str
    width: float  # in
    height_scale: float  # of the screen heights
    margins: tuple  # (left, right, bottom, top) in inches
    titles: bool
    rc: dict = field(default_factory=dict)


SCREEN = Style("screen", 8.0, 1.0, (0.95, 0.2, 0.55, 0.4), True, SCREEN_RC)
# Two-column page: 3.5 in wide, serif, no titles (the caption names the figure).
PAPER = Style("paper", 3.5, 0.62, (0.7, 0.08, 0.4, 0.3), False, PAPER_RC)  # top: the legend row
STYLES = {"screen": SCREEN, "paper": PAPER}
plt.rcParams.update(SCREEN_RC)  # builders called directly (tests) draw as on screen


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


def run_styles(results, style=None):
    """controller -> RunStyle; unknown controllers get the next colour and dash.
    The paper style shows two runs: FMPC dark blue solid, LTV MPC dark red dashed."""
    styles, k = {}, 0
    for run in results.runs:
        if run.controller in styles:
            continue
        if style is not None and style.name == "paper":
            family = "ltv" if run.controller.startswith("ltv") else "fmpc"
            styles[run.controller] = RunStyle(COLOURS[family], RUN_STYLES[family].linestyle, 1.1,
                                              RUN_STYLES[family].zorder)
        elif run.controller in RUN_STYLES:
            styles[run.controller] = RUN_STYLES[run.controller]
        else:
            styles[run.controller] = RunStyle(CYCLE[k % len(CYCLE)],
                                              CYCLE_LINESTYLES[k % len(CYCLE_LINESTYLES)], 1.3,
                                              Z_FULL + 0.5 + 0.01 * k)
            k += 1
    return styles


def colour_of(results):
    return {c: s.colour for c, s in run_styles(results).items()}


def _line_kw(style):
    return {"color": style.colour, "linestyle": style.linestyle, "linewidth": style.linewidth,
            "zorder": style.zorder}


def unwrap_angle(angle):
    """Continuous angle (rad): np.unwrap that keeps NaN gaps."""
    out = np.array(angle, dtype=float)
    ok = np.isfinite(out)
    if ok.sum() > 1:
        out[ok] = np.unwrap(out[ok])
    return out


def follow_angle(angle, continuous_ref):
    """The angle moved by whole turns to lie within pi of a continuous reference."""
    return continuous_ref + np.angle(np.exp(1j * (angle - continuous_ref)))


# ---- axes: time, or station on a closed track --------------------------------------------------

def lap_length(results):
    """Length of a closed reference path (its ends meet), else None."""
    ref = results.reference
    if ref is None or ref.rows < 3:
        return None
    gap = math.hypot(ref["x"][-1] - ref["x"][0], ref["y"][-1] - ref["y"][0])
    length = float(ref["s"][-1] - ref["s"][0])
    return length if gap < CLOSED_PATH_TOL_M and length > 10.0 * CLOSED_PATH_TOL_M else None


def station_unwrapped(s, length):
    """Station counted on over laps: s wraps from length to 0 at the finish line."""
    laps = np.cumsum(np.r_[0.0, np.diff(s)] < -0.5 * length)
    return s + length * laps


@dataclass
class Axis:
    """The x axis of the trace figures."""
    label: str
    values: object  # run -> array

    def __call__(self, run):
        return self.values(run)


def x_axis(results):
    """Time, or the station on a closed track (where a lap is read by place)."""
    length = lap_length(results)
    if length is None:
        return Axis("time t [s]", lambda run: run["t"])
    return Axis("station s [m] (closed track)", lambda run: station_unwrapped(run["s"], length))


# ---- layout: fixed margins in inches ---------------------------------------------------------

def new_figure(style, nrows=1, ncols=1, height=4.0, width=None, gap_h=0.15, gap_w=0.9,
               panel_titles=False, right_extra=0.0, **kw):
    """A figure with fixed margins (style.margins, in inches) and gaps between
    panels of gap_h / gap_w inches; the same for every run length and value
    range, and drawn without a layout engine. panel_titles: every panel has a
    title (room above the top row also without figure titles); right_extra:
    inches kept free on the right (a colour bar)."""
    w = (width or style.width) if style.name == "screen" else style.width
    h = height * style.height_scale
    left, right, bottom, top = style.margins
    right += right_extra
    if style.titles and panel_titles:
        top += 0.3  # the figure title above the panel titles
    if not style.titles:
        gap_h = min(gap_h, 0.3 if panel_titles else 0.12)
        gap_w = min(gap_w, 0.5)
        top += 0.2 if panel_titles else 0.0
    axes_h = (h - bottom - top - (nrows - 1) * gap_h) / nrows
    axes_w = (w - left - right - (ncols - 1) * gap_w) / ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(w, h), squeeze=False, **kw)
    fig.subplots_adjust(left=left / w, right=1.0 - right / w, bottom=bottom / h, top=1.0 - top / h,
                        hspace=gap_h / axes_h, wspace=gap_w / axes_w)
    return fig, axes


def _title(ax, style, text, **kw):
    """An axes title at a fixed height: an automatic one makes matplotlib measure
    every tick label of the axes on each draw (a third of the drawing time)."""
    if style.titles:
        ax.set_title(text, y=1.0, **kw)


def ylabel(ax, style, text):
    """The axis label; on the narrow paper column only its symbol and unit
    ("lateral error e [m] (+ left)" -> "e [m]")."""
    if style.name == "paper" and " [" in text:
        text = text[text.rfind(" ", 0, text.index(" [")) + 1:text.index("]") + 1]
    ax.set_ylabel(text)


def _trace(ax, x, y, **kw):
    idx = envelope_indices(y)
    return ax.plot(x[idx], y[idx], **kw)


def _legend(ax, style=SCREEN, **kw):
    """The legend in the axes; on the paper column one row above the panels
    (the panels are too narrow to hold it)."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    if style.name == "paper":
        ax.figure.legend(handles, labels, loc="upper center", ncol=len(handles), frameon=False,
                         bbox_to_anchor=(0.5, 1.0), borderaxespad=0.1, columnspacing=1.0,
                         handlelength=2.2)
    else:
        ax.legend(loc=kw.pop("loc", "best"), **kw)


def symmetric_ylim(ax, arrays, floor=1e-6):
    """Limits symmetric about zero with a 10 % margin: an error that stays on
    one side of zero is neither clipped nor pressed against the frame."""
    peak = max((float(np.nanmax(np.abs(a))) for a in arrays if np.isfinite(a).any()), default=0.0)
    peak = max(peak * 1.1, floor)
    ax.set_ylim(-peak, peak)


def _closed_loop(results):
    return [run for run in results.runs if not run.open_loop]


# ---- the figures ----------------------------------------------------------------------------

def _corridor(ax, ref):
    x, y, psi = ref["x"], ref["y"], ref["psi"]
    wl, wr = ref["width_left"], ref["width_right"]
    ok = np.isfinite(wl) & np.isfinite(wr)
    if not ok.any():
        return
    idx = stride_indices(int(ok.sum()))
    xs, ys, ps = x[ok][idx], y[ok][idx], psi[ok][idx]
    lx, ly = xs - wl[ok][idx] * np.sin(ps), ys + wl[ok][idx] * np.cos(ps)
    rx, ry = xs + wr[ok][idx] * np.sin(ps), ys - wr[ok][idx] * np.cos(ps)
    ax.fill(np.r_[lx, rx[::-1]], np.r_[ly, ry[::-1]], color="#d9d9d9", alpha=0.6, linewidth=0,
            label="road corridor", zorder=Z_ROAD)
    ax.plot(lx, ly, color="#8c8c8c", linewidth=0.7, zorder=Z_ROAD)
    ax.plot(rx, ry, color="#8c8c8c", linewidth=0.7, zorder=Z_ROAD)


def worst_point(results):
    """(run, index) of the largest |e| of the closed-loop runs, or None."""
    best = None
    for run in _closed_loop(results) or results.runs:
        e = np.abs(run["e"])
        if not np.isfinite(e).any():
            continue
        k = int(np.nanargmax(e))
        if best is None or e[k] > abs(best[0]["e"][best[1]]):
            best = (run, k)
    return best


def _path_lines(ax, results, styles, window=None):
    """Reference and CG traces; window = (x0, y0, half) keeps only points near (x0, y0)."""
    def pick(x, y):
        if window is None:
            return stride_indices(len(x))
        x0, y0, half = window
        return np.flatnonzero((np.abs(x - x0) < 2 * half) & (np.abs(y - y0) < 2 * half))

    ref = results.reference
    if ref is not None:
        idx = pick(ref["x"], ref["y"])
        ax.plot(ref["x"][idx], ref["y"][idx], color=REFERENCE_COLOUR, linestyle=(0, (2, 2)),
                linewidth=0.8, label="reference path", zorder=Z_REFERENCE)
    for run in results.runs:
        idx = pick(run["x"], run["y"])
        ax.plot(run["x"][idx], run["y"][idx], label=run.label, **_line_kw(styles[run.controller]))


def fig_path(results, style=SCREEN):
    fig, axes = new_figure(style, height=6.0)
    ax = axes[0, 0]
    styles = run_styles(results)
    if results.reference is not None:
        _corridor(ax, results.reference)
    _path_lines(ax, results, styles)
    for run in results.runs:
        c = styles[run.controller].colour
        ax.plot(run["x"][0], run["y"][0], "o", markerfacecolor="white", markeredgecolor=c,
                markersize=6, zorder=Z_MARKERS)
        ax.plot(run["x"][-1], run["y"][-1], "s", color=c, markersize=4, zorder=Z_MARKERS)
    ax.plot([], [], "o", markerfacecolor="white", markeredgecolor="#333333", label="start")
    ax.plot([], [], "s", color="#333333", markersize=4, label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    _title(ax, style, "Path in the plane (inset: the largest lateral error, magnified)")
    _inset_at_worst(ax, results, styles)
    _legend(ax, loc="upper left")
    return fig


def _inset_at_worst(ax, results, styles):
    worst = worst_point(results)
    if worst is None:
        return
    run, k = worst
    x0, y0, e = run["x"][k], run["y"][k], abs(run["e"][k])
    if not (np.isfinite(x0) and np.isfinite(y0)):
        return
    half = max(1.0, 6.0 * e)  # the error fills a sixth of the inset
    inset = ax.inset_axes([0.64, 0.04, 0.34, 0.34])
    _path_lines(inset, results, styles, window=(x0, y0, half))
    inset.plot(x0, y0, "x", color=styles[run.controller].colour, markersize=7, zorder=Z_MARKERS)
    inset.set_xlim(x0 - half, x0 + half)
    inset.set_ylim(y0 - half, y0 + half)
    inset.set_aspect("equal", adjustable="box")
    inset.tick_params(labelsize=7)
    inset.set_title(f"|e| = {e:.3g} m ({run.label})", fontsize=8, y=1.0)
    ax.indicate_inset_zoom(inset, edgecolor="#333333")


COLOURBAR_IN = 1.0  # right margin of the error map: bar, ticks and label
MAX_MAP_SEGMENTS = 1500  # coloured segments per run: one element each in an SVG


def fig_lateral_error_map(results, style=SCREEN):
    """|e| coloured along each run's CG trace (the closed-loop runs when there
    are any), one panel per run, one colour scale."""
    runs = _closed_loop(results) or results.runs
    ncols = min(len(runs), 2)
    nrows = -(-len(runs) // ncols)
    fig, axes = new_figure(style, nrows, ncols, height=3.6 * nrows + 0.5, width=9.0, gap_h=0.8,
                           gap_w=0.8, right_extra=COLOURBAR_IN)
    peak = max((float(np.nanmax(np.abs(r["e"]))) for r in runs if np.isfinite(r["e"]).any()),
               default=1.0)
    norm = matplotlib.colors.Normalize(0.0, peak or 1.0)
    worst = worst_point(results)
    for ax, run in zip(axes.ravel(), runs):
        idx = stride_indices(run.table.rows, MAX_MAP_SEGMENTS)
        pts = np.column_stack([run["x"][idx], run["y"][idx]])
        segments = np.stack([pts[:-1], pts[1:]], axis=1)
        lc = LineCollection(segments, cmap="viridis", norm=norm, linewidth=2.0)
        lc.set_array(np.abs(run["e"][idx][:-1]))
        ax.add_collection(lc)
        k = int(np.nanargmax(np.abs(run["e"]))) if np.isfinite(run["e"]).any() else 0
        ax.plot(run["x"][k], run["y"][k], "x", color="#d62728", markersize=8, zorder=Z_MARKERS,
                label=f"largest |e| = {abs(run['e'][k]):.3g} m")
        ax.autoscale_view()
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(run.label + (" (largest of all runs)" if worst and worst[0] is run else ""), y=1.0)
        _legend(ax, loc="upper left")
    for ax in axes.ravel()[len(runs):]:
        ax.set_visible(False)
    w, h = fig.get_size_inches()
    box = fig.subplotpars
    cax = fig.add_axes([1.0 - (COLOURBAR_IN - 0.15) / w, box.bottom, 0.15 / w, box.top - box.bottom])
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis"), cax=cax,
                       label="lateral error |e| [m]")
    bar.solids.set_rasterized(False)  # the SVG stays vector: no embedded image
    return fig


def fig_lateral_error(results, style=SCREEN):
    fig, axes = new_figure(style, height=4.0)
    ax = axes[0, 0]
    styles, x = run_styles(results, style), x_axis(results)
    for run in results.runs:
        _trace(ax, x(run), run["e"], label=run.label, **_line_kw(styles[run.controller]))
    ax.axhline(0.0, color=REFERENCE_COLOUR, linewidth=0.6, zorder=Z_REFERENCE)
    symmetric_ylim(ax, [run["e"] for run in results.runs])
    ylabel(ax, style, "lateral error e [m] (+ left)")
    _title(ax, style, "Lateral error: distance of the CG from the reference path")
    ax.set_xlabel(x.label)
    _legend(ax, style)
    return fig


def _with_reference(results, style, series, y_label, err_label, title):
    """Top: each run and its reference (pale band); bottom: the error.
    series(run) -> (actual, reference, error) in plotting units."""
    fig, axes = new_figure(style, 2, 1, height=6.0, sharex=True, height_ratios=(2, 1))
    top, bottom = axes[:, 0]
    styles, x = run_styles(results, style), x_axis(results)
    errors = []
    for run in results.runs:
        s = styles[run.controller]
        actual, reference, error = series(run)
        _trace(top, x(run), reference, color=s.colour, **REFERENCE_BAND)
        _trace(top, x(run), actual, label=run.label, **_line_kw(s))
        _trace(bottom, x(run), error, **_line_kw(s))
        errors.append(error)
    top.plot([], [], color="#888888", label="reference (pale band)" if style.titles else "reference",
             **REFERENCE_BAND)
    ylabel(top, style, y_label)
    ylabel(bottom, style, err_label)
    bottom.axhline(0.0, color=REFERENCE_COLOUR, linewidth=0.6, zorder=Z_REFERENCE)
    symmetric_ylim(bottom, errors)
    _title(top, style, title)
    bottom.set_xlabel(x.label)
    _legend(top, style)
    return fig


def yaw_series(run):
    """Yaw and its reference unwrapped (deg): the reference is made continuous
    and the yaw follows it within half a turn, so a lap draws no jump."""
    ref = unwrap_angle(run["psi_ref"])
    return follow_angle(run["psi"], ref) * DEG, ref * DEG, run["heading_error"] * DEG


def fig_yaw(results, style=SCREEN):
    return _with_reference(results, style, yaw_series, "yaw \u03c8 [deg] (unwrapped)",
                           "heading error \u03c8\u0303 [deg]",
                           "Yaw: actual \u03c8 and reference \u03c8_p + \u03c8_pv")


def fig_speed(results, style=SCREEN):
    return _with_reference(results, style,
                           lambda run: (run["v_tangential"], run["v_ref"], run["speed_error"]),
                           "tangential speed V [m/s]", "speed error \u1e7d [m/s]",
                           "Tangential speed: actual V and reference v_r(s)")


# Runs whose limit traces agree within this fraction of their peak share one
# limit line (the limits depend on v_x, which differs a little between runs).
LIMIT_MERGE_FRACTION = 0.02


def distinct_limits(results, column):
    """[(runs, limit)]: runs whose limit traces agree within LIMIT_MERGE_FRACTION
    of the peak grouped together, with the first run's trace."""
    groups = []
    for run in results.runs:
        limit = run[column]
        if not np.any(np.isfinite(limit) & (limit > 0.0)):
            continue
        for runs, other in groups:
            if len(other) == len(limit) and np.allclose(
                    other, limit, rtol=0.0, atol=LIMIT_MERGE_FRACTION * np.nanmax(np.abs(other)),
                    equal_nan=True):
                runs.append(run)
                break
        else:
            groups.append(([run], limit))
    return groups


def fig_vy_yaw_rate(results, style=SCREEN):
    fig, axes = new_figure(style, 2, 1, height=6.0, sharex=True)
    top, bottom = axes[:, 0]
    styles, x = run_styles(results, style), x_axis(results)
    for ax, col, lim, scale in ((top, "vy", "vy_limit", 1.0),
                                (bottom, "yaw_rate", "yaw_rate_limit", DEG)):
        for run in results.runs:
            _trace(ax, x(run), run[col] * scale, label=run.label, **_line_kw(styles[run.controller]))
        groups = distinct_limits(results, lim)
        for runs, limit in groups:
            kw = dict(LIMIT_STYLE)
            if len(groups) > 1:  # limits differ between runs: each in its run's colour
                kw["color"] = styles[runs[0].controller].colour
            _trace(ax, x(runs[0]), limit * scale, **kw)
            _trace(ax, x(runs[0]), -limit * scale, **kw)
        if ax is top and groups and not style.titles:
            ax.plot([], [], label="\u00b1 limit", **LIMIT_STYLE)
        elif ax is top and groups:
            ax.plot([], [], label="\u00b1 limit (dashed)" + (
                ", per run" if len(groups) > 1 else
                f", all runs within {100 * LIMIT_MERGE_FRACTION:.0f} %" if len(results.runs) > 1 else ""),
                **LIMIT_STYLE)
    ylabel(top, style, "lateral velocity v_y [m/s]")
    ylabel(bottom, style, "yaw rate \u03b3 [deg/s]")
    _title(top, style, "Lateral velocity and yaw rate with their limits \u00b1v_y,max and \u00b1\u03b3_max")
    bottom.set_xlabel(x.label)
    _legend(top, style)
    return fig


def used_wheels(results, prefix):
    """The wheels whose `prefix` trace is not zero in some run."""
    return [(w, n) for w, n in WHEELS
            if any(np.nanmax(np.abs(run[f"{prefix}_{w}"]), initial=0.0) > UNUSED_WHEEL_TOL
                   for run in results.runs)] or list(WHEELS)


def _four_wheels(results, style, prefix, scale, unit_label, title, unused_text):
    wheels = used_wheels(results, prefix)
    rows = 2 if len(wheels) > 2 else 1
    fig, axes = new_figure(style, rows, 2, height=3.0 * rows + 0.6, width=9.0, sharex=True,
                           gap_h=0.45, panel_titles=True)
    styles, x = run_styles(results, style), x_axis(results)
    for ax, (wheel, name) in zip(axes.ravel(), wheels):
        for run in results.runs:
            _trace(ax, x(run), run[f"{prefix}_{wheel}"] * scale, label=run.label,
                   **_line_kw(styles[run.controller]))
        ax.set_title(f"{name} ({wheel.upper()})", y=1.0)
        if ax in axes[:, 0]:  # one unit label per row: the columns share it
            ylabel(ax, style, unit_label)
    for ax in axes.ravel()[len(wheels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(x.label)
    _legend(axes[0, 0], style)
    missing = [w.upper() for w, _ in WHEELS if w not in dict(wheels)]
    note = f" \u2014 {', '.join(missing)}: {unused_text}" if missing else ""
    if style.titles or note:
        fig.suptitle((title if style.titles else "") + note, fontsize=plt.rcParams["axes.titlesize"])
    return fig


def fig_steering(results, style=SCREEN):
    return _four_wheels(results, style, "delta", DEG, "road-wheel angle \u03b4 [deg]",
                        "Road-wheel steering angles (actual)", "not steered (\u03b4 = 0 in every run)")


def fig_torques(results, style=SCREEN):
    return _four_wheels(results, style, "torque", 1.0, "wheel torque T [N m]",
                        "Wheel torques (actual)", "no torque (T = 0 in every run)")


def fig_forces(results, style=SCREEN):
    fig, axes = new_figure(style, 3, 1, height=7.5, sharex=True)
    axes = axes[:, 0]
    styles, x = run_styles(results, style), x_axis(results)
    rows = (("fx", "F_x [N]"), ("fy", "F_y [N]"), ("mz", "M_z [N m]"))
    any_cmd = False
    for run in results.runs:
        s = styles[run.controller]
        for ax, (col, label) in zip(axes, rows):
            if not run.open_loop:
                _trace(ax, x(run), run[col + "_cmd"], color=s.colour, **REFERENCE_BAND)
            _trace(ax, x(run), run[col], label=run.label if col == "fx" else None, **_line_kw(s))
            ax.set_ylabel(label)
        any_cmd = any_cmd or not run.open_loop
    if any_cmd:
        axes[0].plot([], [], color="#888888", label="commanded (pale band)", **REFERENCE_BAND)
    _title(axes[0], style, "Global forces at the CG: commanded to the allocation vs achieved by the tyres")
    axes[-1].set_xlabel(x.label)
    _legend(axes[0])
    return fig


def fig_solve_time(results, style=SCREEN):
    runs = _closed_loop(results)
    if not runs:
        return None
    fig, axes = new_figure(style, 1, 2, height=4.4, width=10.0, width_ratios=(3, 2), gap_w=0.9)
    left, right = axes[0]
    styles = run_styles(results)
    all_us = []
    for run in runs:
        s = styles[run.controller]
        steps = run["mpc_step"] == 1.0
        t, us = run["t"][steps], run["solve_time_us"][steps]
        if us.size == 0:
            continue
        left.plot(t, us, ".", color=s.colour, markersize=2.5, label=run.label, zorder=s.zorder)
        failed = np.array([st != "solved" for st, k in zip(run["status"], steps) if k], dtype=bool)
        bad = failed | (run["fallback"][steps] == 1.0)
        if bad.any():
            left.plot(t[bad], us[bad], "x", color=s.colour, markersize=6, zorder=Z_MARKERS,
                      label=f"{run.label}: not solved / fallback ({int(bad.sum())})")
        finite = np.sort(us[np.isfinite(us)])
        if finite.size == 0:
            continue
        all_us.append(finite)
        p50, p99 = (float(np.percentile(finite, q)) for q in (50, 99))
        cdf = np.arange(1, finite.size + 1) / finite.size
        # The percentiles go into the legend, one line per run: text placed at
        # the lines overprints when two runs' percentiles are close.
        right.step(finite, cdf, where="post", label=f"{run.label}: p50 {p50:.3g}, p99 {p99:.3g} \u00b5s",
                   **_line_kw(s))
        right.axvline(p50, color=s.colour, linestyle=":", linewidth=0.9, zorder=Z_REFERENCE)
        right.axvline(p99, color=s.colour, linestyle="--", linewidth=0.9, zorder=Z_REFERENCE)
    left.set_xlabel("time t [s]")
    left.set_ylabel("QP solve time [\u00b5s]")
    _title(left, style, "Solve time per MPC step")
    right.set_xlabel("QP solve time [\u00b5s]")
    right.set_ylabel("fraction of MPC steps, CDF [-]")
    _title(right, style, "Distribution (dotted p50, dashed p99)")
    right.set_ylim(0.0, 1.02)
    if all_us:
        joined = np.concatenate(all_us)
        lo, hi = joined[joined > 0].min(initial=np.inf), joined.max()
        if np.isfinite(lo) and hi / lo > 20.0:
            right.set_xscale("log")
            left.set_yscale("log")
    _legend(left, loc="upper right")
    _legend(right, loc="lower right", fontsize=plt.rcParams["legend.fontsize"] - 1)
    return fig


# (file stem, caption, builder) in report order.
FIGURES = (
    ("path", "Path in the plane: reference, road corridor and each vehicle's CG trace; the inset magnifies the largest lateral error.", fig_path),
    ("lateral_error_map", "Lateral error |e| coloured along each closed-loop run's path, one colour scale; \u00d7 marks each run's largest error.", fig_lateral_error_map),
    ("lateral_error", "Lateral error e (paper Fig. 3); against station on a closed track.", fig_lateral_error),
    ("yaw", "Yaw \u03c8 (unwrapped) against the reference \u03c8_p + \u03c8_pv, and the heading error (paper Fig. 4).", fig_yaw),
    ("speed", "Tangential speed V against the reference v_r, and the speed error (paper Fig. 5).", fig_speed),
    ("vy_yaw_rate", "Lateral velocity v_y and yaw rate \u03b3 (deg/s) with their limits (paper Fig. 6).", fig_vy_yaw_rate),
    ("steering", "Road-wheel steering angles, in degrees (paper Fig. 7); wheels that are never steered are left out.", fig_steering),
    ("torques", "Wheel torques of the four wheels (paper Fig. 8).", fig_torques),
    ("forces", "Global forces F_x, F_y, M_z commanded (pale band) and achieved (line).", fig_forces),
    ("solve_time", "QP solve time per MPC step and its distribution with p50 and p99 (closed-loop runs only).", fig_solve_time),
)
FORMATS = ("png", "svg")
DEFAULT_FORMATS = ("png",)
# --style paper: the paper's Figs. 3-8, for two controllers, vector only.
PAPER_FIGURES = (("fig3_lateral_error", fig_lateral_error), ("fig4_yaw", fig_yaw),
                 ("fig5_speed", fig_speed), ("fig6_vy_yaw_rate", fig_vy_yaw_rate),
                 ("fig7_steering", fig_steering), ("fig8_torques", fig_torques))
PAPER_FORMATS = ("pdf",)
PAPER_DIR = os.path.join("figures", "paper")
# The paper compares the FMPC with the LTV MPC: the first pair present wins.
PAPER_PAIRS = (("fmpc_paper", "ltv_paper"), ("fmpc", "ltv"))


def paper_runs(results):
    """The two runs the paper style shows: FMPC and LTV MPC (paper variants
    first), else the first two closed-loop runs."""
    from fmpc_results import Run

    by_name = {run.controller: run for run in results.runs}
    runs = (_closed_loop(results) or results.runs)[:2]
    for pair in PAPER_PAIRS:
        if all(name in by_name for name in pair):
            runs = [by_name[name] for name in pair]
            break
    # In a paper they are "FMPC" and "LTV MPC": the "(paper)" of the labels goes.
    return [Run(r.controller, r.label.replace(" (paper)", ""), r.table, r.metrics) for r in runs]


def _save(fig, directory, stem, formats):
    """Writes stem.<fmt> under a temporary name, then renames it into place."""
    written = []
    for fmt in formats:
        final = os.path.join(directory, f"{stem}.{fmt}")
        tmp = os.path.join(directory, f".{stem}.{fmt}.tmp")
        metadata = {"Date": None} if fmt == "svg" else {"Software": None}
        if fmt == "pdf":
            metadata = {"CreationDate": None, "Producer": None}
        extra = {"pil_kwargs": {"compress_level": PNG_COMPRESS_LEVEL}} if fmt == "png" else {}
        try:
            fig.savefig(tmp, format=fmt, dpi=PNG_DPI, metadata=metadata, **extra)
            os.replace(tmp, final)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
        written.append(final)
    return written


# The Results the worker processes draw from: set before the pool forks, so
# each worker inherits it and nothing is pickled or read again.
_SHARED = {}


def _draw_one(job):
    """Worker: draws figure `job` = (index, stem, directory, formats, style name)."""
    index, stem, directory, formats, style_name = job
    style = STYLES[style_name]
    results, builders = _SHARED["results"], _SHARED["builders"]
    with plt.rc_context(style.rc):
        fig = builders[index](results, style)
        if fig is None:
            return stem, []
        try:
            return stem, _save(fig, directory, stem, formats)
        finally:
            plt.close(fig)


def figure_workers(jobs):
    """Worker processes: $FMPC_FIGURE_WORKERS, else one per core, at most 4."""
    env = os.environ.get("FMPC_FIGURE_WORKERS", "")
    wanted = int(env) if env.isdigit() and int(env) > 0 else min(os.cpu_count() or 1, 4)
    return max(1, min(wanted, jobs))


def _worker_signals():
    """Workers leave SIGINT to the parent (it stops the pool) and die on SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def _remove_temporaries(jobs):
    for _, stem, directory, formats, _ in jobs:
        for fmt in formats:
            tmp = os.path.join(directory, f".{stem}.{fmt}.tmp")
            if os.path.exists(tmp):
                os.remove(tmp)


def _draw_all(results, builders, jobs):
    _SHARED.update(results=results, builders=builders)
    workers = figure_workers(len(jobs))
    try:
        if workers == 1 or "fork" not in multiprocessing.get_all_start_methods():
            return [_draw_one(job) for job in jobs]
        pool = multiprocessing.get_context("fork").Pool(workers, initializer=_worker_signals)
        try:
            drawn = pool.map(_draw_one, jobs, chunksize=1)
        except BaseException:
            pool.terminate()  # interrupted or a figure failed: no worker keeps drawing
            pool.join()
            _remove_temporaries(jobs)  # a worker killed mid-save leaves its .tmp
            raise
        pool.close()
        pool.join()
        return drawn
    finally:
        _SHARED.clear()


def write_figures(results, formats=DEFAULT_FORMATS, log=None):
    """Draws the figure set into <dir>/figures/. Returns [(stem, caption)] of
    the figures written; removes stale files of figures that no longer apply
    and of formats not asked for."""
    directory = os.path.join(results.directory, "figures")
    os.makedirs(directory, exist_ok=True)
    jobs = [(k, stem, directory, formats, "screen") for k, (stem, _, _) in enumerate(FIGURES)]
    drawn = dict(_draw_all(results, [build for _, _, build in FIGURES], jobs))
    produced = []
    for stem, caption, _ in FIGURES:
        files = drawn.get(stem, [])
        for fmt in FORMATS:
            stale = os.path.join(directory, f"{stem}.{fmt}")
            if (not files or fmt not in formats) and os.path.exists(stale):
                os.remove(stale)
        if files:
            if log:
                log(" ".join(files))
            produced.append((stem, caption))
    return produced


def write_paper_figures(results, formats=PAPER_FORMATS, log=None):
    """--style paper: the paper's Figs. 3-8 of two runs into <dir>/figures/paper/.
    Returns the files written, relative to the results folder."""
    from fmpc_results import Results  # the same folder, restricted to two runs

    pair = Results(results.directory, paper_runs(results), results.reference, results.summary)
    directory = os.path.join(results.directory, PAPER_DIR)
    os.makedirs(directory, exist_ok=True)
    jobs = [(k, stem, directory, formats, "paper") for k, (stem, _) in enumerate(PAPER_FIGURES)]
    written = []
    for _, files in _draw_all(pair, [build for _, build in PAPER_FIGURES], jobs):
        if log and files:
            log(" ".join(files))
        written += [os.path.relpath(f, results.directory) for f in files]
    return written
