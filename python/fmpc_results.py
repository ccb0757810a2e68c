"""Reading and validating an fmpc results folder (docs/outputs.md).

Everything the figures and the report need comes from the folder itself:
`<controller>.csv` (or `.npz`, --log-format npz) per run, `reference.csv`
(optional) and `summary.json` (optional; without it the runs are the CSVs
named fmpc, ltv, fmpc_paper, fmpc_paper_held, ltv_paper, nmpc_rti, nmpc, open_loop). Bad
content raises ResultsError whose message names the file, the
line and the column, e.g. "DIR/fmpc.csv:17: column 'vy' (field 6): expected a
number, got 'abc'".
"""

import json
import os
import re
import zipfile

import numpy as np

# Controller names of docs/outputs.md, in the order runs are shown when there
# is no summary.json, with the legend label used when summary.json has none.
KNOWN_CONTROLLERS = {
    "fmpc": "FMPC",
    "ltv": "LTV MPC",
    "fmpc_paper": "FMPC (paper)",
    "fmpc_paper_held": "FMPC (paper, forces held)",
    "ltv_paper": "LTV MPC (paper)",
    "nmpc_rti": "NMPC (real-time iteration)",
    "nmpc": "NMPC (IPOPT reference)",
    "open_loop": "open loop",
}

# Columns of <controller>.csv that the figures read (all numeric but status).
# The contract lists more (ax, ay, slip, loads); those are neither required
# nor parsed.
RUN_COLUMNS = (
    "t", "x", "y", "psi", "vx", "vy", "yaw_rate", "s", "e", "heading_error",
    "speed_error", "v_tangential", "v_ref", "psi_path", "psi_ref", "vy_limit",
    "yaw_rate_limit", "fx_cmd", "fy_cmd", "mz_cmd", "fx", "fy", "mz",
    "delta_fl", "delta_fr", "delta_rl", "delta_rr",
    "torque_fl", "torque_fr", "torque_rl", "torque_rr",
    "solve_time_us", "qp_iterations", "mpc_step", "status", "fallback",
)
RUN_TEXT_COLUMNS = ("status",)
RUN_FLAG_COLUMNS = ("mpc_step", "fallback")  # must be 0 or 1
STATUS_VALUES = ("solved", "max_iterations", "primal_infeasible", "dual_infeasible",
                 "non_convex", "numerical_failure", "open_loop")

REFERENCE_COLUMNS = ("s", "x", "y", "psi", "kappa", "v_ref", "width_left", "width_right")
REFERENCE_OPTIONAL = ("width_left", "width_right")  # may be empty (no corridor)

# A number as a C++ stream or printf writes it, plus nan/inf for diverged runs.
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$",
                     re.IGNORECASE)


class ResultsError(Exception):
    """Bad or missing content in a results folder; the message names the place."""


class Table:
    """Columns of one CSV file: numeric columns as float arrays, text as lists."""

    def __init__(self, path, columns, rows):
        self.path = path
        self.columns = columns
        self.rows = rows

    def __getitem__(self, name):
        return self.columns[name]


class Run:
    """One closed-loop (or open-loop) run: its CSV plus summary.json's entry."""

    def __init__(self, controller, label, table, metrics):
        self.controller = controller
        self.label = label
        self.table = table
        self.metrics = metrics  # dict, empty without summary.json

    @property
    def open_loop(self):
        return self.controller == "open_loop" or all(
            s == "open_loop" for s in self.table["status"])

    def __getitem__(self, name):
        return self.table[name]


class Results:
    def __init__(self, directory, runs, reference, summary):
        self.directory = directory
        self.runs = runs
        self.reference = reference  # Table or None
        self.summary = summary  # dict or None


def read_csv(path, required, text_columns=(), optional_empty=(), flag_columns=()):
    """Reads a CSV with a header row; returns a Table of the `required` columns.

    Extra columns are ignored. Raises ResultsError naming file, line and column
    for a missing column, a row with the wrong number of fields, a field that
    is not a number, an empty line or a file cut off without its last line end.
    """
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise ResultsError(f"{path}: file not found") from None
    except OSError as err:
        raise ResultsError(f"{path}: cannot read: {err.strerror}") from None
    if not raw:
        raise ResultsError(f"{path}: empty file, expected a header row")
    if not raw.endswith(b"\n"):
        last = raw.count(b"\n") + 1
        raise ResultsError(f"{path}:{last}: last line has no line end: the file looks truncated")
    end = raw.index(b"\n")
    try:
        header = [name.strip() for name in raw[:end].decode("utf-8").split(",")]
    except UnicodeDecodeError:
        raise ResultsError(f"{path}:1: expected a UTF-8 header row") from None
    index = {}
    for i, name in enumerate(header):
        index.setdefault(name, i)
    for name in required:
        if name not in index:
            raise ResultsError(f"{path}:1: missing column '{name}' (header has {len(header)} columns)")
    rows = raw.count(b"\n") - 1
    if rows < 1:
        raise ResultsError(f"{path}: no data rows after the header")

    columns = None
    # Fast path: numpy's C reader, when every line has the header's field
    # count (comma count) and nothing may be empty. Whatever it rejects is
    # located precisely by the slow path below.
    if not optional_empty and raw.count(b",") == (rows + 1) * (len(header) - 1):
        columns = _read_fast(path, required, text_columns, index, rows)
    if columns is None:
        columns = _read_checked(path, raw, required, text_columns, optional_empty, header, index)
    for name in flag_columns:
        array = columns[name]
        wrong = np.flatnonzero((array != 0.0) & (array != 1.0))
        if wrong.size:
            k = int(wrong[0])
            raise ResultsError(
                f"{path}:{k + 2}: column '{name}' (field {index[name] + 1}): expected 0 or 1, got {array[k]:g}")
    return Table(path, columns, rows)


