#!/usr/bin/python3
"""Tests of python/fmpc_report.py (figures + report.html) on synthetic results
folders written by make_fixture.py (docs/outputs.md contract).

    test_report.py [unittest args]      e.g.  test_report.py ReaderTest

ReaderTest, EnvelopeTest and BestValueTest run in-process and are fast;
FiguresTest and ScriptTest run the script as fmpc does (a subprocess of
/usr/bin/python3) on fixture folders.
"""

import csv
import errno
import hashlib
import html.parser
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SCRIPT = os.path.join(ROOT, "python", "fmpc_report.py")
FIXTURE = os.path.join(HERE, "make_fixture.py")
PYTHON = "/usr/bin/python3"
sys.path.insert(0, os.path.join(ROOT, "python"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

import fmpc_figures  # noqa: E402
import fmpc_html  # noqa: E402
import fmpc_results  # noqa: E402

ALL_FIGURES = [stem for stem, _, _ in fmpc_figures.FIGURES]


def make_fixture(out, *args):
    subprocess.run([PYTHON, FIXTURE, out, *args], check=True)


def run_script(directory, *args, env=None):
    return subprocess.run([PYTHON, SCRIPT, directory, *args], capture_output=True, text=True,
                          env=env, timeout=300)


def read_column(path, name):
    """Independent reader (csv module) of one numeric column."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    k = rows[0].index(name)
    return np.array([float(r[k]) for r in rows[1:]])


def distinct_colours(image):
    rgb = (image[..., :3] * 255.0 + 0.5).astype(np.uint32).reshape(-1, 3)
    return len(np.unique((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2]))


def digest(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


class Page(html.parser.HTMLParser):
    """Collects what the report tests look at: img/a/link/script attributes and
    the metrics table cells (row key -> [(text, classes)])."""

    def __init__(self):
        super().__init__()
        self.images, self.refs, self.ids, self.scripts = [], [], set(), 0
        self.metric_headers, self.metric_rows = [], {}
        self._in_metrics = self._in_head = False
        self._row = None
        self._cell = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "img":
            self.images.append(a.get("src", ""))
        for key in ("src", "href"):
            if key in a:
                self.refs.append(a[key])
        if tag == "script":
            self.scripts += 1
        if tag == "table" and a.get("id") == "metrics":
            self._in_metrics = True
        if not self._in_metrics:
            return
        if tag == "thead":
            self._in_head = True
        if tag == "tr" and "data-key" in a:
            self._row = a["data-key"]
            self.metric_rows[self._row] = []
        if tag == "td" and self._row is not None:
            self._cell = ["", a.get("class", "").split()]
        if tag == "th" and self._in_head:
            self._cell = ["", []]

    def handle_endtag(self, tag):
        if tag == "table":
            self._in_metrics = False
        if tag == "thead":
            self._in_head = False
        if tag == "td" and self._cell is not None and self._row is not None:
            if "unit" not in self._cell[1]:
                self.metric_rows[self._row].append((self._cell[0].strip(), self._cell[1]))
            self._cell = None
        if tag == "th" and self._cell is not None and self._in_head:
            self.metric_headers.append(self._cell[0].strip())
            self._cell = None
        if tag == "tr":
            self._row = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell[0] += data


def parse_page(path):
    page = Page()
    with open(path, encoding="utf-8") as f:
        page.feed(f.read())
    return page


class EnvelopeTest(unittest.TestCase):
    def test_keeps_spikes_and_bounds_the_point_count(self):
        n = 90001
        t = np.linspace(0.0, 90.0, n)
        y = np.sin(t)
        y[45678] = 50.0  # one-sample spikes a stride decimation would miss
        y[12345] = -40.0
        idx = fmpc_figures.envelope_indices(y, 1000)
        self.assertLessEqual(len(idx), 2 * 1000 + 2)
        self.assertEqual(idx[0], 0)
        self.assertEqual(idx[-1], n - 1)
        self.assertTrue(np.all(np.diff(idx) > 0))
        self.assertIn(45678, idx)
        self.assertIn(12345, idx)
        self.assertEqual(y[idx].max(), 50.0)
        self.assertEqual(y[idx].min(), -40.0)

    def test_short_signals_are_kept_whole(self):
        np.testing.assert_array_equal(fmpc_figures.envelope_indices(np.arange(10.0), 1000),
                                      np.arange(10))

    def test_nan_gap_survives(self):
        y = np.ones(20000)
        y[5000:7000] = np.nan
        idx = fmpc_figures.envelope_indices(y, 100)
        self.assertTrue(np.isnan(y[idx]).any())
        self.assertTrue(np.isfinite(y[idx]).any())


class BestValueTest(unittest.TestCase):
    class FakeRun:
        def __init__(self, metrics, open_loop=False):
            self.metrics, self.open_loop = metrics, open_loop

    def test_lower_is_better_for_errors(self):
        runs = [self.FakeRun({}), self.FakeRun({})]
        self.assertEqual(fmpc_html.best_runs("rms_lateral_error_m", [0.2, 0.1], runs), [1])
        self.assertEqual(fmpc_html.best_runs("rms_lateral_error_m", [0.1, 0.1], runs), [])

    def test_completed_true_wins_and_unclear_rows_are_not_highlighted(self):
        runs = [self.FakeRun({}), self.FakeRun({})]
        self.assertEqual(fmpc_html.best_runs("completed", [False, True], runs), [1])
        self.assertEqual(fmpc_html.best_runs("distance_m", [10.0, 20.0], runs), [])
        self.assertEqual(fmpc_html.best_runs("some_new_metric_m", [1.0, 2.0], runs), [])

    def test_incomplete_and_open_loop_runs_are_not_compared(self):
        runs = [self.FakeRun({"completed": False}), self.FakeRun({}), self.FakeRun({})]
        self.assertEqual(fmpc_html.best_runs("max_lateral_error_m", [0.01, 0.5, 0.3], runs), [2])
        runs = [self.FakeRun({}, open_loop=True), self.FakeRun({}), self.FakeRun({})]
        self.assertEqual(fmpc_html.best_runs("solve_time_us.p99", [0.0, 50.0, 20.0], runs), [2])
        self.assertEqual(fmpc_html.best_runs("rms_lateral_error_m", [0.0, 50.0, 20.0], runs), [0])


class ReportTextTest(unittest.TestCase):
    """The generated parts of report.html, from hand-made metrics."""

    class FakeRun:
        def __init__(self, controller, label, metrics, open_loop=False):
            self.controller, self.label, self.metrics, self.open_loop = controller, label, metrics, open_loop

    def test_highlight_needs_more_than_the_threshold(self):
        runs = [self.FakeRun("a", "A", {}), self.FakeRun("b", "B", {})]
        self.assertEqual(fmpc_html.BEST_THRESHOLD, 0.05)
        self.assertEqual(fmpc_html.best_runs("rms_lateral_error_m", [0.100, 0.097], runs), [])  # 3 %
        self.assertEqual(fmpc_html.best_runs("rms_lateral_error_m", [0.100, 0.090], runs), [1])  # 10 %
        self.assertEqual(fmpc_html.best_runs("step_time_us.max", [4000.0, 10.0], runs), [])  # one step

    def test_what_this_shows_names_the_winner_and_the_paper_claim(self):
        runs = [self.FakeRun("fmpc_paper", "FMPC (paper)", {"rms_lateral_error_m": 0.0654,
                                                            "rms_heading_error_rad": 0.0265}),
                self.FakeRun("ltv_paper", "LTV MPC (paper)", {"rms_lateral_error_m": 0.0556,
                                                              "rms_heading_error_rad": 0.0762})]
        text = fmpc_html.what_this_shows(runs)
        # 1 - 0.0556 / 0.0654 = 15 %; 1 - 0.0265 / 0.0762 = 65 %
        self.assertIn("RMS lateral error: <b>LTV MPC (paper)</b>, 15 % lower (0.0556 m against 0.0654 m", text)
        self.assertIn("RMS heading error: <b>FMPC (paper)</b>, 65 % lower", text)
        self.assertIn("the FMPC has the smaller lateral error: <b>differs</b>", text)
        self.assertIn("the FMPC has the smaller heading error: holds", text)
        self.assertIsNone(fmpc_html.what_this_shows(runs[:1]))  # nothing to compare

    def test_settings_that_differ_come_first_and_unused_sections_are_named(self):
        settings = {"name": "x", "road": {"mu": 0.3, "grade": 0}, "maneuver": {"steer_deg": 2},
                    "disturbance": {"side_force": 0, "yaw_moment": 0, "start": 1}}
        defaults = {"name": '""', "road.mu": "1", "road.grade": "0", "maneuver.steer_deg": "0",
                    "disturbance.side_force": "0", "disturbance.yaw_moment": "0", "disturbance.start": "0"}
        page = fmpc_html.settings_section(settings, [self.FakeRun("fmpc", "FMPC", {})], defaults)
        changed, rest = page.split('<details class="defaults">')
        self.assertIn("<code>road.mu</code></td><td>0.3</td><td>1</td>", changed)
        self.assertIn("<code>name</code>", changed)
        self.assertNotIn("road.grade", changed)
        self.assertIn("<code>road.grade</code>", rest)
        self.assertNotIn("<code>maneuver.steer_deg</code>", page)  # no open-loop run
        self.assertIn("<code>maneuver</code> (the open-loop manoeuvre", page)
        self.assertIn("<code>disturbance</code> (disturbance timing", page)
        self.assertTrue(fmpc_html.load_defaults())  # the shipped docs/scenario_keys.md is found
        self.assertEqual(fmpc_html.load_defaults()["road.mu"], "1")


class ReaderTest(unittest.TestCase):
    """Bad folders give ResultsError naming file, line and column."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fmpc_report_reader_")
        cls.good = os.path.join(cls.tmp, "good")
        make_fixture(cls.good, "--duration", "1")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def copy(self, name):
        d = os.path.join(self.tmp, name)
        shutil.copytree(self.good, d)
        return d

    def edit_lines(self, path, edit):
        with open(path, newline="") as f:
            lines = f.read().split("\n")
        edit(lines)
        with open(path, "w", newline="") as f:
            f.write("\n".join(lines))

    def set_field(self, path, line, field, value):
        """Replaces field `field` of line index `line` (0-based) of a CSV file."""
        def edit(lines):
            fields = lines[line].split(",")
            fields[field] = value
            lines[line] = ",".join(fields)
        self.edit_lines(path, edit)

    def assertError(self, directory, *fragments):
        with self.assertRaises(fmpc_results.ResultsError) as ctx:
            fmpc_results.load(directory)
        for fragment in fragments:
            self.assertIn(fragment, str(ctx.exception))
        return str(ctx.exception)

    def test_good_folder_matches_an_independent_reader(self):
        results = fmpc_results.load(self.good)
        self.assertEqual([r.controller for r in results.runs], ["fmpc", "ltv"])
        for run in results.runs:
            self.assertEqual(run.table.rows, 1001)
            for name in ("t", "e", "delta_fl", "solve_time_us", "mpc_step"):
                np.testing.assert_array_equal(
                    run[name], read_column(os.path.join(self.good, run.controller + ".csv"), name))
        self.assertEqual(results.runs[0].label, "FMPC (continuous flat feedforward)")
        self.assertTrue(np.all(np.isfinite(results.reference["width_left"])))

    def test_missing_column(self):
        d = self.copy("missing_column")
        path = os.path.join(d, "fmpc.csv")

        def drop(lines):
            k = lines[0].split(",").index("vy_limit")
            for i, line in enumerate(lines[:-1]):
                fields = line.split(",")
                del fields[k]
                lines[i] = ",".join(fields)
        self.edit_lines(path, drop)
        self.assertError(d, f"{path}:1: missing column 'vy_limit'")

    def test_short_row(self):
        d = self.copy("short_row")
        path = os.path.join(d, "ltv.csv")

        def cut(lines):
            lines[499] = lines[499].rsplit(",", 1)[0]
        self.edit_lines(path, cut)
        self.assertError(d, f"{path}:500: expected 50 fields as in the header, got 49")

    def test_non_number(self):
        d = self.copy("non_number")
        path = os.path.join(d, "fmpc.csv")
        self.set_field(path, 122, 10, "abc")  # column e
        self.assertError(d, f"{path}:123: column 'e' (field 11): expected a number, got 'abc'")

    def test_empty_field(self):
        d = self.copy("empty_field")
        path = os.path.join(d, "fmpc.csv")
        self.set_field(path, 9, 1, "")
        self.assertError(d, f"{path}:10: column 'x' (field 2): expected a number, got an empty field")

    def test_truncated_file(self):
        d = self.copy("truncated")
        path = os.path.join(d, "ltv.csv")
        with open(path, "rb") as f:
            data = f.read()
        with open(path, "wb") as f:
            f.write(data[: len(data) // 2])  # cut in the middle of a line
        self.assertError(d, path, "last line has no line end: the file looks truncated")

    def test_empty_line(self):
        d = self.copy("empty_line")
        path = os.path.join(d, "fmpc.csv")
        self.edit_lines(path, lambda lines: lines.insert(20, ""))
        self.assertError(d, f"{path}:21: empty line")

    def test_unknown_status_and_bad_flag(self):
        d = self.copy("bad_status")
        path = os.path.join(d, "fmpc.csv")
        self.edit_lines(path, lambda lines: lines.__setitem__(
            30, lines[30].replace(",solved,", ",sol,")))
        self.assertError(d, f"{path}:31: column 'status'", "got 'sol'")
        d = self.copy("bad_flag")
        path = os.path.join(d, "fmpc.csv")
        self.set_field(path, 7, -3, "2")  # mpc_step
        self.assertError(d, f"{path}:8: column 'mpc_step'", "expected 0 or 1")

    def test_time_must_increase(self):
        d = self.copy("time")
        path = os.path.join(d, "fmpc.csv")

        def swap(lines):
            lines[50], lines[51] = lines[51], lines[50]
        self.edit_lines(path, swap)
        self.assertError(d, f"{path}:52: column 't': expected time to increase")

    def test_empty_and_header_only_files(self):
        d = self.copy("empty")
        path = os.path.join(d, "fmpc.csv")
        open(path, "w").close()
        self.assertError(d, f"{path}: empty file")
        with open(path, "w") as f:
            f.write(",".join(fmpc_results.RUN_COLUMNS) + "\n")
        self.assertError(d, f"{path}: no data rows")

    def test_reference_csv(self):
        d = self.copy("reference")
        path = os.path.join(d, "reference.csv")
        self.set_field(path, 3, 2, "1.2.3")
        self.assertError(d, f"{path}:4: column 'y' (field 3): expected a number, got '1.2.3'")

    def test_summary_json(self):
        d = self.copy("summary")
        path = os.path.join(d, "summary.json")
        with open(path, "w") as f:
            f.write('{\n  "scenario": "paper",\n  "runs": [\n    {"controller": fmpc}\n  ]\n}\n')
        self.assertError(d, f"{path}:4:20: invalid JSON")
        with open(path, "w") as f:
            f.write('{"scenario": "paper", "runs": [{"controller": "fmpc", "csv": "nope.csv"}]}\n')
        self.assertError(d, os.path.join(d, "nope.csv") + ": file not found")
        with open(path, "w") as f:
            f.write('{"scenario": "paper", "runs": [{"label": "x"}]}\n')
        self.assertError(d, f"{path}: runs[0].controller: expected a controller name")

    def test_not_a_results_folder(self):
        self.assertError(os.path.join(self.tmp, "does_not_exist"), "no such directory")
        empty = os.path.join(self.tmp, "nothing")
        os.makedirs(empty)
        self.assertError(empty, "not a results folder")

    def test_nan_values_are_numbers(self):
        d = self.copy("nan")
        path = os.path.join(d, "fmpc.csv")

        def diverge(lines):  # a diverged run still plots (NaN = gap)
            for i in range(900, 1002):
                fields = lines[i].split(",")
                fields[1] = "nan"
                lines[i] = ",".join(fields)
        self.edit_lines(path, diverge)
        x = fmpc_results.load(d).runs[0]["x"]
        self.assertTrue(np.isnan(x[-1]))
        self.assertTrue(np.isfinite(x[0]))


class FiguresTest(unittest.TestCase):
    """The full figure set and report of the 10 s paper fixture."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fmpc_report_figures_")
        cls.dir = os.path.join(cls.tmp, "paper")
        make_fixture(cls.dir)
        cls.inputs = {n: digest(os.path.join(cls.dir, n)) for n in os.listdir(cls.dir)}
        cls.proc = run_script(cls.dir, "--formats", "png,svg")
        cls.results = fmpc_results.load(cls.dir)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_script_succeeds_and_prints_the_report(self):
        self.assertEqual(self.proc.returncode, 0, self.proc.stderr)
        self.assertEqual(self.proc.stdout.strip(),
                         "report: " + os.path.join(os.path.abspath(self.dir), "report.html"))

    def test_every_figure_as_png_and_svg(self):
        figures = os.path.join(self.dir, "figures")
        self.assertEqual(sorted(os.listdir(figures)),
                         sorted(f"{s}.{e}" for s in ALL_FIGURES for e in ("png", "svg")))
        for stem in ALL_FIGURES:
            image = matplotlib.image.imread(os.path.join(figures, stem + ".png"))
            self.assertGreater(image.shape[0], 300, stem)
            self.assertGreater(image.shape[1], 600, stem)
            self.assertGreater(distinct_colours(image), 100, stem)
            root = ET.parse(os.path.join(figures, stem + ".svg")).getroot()
            self.assertEqual(root.tag, "{http://www.w3.org/2000/svg}svg", stem)
            with open(os.path.join(figures, stem + ".svg"), encoding="utf-8") as f:
                text = f.read()
            self.assertNotIn("<image", text)  # vector only, no raster or external files
            self.assertNotIn("font-family", text)  # glyphs are paths: no font needed

    def test_inputs_untouched_and_no_temporary_files(self):
        for name, value in self.inputs.items():
            self.assertEqual(digest(os.path.join(self.dir, name)), value, name)
        for _, _, files in os.walk(self.dir):
            self.assertFalse([f for f in files if f.endswith(".tmp")])

    def test_report_has_metrics_side_by_side_and_every_figure(self):
        page = parse_page(os.path.join(self.dir, "report.html"))
        self.assertEqual(sorted(page.images), sorted(f"figures/{s}.png" for s in ALL_FIGURES))
        for ref in page.refs:  # opens from disk: nothing from the network
            self.assertFalse(ref.startswith(("http:", "https:", "//")), ref)
            if ref.startswith("#"):
                self.assertIn(ref[1:], page.ids)
            else:
                self.assertTrue(os.path.exists(os.path.join(self.dir, ref)), ref)
        self.assertEqual(page.scripts, 0)
        labels = [r.label for r in self.results.runs]
        self.assertEqual(len(page.metric_headers), 2 + len(labels))
        for header, label in zip(page.metric_headers[2:], labels):
            self.assertTrue(header.startswith(label), header)
        summary_runs = self.results.summary["runs"]
        for key, _ in fmpc_html.flatten(summary_runs[0]["metrics"]):
            self.assertIn(key, page.metric_rows)
            self.assertEqual(len(page.metric_rows[key]), len(labels), key)
        # the better (lower) lateral error is highlighted, computed here from the CSVs
        rms = [math.sqrt(np.mean(read_column(os.path.join(self.dir, r["csv"]), "e") ** 2))
               for r in summary_runs]
        cells = page.metric_rows["rms_lateral_error_m"]
        best = [i for i, (_, classes) in enumerate(cells) if "best" in classes]
        self.assertEqual(best, [int(np.argmin(rms))])
        self.assertEqual(float(cells[0][0]), float(f"{rms[0]:.4g}"))
        self.assertFalse([c for c in page.metric_rows["distance_m"] if "best" in c[1]])

    def test_axes_have_units_and_limits_are_drawn(self):
        for stem, _, build in fmpc_figures.FIGURES:
            fig = build(self.results)
            try:
                for ax in fig.axes:
                    if not ax.get_visible() or not ax.get_ylabel():  # the right column shares the row's label
                        self.assertTrue(not ax.get_visible() or ax.get_subplotspec().colspan.start > 0, stem)
                        continue
                    self.assertRegex(ax.get_ylabel(), r"\[.+\]", stem)
                    lines = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 1]
                    self.assertTrue(lines or ax.collections, stem)
                self.assertTrue(any("[" in ax.get_xlabel() for ax in fig.axes), stem)
            finally:
                fmpc_figures.plt.close(fig)

    def test_vy_and_yaw_rate_limits(self):
        """Each run's limit is drawn (yaw rate in deg/s), as one shared line
        where the runs' limits agree within 2 % of the peak."""
        fig = fmpc_figures.fig_vy_yaw_rate(self.results)
        try:
            for ax, column, scale in zip(fig.axes, ("vy_limit", "yaw_rate_limit"), (1.0, 180.0 / math.pi)):
                dashed = [ln for ln in ax.get_lines() if len(ln.get_ydata())
                          and ln.get_linewidth() == fmpc_figures.LIMIT_STYLE["linewidth"]]
                tops = [ln.get_ydata().max() for ln in dashed]
                bottoms = [ln.get_ydata().min() for ln in dashed]
                limits = [read_column(os.path.join(self.dir, run.controller + ".csv"), column) * scale
                          for run in self.results.runs]
                for limit in limits:
                    self.assertLess(min(abs(t - limit.max()) for t in tops), 0.02 * limit.max())
                    self.assertLess(min(abs(b + limit.max()) for b in bottoms), 0.02 * limit.max())
                shared = all(np.allclose(a, limits[0], atol=0.02 * limits[0].max()) for a in limits)
                self.assertEqual(len(dashed), 2 if shared else 2 * len(limits))
            self.assertIn("[deg/s]", fig.axes[1].get_ylabel())
            self.assertIsNone(fig.axes[1].get_legend())  # the legend once, in the top panel
        finally:
            fmpc_figures.plt.close(fig)

    def test_steering_in_degrees_per_wheel(self):
        fig = fmpc_figures.fig_steering(self.results)
        try:
            self.assertEqual([ax.get_title() for ax in fig.axes],
                             ["front left (FL)", "front right (FR)", "rear left (RL)", "rear right (RR)"])
            for ax, wheel in zip(fig.axes, ("fl", "fr", "rl", "rr")):
                if wheel in ("fl", "rl"):  # one unit label per row
                    self.assertIn("[deg]", ax.get_ylabel())
                peaks = sorted(ln.get_ydata().max() for ln in ax.get_lines())
                want = sorted(np.degrees(read_column(os.path.join(self.dir, r.controller + ".csv"),
                                                     "delta_" + wheel)).max() for r in self.results.runs)
                np.testing.assert_allclose(peaks, want, rtol=1e-12)
        finally:
            fmpc_figures.plt.close(fig)

    def test_solve_time_percentiles_from_mpc_steps(self):
        fig = fmpc_figures.fig_solve_time(self.results)
        try:
            cdf_axes = fig.axes[1]
            vlines = sorted(ln.get_xdata()[0] for ln in cdf_axes.get_lines()
                            if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1])
            want = []
            for run in self.results.runs:
                path = os.path.join(self.dir, run.controller + ".csv")
                steps = read_column(path, "mpc_step") == 1
                us = read_column(path, "solve_time_us")[steps]
                self.assertEqual(steps.sum(), 201)  # 10 s at T_s = 50 ms
                want += [np.percentile(us, 50), np.percentile(us, 99)]
            np.testing.assert_allclose(vlines, sorted(want), rtol=1e-12)
        finally:
            fmpc_figures.plt.close(fig)


def synthetic_results(directory, controllers, rows=2000, turns=1.6, rear_steer=True):
    """Results built in memory: every run drives the same circle of radius 50 m
    counter-clockwise for `turns` turns, so yaw crosses +-pi; the runs' traces
    coincide exactly (the hardest case for telling lines apart)."""
    t = np.linspace(0.0, 40.0, rows)
    phase = 2.0 * math.pi * turns * t / t[-1]
    yaw = phase + math.pi / 2.0
    wrapped = np.angle(np.exp(1j * yaw))  # as the log writes it: in (-pi, pi]
    e = 0.05 * np.sin(3.0 * phase)
    cols = {name: np.zeros(rows) for name in fmpc_results.RUN_COLUMNS}
    cols.update(t=t, x=50.0 * np.cos(phase), y=50.0 * np.sin(phase), psi=wrapped, psi_ref=wrapped,
                psi_path=wrapped, s=50.0 * phase, e=e, heading_error=0.01 * np.cos(phase),
                v_tangential=np.full(rows, 10.0), v_ref=np.full(rows, 10.0), vx=np.full(rows, 10.0),
                speed_error=-0.05 - 0.01 * np.sin(phase), vy_limit=np.full(rows, 0.2),
                yaw_rate_limit=np.full(rows, 0.3), yaw_rate=np.full(rows, 0.2),
                delta_fl=np.full(rows, 0.05), delta_fr=np.full(rows, 0.05),
                torque_fl=np.full(rows, 100.0), torque_fr=np.full(rows, 100.0),
                torque_rl=np.full(rows, 80.0), torque_rr=np.full(rows, 80.0),
                solve_time_us=20.0 + 5.0 * np.sin(7.0 * phase) ** 2, mpc_step=(np.arange(rows) % 50 == 0) * 1.0)
    if rear_steer:
        cols.update(delta_rl=np.full(rows, -0.01), delta_rr=np.full(rows, -0.01))
    cols["status"] = ["solved"] * rows
    runs = [fmpc_results.Run(c, fmpc_results.KNOWN_CONTROLLERS.get(c, c),
                             fmpc_results.Table(os.path.join(directory, c + ".csv"), dict(cols), rows), {})
            for c in controllers]
    return fmpc_results.Results(directory, runs, None, None)


ALL_CLOSED_LOOP = ("fmpc", "ltv", "fmpc_paper", "ltv_paper", "fmpc_paper_held")


def text_boxes(fig):
    """(what, bbox) of every visible, non-empty text and legend of a drawn figure."""
    renderer = fig.canvas.get_renderer()
    boxes = []
    if fig._suptitle is not None and fig._suptitle.get_text():
        boxes.append(("suptitle", fig._suptitle.get_window_extent(renderer)))
    boxes += [("figure legend", legend.get_window_extent(renderer)) for legend in fig.legends]
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        texts = [("title", ax.title), ("xlabel", ax.xaxis.label), ("ylabel", ax.yaxis.label)]
        texts += [("text", t) for t in ax.texts]
        (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
        slack = 1e-9 * max(abs(x1 - x0), abs(y1 - y0))
        texts += [("xtick", t) for t in ax.get_xticklabels()  # drawn: the tick is in view
                  if x0 - slack <= t.get_position()[0] <= x1 + slack]
        texts += [("ytick", t) for t in ax.get_yticklabels() if y0 - slack <= t.get_position()[1] <= y1 + slack]
        for what, text in texts:
            if text.get_visible() and text.get_text().strip():
                boxes.append((f"axes {k} {what} '{text.get_text()}'", text.get_window_extent(renderer)))
        legend = ax.get_legend()
        if legend is not None:
            boxes.append((f"axes {k} legend", legend.get_window_extent(renderer)))
    return boxes


class FigureChecksTest(unittest.TestCase):
    """The figure defects of issue 14, on synthetic data built in memory."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fmpc_report_checks_")
        cls.results = synthetic_results(cls.tmp, ALL_CLOSED_LOOP)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_yaw_is_unwrapped_across_pi(self):
        fig = fmpc_figures.fig_yaw(self.results)
        try:
            top = fig.axes[0]
            traces = [ln.get_ydata() for ln in top.get_lines() if len(ln.get_ydata()) > 1]
            self.assertEqual(len(traces), 2 * len(ALL_CLOSED_LOOP))  # each run and its reference
            for y in traces:
                self.assertLess(np.max(np.abs(np.diff(y))), 10.0)  # degrees between samples
                self.assertGreater(np.ptp(y), 360.0)  # 1.6 turns: the yaw really went round
        finally:
            fmpc_figures.plt.close(fig)

    def test_no_text_overlaps_and_all_inside(self):
        """Text extents of every figure, screen and paper style: no two boxes
        overlap (labels, titles, tick labels, legends) and all lie inside the figure."""
        pair = fmpc_results.Results(self.tmp, fmpc_figures.paper_runs(self.results), None, None)
        self.assertEqual([r.controller for r in pair.runs], ["fmpc_paper", "ltv_paper"])
        sets = ((fmpc_figures.SCREEN, self.results, [(stem, build) for stem, _, build in fmpc_figures.FIGURES]),
                (fmpc_figures.PAPER, pair, fmpc_figures.PAPER_FIGURES))
        for style, results, figures in sets:
            for stem, build in figures:
                with fmpc_figures.plt.rc_context(style.rc):
                    fig = build(results, style)
                    try:
                        self.assert_text_apart(fig, f"{style.name} {stem}")
                    finally:
                        fmpc_figures.plt.close(fig)

    def assert_text_apart(self, fig, name):
        fig.canvas.draw()
        boxes = text_boxes(fig)
        canvas = fig.bbox
        for what, box in boxes:
            self.assertTrue(box.x0 >= -0.5 and box.y0 >= -0.5 and box.x1 <= canvas.x1 + 0.5
                            and box.y1 <= canvas.y1 + 0.5, f"{name}: {what} {box}")
        for i, (a, box_a) in enumerate(boxes):
            for b, box_b in boxes[i + 1:]:
                overlap = (min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0),
                           min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0))
                self.assertFalse(overlap[0] > 1.0 and overlap[1] > 1.0, f"{name}: {a} overlaps {b}")

    def test_solve_time_percentiles_are_in_the_legend(self):
        fig = fmpc_figures.fig_solve_time(self.results)
        try:
            labels = [t.get_text() for t in fig.axes[1].get_legend().get_texts()]
            self.assertEqual(len(labels), len(ALL_CLOSED_LOOP))
            us = self.results.runs[0]["solve_time_us"][self.results.runs[0]["mpc_step"] == 1]
            for label in labels:
                self.assertIn(f"p50 {np.percentile(us, 50):.3g}", label)
                self.assertIn(f"p99 {np.percentile(us, 99):.3g}", label)
        finally:
            fmpc_figures.plt.close(fig)

    def test_every_controller_visible_where_traces_coincide(self):
        """All five runs draw the same curve: each colour must still show in
        the picture, and no two runs share colour, dash and width."""
        styles = fmpc_figures.run_styles(self.results)
        looks = {(s.colour, str(s.linestyle), s.linewidth) for s in styles.values()}
        self.assertEqual(len(looks), len(ALL_CLOSED_LOOP))
        # the documented draw order: paper-faithful (thin) above the full controllers (thick)
        for paper in ("fmpc_paper", "ltv_paper", "fmpc_paper_held"):
            for full in ("fmpc", "ltv"):
                self.assertGreater(styles[paper].zorder, styles[full].zorder)
                self.assertLess(styles[paper].linewidth, styles[full].linewidth)
        fig = fmpc_figures.fig_lateral_error(self.results)
        try:
            fig.canvas.draw()
            rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3].astype(int)
            for controller, s in styles.items():
                want = np.array([int(s.colour[i:i + 2], 16) for i in (1, 3, 5)])
                pixels = int((np.abs(rgb - want).max(axis=-1) < 24).sum())
                self.assertGreater(pixels, 300, f"{controller} ({s.colour}) shows {pixels} pixels")
        finally:
            fmpc_figures.plt.close(fig)

    def test_unsteered_rear_wheels_are_left_out_and_said(self):
        results = synthetic_results(self.tmp, ("fmpc",), rear_steer=False)
        fig = fmpc_figures.fig_steering(results)
        try:
            titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
            self.assertEqual(titles, ["front left (FL)", "front right (FR)"])
            self.assertIn("RL, RR: not steered", fig._suptitle.get_text())
            self.assert_text_apart(fig, "steering, front-steered")
        finally:
            fmpc_figures.plt.close(fig)
        fig = fmpc_figures.fig_steering(self.results)  # rear-steered: all four
        try:
            self.assertEqual(len([ax for ax in fig.axes if ax.get_visible()]), 4)
        finally:
            fmpc_figures.plt.close(fig)

    def test_error_axes_are_symmetric_and_hold_the_trace(self):
        fig = fmpc_figures.fig_speed(self.results)
        try:
            lo, hi = fig.axes[1].get_ylim()
            err = self.results.runs[0]["speed_error"]  # all negative
            self.assertAlmostEqual(lo, -hi)
            self.assertLess(lo, err.min())
            self.assertGreater(hi, 0.0)
        finally:
            fmpc_figures.plt.close(fig)

    def test_closed_track_plots_against_station(self):
        ref = {"s": np.linspace(0.0, 100.0, 101), "x": np.r_[np.linspace(0.0, 50.0, 100), 0.0],
               "y": np.zeros(101)}
        results = fmpc_results.Results(self.tmp, self.results.runs[:1],
                                       fmpc_results.Table("reference.csv", ref, 101), None)
        self.assertEqual(fmpc_figures.lap_length(results), 100.0)
        s = np.array([90.0, 99.0, 1.0, 5.0, 98.0, 2.0])
        np.testing.assert_allclose(fmpc_figures.station_unwrapped(s, 100.0), [90, 99, 101, 105, 198, 202])
        self.assertIn("station", fmpc_figures.x_axis(results).label)
        self.assertIn("time", fmpc_figures.x_axis(self.results).label)  # no reference: time


class ScriptTest(unittest.TestCase):
    """The script as fmpc runs it: copies, missing summary, open loop, bad input."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="fmpc_report_script_")
        cls.base = os.path.join(cls.tmp, "base")
        make_fixture(cls.base, "--duration", "3", "--no-corridor")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_folder_copied_elsewhere_without_summary_still_plots(self):
        d = os.path.join(self.tmp, "elsewhere", "copy")
        os.makedirs(os.path.dirname(d))
        shutil.copytree(self.base, d)
        os.remove(os.path.join(d, "summary.json"))
        proc = run_script(d, "--formats", "png")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(sorted(os.listdir(os.path.join(d, "figures"))),
                         sorted(s + ".png" for s in ALL_FIGURES))
        with open(os.path.join(d, "report.html"), encoding="utf-8") as f:
            self.assertIn("summary.json not found", f.read())

    def test_manifest_lists_what_the_script_wrote(self):
        d = os.path.join(self.tmp, "manifest")
        shutil.copytree(self.base, d)
        with open(os.path.join(d, ".fmpc-manifest"), "w", encoding="utf-8") as f:
            f.write("# fmpc results manifest\nfmpc.csv\n")
        proc = run_script(d, "--formats", "png")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        with open(os.path.join(d, ".fmpc-manifest"), encoding="utf-8") as f:
            entries = [line for line in f.read().splitlines() if not line.startswith("#")]
        self.assertEqual(sorted(entries), sorted(["fmpc.csv", "report.html"]
                                                 + [f"figures/{s}.png" for s in ALL_FIGURES]))
        self.assertFalse([n for n in os.listdir(d) if ".tmp" in n])

    def test_write_failure_is_one_clean_line(self):
        import fmpc_report
        full = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))  # no filename, as on close()
        self.assertEqual(fmpc_report.describe_os_error(full), "No space left on device")
        named = OSError(errno.EACCES, os.strerror(errno.EACCES), "/x/figures/path.png")
        self.assertEqual(fmpc_report.describe_os_error(named),
                         "Permission denied (writing /x/figures/path.png)")

    def test_diverged_run_still_plots(self):
        d = os.path.join(self.tmp, "diverged")
        shutil.copytree(self.base, d)
        path = os.path.join(d, "ltv.csv")
        with open(path) as f:
            lines = f.read().split("\n")
        header = lines[0].split(",")
        for i in range(1500, len(lines) - 1):  # the run blew up at t = 1.5 s
            fields = lines[i].split(",")
            for name in ("x", "y", "e", "vy", "yaw_rate", "fx", "torque_fl", "solve_time_us"):
                fields[header.index(name)] = "nan"
            fields[header.index("delta_fl")] = "inf" if i % 2 else "-inf"
            lines[i] = ",".join(fields)
        with open(path, "w") as f:
            f.write("\n".join(lines))
        proc = run_script(d, "--formats", "png")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertEqual(len(os.listdir(os.path.join(d, "figures"))), len(ALL_FIGURES))

    def test_no_corridor_draws_no_corridor(self):
        results = fmpc_results.load(self.base)
        fig = fmpc_figures.fig_path(results)
        try:
            labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
            self.assertNotIn("road corridor", labels)
            self.assertIn("reference path", labels)
        finally:
            fmpc_figures.plt.close(fig)

    def test_open_loop_has_no_solve_time_figure(self):
        d = os.path.join(self.tmp, "open_loop")
        make_fixture(d, "--duration", "2", "--controllers", "open_loop")
        os.makedirs(os.path.join(d, "figures"))
        stale = os.path.join(d, "figures", "solve_time.png")
        open(stale, "w").close()
        proc = run_script(d, "--formats", "png")
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertFalse(os.path.exists(stale))
        self.assertEqual(sorted(os.listdir(os.path.join(d, "figures"))),
                         sorted(s + ".png" for s in ALL_FIGURES if s != "solve_time"))
        page = parse_page(os.path.join(d, "report.html"))
        self.assertNotIn("figures/solve_time.png", page.images)
        # solver metrics of an open-loop run exist but are never highlighted
        self.assertFalse(any("best" in c for _, c in page.metric_rows["solve_time_us.p50"]))

    def test_bad_input_exits_2_naming_file_and_line(self):
        d = os.path.join(self.tmp, "bad")
        shutil.copytree(self.base, d)
        path = os.path.join(d, "ltv.csv")
        with open(path) as f:
            lines = f.read().split("\n")
        fields = lines[41].split(",")
        fields[5] = "1.0x"
        lines[41] = ",".join(fields)
        with open(path, "w") as f:
            f.write("\n".join(lines))
        proc = run_script(d)
        self.assertEqual(proc.returncode, 2)
        self.assertEqual(proc.stderr.strip(),
                         f"fmpc: {path}:42: column 'vy' (field 6): expected a number, got '1.0x'")
        self.assertNotIn("Traceback", proc.stderr)
        self.assertFalse(os.path.exists(os.path.join(d, "report.html")))
        self.assertFalse(os.path.exists(os.path.join(d, "figures")))

    def test_missing_matplotlib_says_how_to_install(self):
        fake = os.path.join(self.tmp, "no_matplotlib")
        os.makedirs(os.path.join(fake, "matplotlib"))
        with open(os.path.join(fake, "matplotlib", "__init__.py"), "w") as f:
            f.write("raise ImportError('No module named matplotlib', name='matplotlib')\n")
        env = dict(os.environ, PYTHONPATH=fake)
        proc = run_script(self.base, env=env)
        self.assertEqual(proc.returncode, 3)
        self.assertIn("apt-get install python3-matplotlib", proc.stderr)
        self.assertIn("make deps", proc.stderr)
        self.assertNotIn("Traceback", proc.stderr)

    def test_usage_errors(self):
        proc = run_script(self.base, "--formats", "gif")
        self.assertEqual(proc.returncode, 2)
        self.assertIn("--formats", proc.stderr)


if __name__ == "__main__":
    unittest.main()
