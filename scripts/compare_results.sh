#!/usr/bin/env bash
# Bit-identity check of a refactor: runs every shipped scenario (or a subset)
# with the fmpc CLI of a baseline commit and with the current build, and
# compares every summary.json and CSV file byte for byte, except the fields
# that measure wall time and so differ from run to run.
#
# Usage: scripts/compare_results.sh [options]
#   --baseline COMMIT     baseline commit (default 3cce0b0, the last commit before issue 9)
#   --baseline-bin PATH   use this baseline fmpc binary instead of building COMMIT
#   --new-bin PATH        the fmpc binary under test (default build/bin/fmpc)
#   --scenarios "A B"     shipped scenario names (default: every scenarios/*.yaml)
#   --set KEY=VALUE       forwarded to every `fmpc compare` run (repeatable),
#                         e.g. --set sim.plant=kinodynamic
#   --controllers LIST    the baseline's controller names, forwarded to
#                         `fmpc compare --controllers` (default: fmpc,fmpc_held,ltv);
#                         the new build gets the same list renamed by --names
#   --names MAP           baseline=new controller names, comma-separated (default
#                         fmpc=fmpc_paper,fmpc_held=fmpc_paper_held,ltv=ltv_paper: the
#                         paper-faithful controllers were renamed after 3cce0b0);
#                         the new build's files and summary entries are compared
#                         under the baseline's names, and run labels are not compared
#   --work DIR            results and the baseline build (default out/compare)
#   --strict-keys         also fail on settings keys and CSV columns that only one
#                         build writes
#   --tolerance REL       numbers equal when |a - b| <= REL*max(1, |a|, |b|)
#                         (text still exactly; default 0: exact, bit-identical)
#
# The baseline is built once in a git worktree of COMMIT (detached) at
# DIR/baseline-<sha>/src, with its own build folder DIR/baseline-<sha>/build
# (Release, tests and benchmarks off, ccache if installed, only the fmpc_cli
# target), and reused on the next call. Each scenario runs as
#   fmpc compare <scenario> --out <folder> --no-figures --quiet [--set ...]
# with both binaries; every file of the two results folders is compared.
#
# Excluded from the comparison (timing-dependent; nothing else in the results
# depends on the clock, see src/sim/runner.cpp and src/control/mpc.cpp):
#   summary.json: runs[].metrics.wall_time_s,
#                 runs[].metrics.solve_time_us.{mean,p50,p99,max},
#                 runs[].metrics.step_time_us.{mean,p50,p99,max}
#   *.csv:        the columns solve_time_us and step_time_us
# Every other value is compared as the exact text the binary wrote (numbers
# included), so the check is bit-identical at the printed precision. CSV
# columns are matched by name: a column that only one build writes (a log
# column added or removed) is listed but not counted as a difference unless
# --strict-keys; every column both write is compared.
# summary.json's `settings` echoes the options (inputs, not results): a key
# that only one build writes (an option added, renamed or removed) is listed
# but not counted as a difference unless --strict-keys; a changed value of a
# key both write is a difference. A metric only the new build writes (a
# metric added) is listed, not counted; one only the baseline writes is. When results change on purpose, move the
# default baseline (and CI's) to the commit that changed them.
#
# Prints one line per file and a table of files compared / identical /
# different; exits 1 on any difference or missing file, 2 on a usage or build
# error.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