def _read_fast(path, required, text_columns, index, rows):
    numeric = [name for name in required if name not in text_columns]
    try:
        kw = {"delimiter": ",", "skiprows": 1, "comments": None, "encoding": "utf-8", "ndmin": 2}
        data = np.loadtxt(path, usecols=[index[n] for n in numeric], dtype=np.float64, **kw)
        text = {n: np.loadtxt(path, usecols=[index[n]], dtype=str, **kw)[:, 0] for n in text_columns
                if n in required}
    except (ValueError, UnicodeDecodeError):
        return None
    if data.shape[0] != rows:
        return None
    columns = {n: np.ascontiguousarray(data[:, k]) for k, n in enumerate(numeric)}
    columns.update({n: [v.strip() for v in values.tolist()] for n, values in text.items()})
    return columns


def _read_checked(path, raw, required, text_columns, optional_empty, header, index):
    """Field-by-field reading that names the first bad line and column."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[:err.start].count(b"\n") + 1
        raise ResultsError(f"{path}:{line}: expected UTF-8 text, got byte 0x{raw[err.start]:02x}") from None
    lines = text[:-1].split("\n")
    if lines[-1].endswith("\r"):
        lines = [line.rstrip("\r") for line in lines]
    rows = [line.split(",") for line in lines[1:]]
    width = len(header)
    for k, row in enumerate(rows):
        if len(row) != width:
            line = k + 2
            if len(row) == 1 and not row[0].strip():
                raise ResultsError(f"{path}:{line}: empty line")
            raise ResultsError(
                f"{path}:{line}: expected {width} fields as in the header, got {len(row)}")
    fields = list(zip(*rows))
    columns = {}
    for name in required:
        col = index[name]
        values = fields[col]
        if name in text_columns:
            columns[name] = [v.strip() for v in values]
            continue
        if name in optional_empty:
            values = tuple("nan" if not v.strip() else v for v in values)
        try:
            columns[name] = np.array(values, dtype=np.float64)
            continue
        except ValueError:
            bad = _first_non_number(values)
        got = values[bad].strip()
        got = f"'{got}'" if got else "an empty field"
        raise ResultsError(
            f"{path}:{bad + 2}: column '{name}' (field {col + 1}): expected a number, got {got}")
    return columns


def _first_non_number(values):
    """Index of the first field that is not a number (called once numpy's
    parser has rejected the column, so one exists)."""
    for k, v in enumerate(values):
        if not _NUMBER.match(v.strip()):
            return k
    for k, v in enumerate(values):
        try:
            float(v)
        except ValueError:
            return k
    return 0


def read_run_csv(path):
    table = read_csv(path, RUN_COLUMNS, RUN_TEXT_COLUMNS, flag_columns=RUN_FLAG_COLUMNS)
    return _check_run(table, lambda k: f"{path}:{k + 2}")


def read_run_npz(path):
    """Reads <controller>.npz (--log-format npz): one array per CSV column."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            names = archive.files
            for name in RUN_COLUMNS:
                if name not in names:
                    raise ResultsError(f"{path}: missing array '{name}' (archive has {len(names)} arrays)")
            columns = {name: archive[name] for name in RUN_COLUMNS}
    except FileNotFoundError:
        raise ResultsError(f"{path}: file not found") from None
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise ResultsError(f"{path}: not a readable npz archive: {err}") from None
    rows = len(columns["t"])
    for name, array in columns.items():
        if array.ndim != 1 or len(array) != rows:
            raise ResultsError(f"{path}: array '{name}': expected {rows} values, got shape {array.shape}")
        if name in RUN_TEXT_COLUMNS:
            columns[name] = [str(v) for v in array.tolist()]
        elif array.dtype.kind not in "fiub":
            raise ResultsError(f"{path}: array '{name}': expected numbers, got dtype {array.dtype}")
        else:
            columns[name] = np.asarray(array, dtype=np.float64)
    if rows < 1:
        raise ResultsError(f"{path}: no rows")
    where = lambda k: f"{path}: row {k}"  # noqa: E731
    for name in RUN_FLAG_COLUMNS:
        wrong = np.flatnonzero((columns[name] != 0.0) & (columns[name] != 1.0))
        if wrong.size:
            k = int(wrong[0])
            raise ResultsError(f"{where(k)}: array '{name}': expected 0 or 1, got {columns[name][k]:g}")
    return _check_run(Table(path, columns, rows), where)