baseline=3cce0b0
baseline_bin=""
new_bin=build/bin/fmpc
scenarios=""
work=out/compare
strict_keys=0
tolerance=0
extra=()
controllers=fmpc,fmpc_held,ltv
names_map=fmpc=fmpc_paper,fmpc_held=fmpc_paper_held,ltv=ltv_paper
while (($#)); do
  case "$1" in
    --baseline) baseline=$2; shift 2 ;;
    --baseline-bin) baseline_bin=$2; shift 2 ;;
    --new-bin) new_bin=$2; shift 2 ;;
    --scenarios) scenarios=$2; shift 2 ;;
    --set) extra+=(--set "$2"); shift 2 ;;
    --controllers) controllers=$2; shift 2 ;;
    --names) names_map=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --strict-keys) strict_keys=1; shift ;;
    --tolerance) tolerance=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare_results: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [[ -z "$scenarios" ]]; then
  scenarios=$(for f in scenarios/*.yaml; do basename "$f" .yaml; done | tr '\n' ' ')
fi
if [[ ! -x "$new_bin" ]]; then
  echo "compare_results: no binary under test at $new_bin (build fmpc_cli or pass --new-bin)" >&2
  exit 2
fi
new_bin=$(realpath "$new_bin")
mkdir -p "$work"
work=$(realpath "$work")

# ---- the baseline binary ----------------------------------------------------
if [[ -z "$baseline_bin" ]]; then
  sha=$(git rev-parse --verify "$baseline^{commit}")
  src="$work/baseline-${sha:0:12}/src"
  bld="$work/baseline-${sha:0:12}/build"
  if [[ ! -d "$src" ]]; then
    git worktree add --detach "$src" "$sha" >/dev/null
  fi
  launcher=()
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  if [[ ! -f "$bld/CMakeCache.txt" ]]; then
    cmake -S "$src" -B "$bld" -G Ninja -DCMAKE_BUILD_TYPE=Release -DFMPC_BUILD_TESTS=OFF \
      -DFMPC_BUILD_BENCH=OFF "${launcher[@]}" >/dev/null
  fi
  cmake --build "$bld" --target fmpc_cli -j "$(nproc)" >/dev/null
  baseline_bin="$bld/bin/fmpc"
fi
if [[ ! -x "$baseline_bin" ]]; then
  echo "compare_results: no baseline binary at $baseline_bin" >&2
  exit 2
fi
baseline_bin=$(realpath "$baseline_bin")

# ---- run both ----------------------------------------------------------------
declare -A rename=()
IFS=, read -ra pairs <<<"$names_map"
for pair in "${pairs[@]}"; do
  [[ -n "$pair" ]] && rename[${pair%%=*}]=${pair#*=}
done
new_controllers=()
IFS=, read -ra listed <<<"$controllers"
for c in "${listed[@]}"; do new_controllers+=("${rename[$c]:-$c}"); done
new_list=$(IFS=,; echo "${new_controllers[*]}")
for scenario in $scenarios; do
  for side in baseline new; do
    bin=$baseline_bin
    list=$controllers
    if [[ $side == new ]]; then bin=$new_bin; list=$new_list; fi
    out="$work/$side/$scenario"
    rm -rf "$out"
    new_only=()
    [[ $side == new ]] && new_only=(--set sim.log_period=0.001)  # the baseline logs every 1 ms
    "$bin" compare "$scenario" --out "$out" --no-figures --quiet --controllers "$list" "${extra[@]}" \
      "${new_only[@]}"
    if [[ $side == new ]]; then
      for old in "${!rename[@]}"; do
        new=${rename[$old]}
        if [[ -f "$out/$new.csv" ]]; then mv "$out/$new.csv" "$out/$old.csv"; fi
      done
    fi
  done
done

# ---- compare -----------------------------------------------------------------
STRICT_KEYS=$strict_keys NAMES_MAP=$names_map TOLERANCE=$tolerance /usr/bin/env python3 - "$work/baseline" "$work/new" $scenarios <<'EOF'
import json, os, sys

base_root, new_root, scenarios = sys.argv[1], sys.argv[2], sys.argv[3:]
strict_keys = os.environ.get("STRICT_KEYS") == "1"
# new name -> baseline name, for the new build's runs[].controller and .csv
RENAMED = {p.split("=", 1)[1]: p.split("=", 1)[0]
           for p in os.environ.get("NAMES_MAP", "").split(",") if "=" in p}
try:
    TOLERANCE = float(os.environ.get("TOLERANCE", "0"))
except ValueError:
    TOLERANCE = -1.0
if not TOLERANCE >= 0.0:
    print(f"compare_results: --tolerance expects a number >= 0, got {os.environ.get('TOLERANCE')!r}",
          file=sys.stderr)
    sys.exit(2)
largest = [0.0, ""]  # largest relative difference accepted by the tolerance, and where


class Num(str):
    """A JSON number, kept as the text the binary wrote."""


def same(a, b, where, numeric):
    """Exact text, or (with --tolerance) numbers within REL*max(1, |a|, |b|)."""
    if a == b:
        return True
    if TOLERANCE == 0.0 or not numeric:
        return False
    try:
        x, y = float(a), float(b)
    except ValueError:
        return False
    rel = abs(x - y) / max(1.0, abs(x), abs(y))
    if not rel <= TOLERANCE:
        return False
    if rel > largest[0]:
        largest[:] = [rel, where]
    return True
TIMING_METRICS = ("wall_time_s", "solve_time_us", "step_time_us")
TIMING_COLUMNS = {"solve_time_us", "step_time_us"}


def flatten(node, path, out):
    """Dotted path -> the exact JSON text of every leaf (numbers as written)."""
    if isinstance(node, dict):
        for k, v in node.items():
            flatten(v, f"{path}.{k}" if path else k, out)
    elif isinstance(node, list):
        for i, v in enumerate(node):
            flatten(v, f"{path}[{i}]", out)
    else:
        out[path] = node


def timing_key(path):
    parts = path.split(".")
    return (len(parts) >= 3 and parts[0].startswith("runs[") and parts[1] == "metrics"
            and parts[2] in TIMING_METRICS)


def load_json(path):
    # Numbers kept as their text: the comparison is of what was written.
    with open(path) as f:
        return json.load(f, parse_float=Num, parse_int=Num)


def renamed(doc):
    """The new build's summary under the baseline's controller names."""
    for run in doc.get("runs", []) if isinstance(doc, dict) else []:
        name = run.get("controller")
        if name in RENAMED:
            run["controller"] = RENAMED[name]
            if run.get("csv") == name + ".csv":
                run["csv"] = RENAMED[name] + ".csv"
    return doc


def label_key(path):
    parts = path.split(".")
    return RENAMED and len(parts) == 2 and parts[0].startswith("runs[") and parts[1] == "label"


def compare_json(a_path, b_path):
    a, b = {}, {}
    flatten(load_json(a_path), "", a)
    flatten(renamed(load_json(b_path)), "", b)
    diffs, added = [], []
    for k in sorted(set(a) | set(b)):
        if timing_key(k) or label_key(k):
            continue
        if k not in a or k not in b:
            where = "the baseline" if k in a else "the new build"
            # An option either build lacks, or a metric the new build adds, is
            # listed, not counted; a metric the new build lost is a difference.
            listed = k.startswith("settings.") or (k in b and ".metrics." in k)
            (diffs if strict_keys or not listed else added).append(f"{k}: only in {where}")
        elif not same(a[k], b[k], f"{a_path}: {k}",
                      isinstance(a[k], Num) and isinstance(b[k], Num)):
            diffs.append(f"{k}: {a[k]} vs {b[k]}")
    return diffs, added


def compare_csv(a_path, b_path):
    with open(a_path) as f:
        a = f.read().splitlines()
    with open(b_path) as f:
        b = f.read().splitlines()
    if not a or not b:
        return ([] if a == b else ["one file is empty"]), []
    ha, hb = a[0].split(","), b[0].split(",")
    if len(set(ha)) != len(ha) or len(set(hb)) != len(hb):
        return [f"repeated column names: {a[0]!r} vs {b[0]!r}"], []
    # Columns only one build writes (added or removed) are listed, not compared
    # (a failure with --strict-keys); the columns both write are compared by name.
    only = [f"column {n}: only in the baseline" for n in ha if n not in hb] + [
        f"column {n}: only in the new build" for n in hb if n not in ha]
    common = [n for n in ha if n in hb and n not in TIMING_COLUMNS]
    ia = {n: i for i, n in enumerate(ha)}
    ib = {n: i for i, n in enumerate(hb)}
    pairs = [(name, ia[name], ib[name]) for name in common]
    diffs = list(only) if strict_keys else []
    added = [] if strict_keys else only
    if len(a) != len(b):
        diffs.append(f"{len(a) - 1} vs {len(b) - 1} rows")
    same_layout = ha == hb
    for row, (la, lb) in enumerate(zip(a[1:], b[1:]), start=1):
        if same_layout and la == lb:
            continue
        ca, cb = la.split(","), lb.split(",")
        if len(ca) != len(ha) or len(cb) != len(hb):
            diffs.append(f"row {row}: {len(ca)} vs {len(cb)} fields")
            continue
        for name, i, j in pairs:
            if not same(ca[i], cb[j], f"{a_path}: row {row} {name}", True):
                diffs.append(f"row {row} {name}: {ca[i]} vs {cb[j]}")
                break
        if len(diffs) >= 5:
            diffs.append("...")
            break
    return diffs, added


compared = identical = different = 0
table = []
for scenario in scenarios:
    a_dir, b_dir = os.path.join(base_root, scenario), os.path.join(new_root, scenario)
    names = sorted(set(os.listdir(a_dir)) | set(os.listdir(b_dir)))
    s_compared = s_identical = s_different = 0
    for name in names:
        if not (name.endswith(".csv") or name.endswith(".json")):
            continue
        a_path, b_path = os.path.join(a_dir, name), os.path.join(b_dir, name)
        s_compared += 1
        if not os.path.exists(a_path) or not os.path.exists(b_path):
            diffs, added = [f"missing in the {'new build' if os.path.exists(a_path) else 'baseline'}"], []
        elif name.endswith(".json"):
            diffs, added = compare_json(a_path, b_path)
        else:
            diffs, added = compare_csv(a_path, b_path)
        verdict = "different" if diffs else "identical"
        print(f"{scenario}/{name}: {verdict}")
        for d in diffs[:6]:
            print(f"    {d}")
        for k in added:
            print(f"    (not counted) {k}")
        if diffs:
            s_different += 1
        else:
            s_identical += 1
    table.append((scenario, s_compared, s_identical, s_different))
    compared += s_compared
    identical += s_identical
    different += s_different

width = max([len("scenario")] + [len(s) for s in scenarios])
print()
print(f"{'scenario':<{width}}  compared  identical  different")
for scenario, c, i, d in table + [("total", compared, identical, different)]:
    print(f"{scenario:<{width}}  {c:>8}  {i:>9}  {d:>9}")
if TOLERANCE > 0.0:
    print(f"tolerance {TOLERANCE:g}: largest accepted relative difference {largest[0]:.3g}"
          + (f" ({largest[1]})" if largest[1] else ""))
sys.exit(1 if different else 0)
EOF