def read_run_log(path):
    """Reads a run's log, CSV or npz by the file's extension."""
    return read_run_npz(path) if path.endswith(".npz") else read_run_csv(path)


def _check_run(table, where):
    """Status names, time increasing; +-inf drawn like nan. where(k): the place of row k."""
    for k, status in enumerate(table["status"]):
        if status not in STATUS_VALUES:
            raise ResultsError(
                f"{where(k)}: column 'status': expected one of {', '.join(STATUS_VALUES)}, got '{status}'")
    for name in RUN_COLUMNS:  # a diverged run: +-inf is drawn like nan, as a gap
        values = table.columns[name]
        if name not in RUN_TEXT_COLUMNS and name != "t" and np.isinf(values).any():
            table.columns[name] = np.where(np.isinf(values), np.nan, values)
    t = table["t"]
    steps = np.diff(t)
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ResultsError(f"{where(int(bad[0]))}: column 't': expected a finite time, got {t[bad[0]]}")
    bad = np.flatnonzero(steps <= 0.0)
    if bad.size:
        k = int(bad[0]) + 1
        raise ResultsError(f"{where(k)}: column 't': expected time to increase, got {t[k]!r} after {t[k - 1]!r}")
    return table


def read_reference_csv(path):
    return read_csv(path, REFERENCE_COLUMNS, optional_empty=REFERENCE_OPTIONAL)


def _json_error(path, where, expected, got):
    return ResultsError(f"{path}: {where}: expected {expected}, got {json.dumps(got)[:60]}")


def read_summary(path):
    """Parses summary.json and checks the parts the report relies on."""
    try:
        with open(path, encoding="utf-8") as f:
            summary = json.load(f)
    except json.JSONDecodeError as err:
        raise ResultsError(f"{path}:{err.lineno}:{err.colno}: invalid JSON: {err.msg}") from None
    except UnicodeDecodeError:
        raise ResultsError(f"{path}: expected UTF-8 text") from None
    except OSError as err:
        raise ResultsError(f"{path}: cannot read: {err.strerror}") from None
    if not isinstance(summary, dict):
        raise _json_error(path, "top level", "an object", summary)
    runs = summary.get("runs")
    if not isinstance(runs, list) or not runs:
        raise _json_error(path, "runs", "a non-empty list of runs", runs)
    for i, run in enumerate(runs):
        if not isinstance(run, dict):
            raise _json_error(path, f"runs[{i}]", "an object", run)
        if not isinstance(run.get("controller"), str) or not run["controller"]:
            raise _json_error(path, f"runs[{i}].controller", "a controller name", run.get("controller"))
        for key, kind, name in (("csv", str, "a file name"), ("npz", str, "a file name"),
                                ("label", str, "a text"),
                                ("metrics", dict, "an object")):
            if key in run and not isinstance(run[key], kind):
                raise _json_error(path, f"runs[{i}].{key}", name, run[key])
        key = "npz" if "npz" in run else "csv"
        log = run.get(key, run["controller"] + ".csv")
        if os.path.basename(log) != log:
            raise _json_error(path, f"runs[{i}].{key}", "a file name inside the results folder", log)
    if "settings" in summary and not isinstance(summary["settings"], dict):
        raise _json_error(path, "settings", "an object", summary["settings"])
    return summary


def load(directory):
    """Loads a results folder. Raises ResultsError for anything unusable."""
    if not os.path.isdir(directory):
        raise ResultsError(f"{directory}: not a results folder (no such directory)")
    summary_path = os.path.join(directory, "summary.json")
    summary = read_summary(summary_path) if os.path.exists(summary_path) else None
    if summary is not None:
        if not any("csv" in r or "npz" in r for r in summary["runs"]) and all(
                not os.path.exists(os.path.join(directory, r["controller"] + ".csv"))
                for r in summary["runs"]):
            raise ResultsError(f"{summary_path}: the runs have no log (written with --summary-only?): "
                               "no figures without <controller>.csv or .npz")
        entries = [(r["controller"], r.get("npz") or r.get("csv", r["controller"] + ".csv"),
                    r.get("label") or KNOWN_CONTROLLERS.get(r["controller"], r["controller"]),
                    r.get("metrics", {})) for r in summary["runs"]]
    else:
        entries = [(c, c + ".csv", label, {}) for c, label in KNOWN_CONTROLLERS.items()
                   if os.path.exists(os.path.join(directory, c + ".csv"))]
        if not entries:
            raise ResultsError(
                f"{directory}: not a results folder: no summary.json and none of "
                + ", ".join(c + ".csv" for c in KNOWN_CONTROLLERS))
    runs = [Run(c, label, read_run_log(os.path.join(directory, log)), metrics)
            for c, log, label, metrics in entries]
    ref_path = os.path.join(directory, "reference.csv")
    reference = read_reference_csv(ref_path) if os.path.exists(ref_path) else None
    return Results(directory, runs, reference, summary)
