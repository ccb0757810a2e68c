#!/usr/bin/env bash
# Fuzz every reader with libFuzzer under ASan + UBSan (docs/reliability.md).
#
#   scripts/fuzz.sh [--time SECONDS] [--jobs N] [--build DIR] [TARGET...]
#
# Builds the targets with clang++-14 (CMake option FMPC_FUZZ=ON, build folder
# build-fuzz/ unless --build), replays the regression inputs of
# tests/fuzz/regressions/<target>/ (every earlier finding; a failure stops the
# script), then fuzzes each TARGET (default: all) for SECONDS (default 600)
# from a corpus of the committed seeds (tests/fuzz/corpus/<target>/) and the
# shipped files (scenarios/, vehicles/, tracks/, ../shared/data QP files),
# copied into DIR/corpus/<target>/ where new inputs also go. A crash, a
# sanitizer report, a leak, an input slower than 30 s or above 2 GB RSS is
# written to DIR/artifacts/<target>/ and makes the script exit 1.
# Targets: those of tests/fuzz/CMakeLists.txt (FMPC_FUZZ_TARGETS): scenario
# overrides vehicle track qp_file path_csv gpx lanelet cli.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
time_per_target=600
jobs=1
build=build-fuzz
targets=()
while (($#)); do
  case $1 in
    --time) time_per_target=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) targets+=("$1"); shift ;;
  esac
done
read -ra all <<<"$(sed -n 's/^set(FMPC_FUZZ_TARGETS \(.*\))$/\1/p' tests/fuzz/CMakeLists.txt)"
((${#targets[@]})) || targets=("${all[@]}")
for t in "${targets[@]}"; do
  [[ " ${all[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target $t (one of ${all[*]})" >&2; exit 2; }
done

launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
start=$(date +%s)
CXX=clang++-14 cmake -G Ninja -B "$build" -DFMPC_FUZZ=ON -DFMPC_BUILD_TESTS=OFF \
  -DFMPC_BUILD_BENCH=OFF -DFMPC_BUILD_APPS=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" "${launcher[@]}" >/dev/null
cmake --build "$build" -j "$(nproc)" --target $(printf 'fuzz_%s ' "${targets[@]}")
echo "fuzz.sh: built in $(( $(date +%s) - start )) s"

# The seeds of one target: committed ones and the shipped files of its kind.
seed() {
  local t=$1 dir=$2
  mkdir -p "$dir"
  cp -n tests/fuzz/corpus/"$t"/* "$dir"/ 2>/dev/null || true
  case $t in
    scenario) cp -n scenarios/*.yaml "$dir"/ ;;
    vehicle) cp -n vehicles/*.yaml "$dir"/ ;;
    track|path_csv)  # every 10th row of each shipped track (a full one takes seconds a run)
      for f in tracks/*.csv; do
        [[ -e $dir/${f##*/} ]] || awk 'NR == 1 || NR % 10 == 2' "$f" >"$dir/${f##*/}"
      done ;;
    qp_file)
      # the small problems only (a large one makes each run slow)
      find ../shared/data/maros_meszaros/txt ../shared/data/mpc_qpbenchmark/txt -name '*.txt' \
        -size -20k -exec cp -n {} "$dir"/ \; 2>/dev/null || true ;;
  esac
}

# A libFuzzer dictionary of the scenario keys (docs/scenario_keys.md): the
# last component as a YAML key for the YAML targets, KEY= for --set lines.
dictionary() {
  local keys
  keys=$(grep -o '^| `[a-z_.N]*`' docs/scenario_keys.md | sed 's/^| `//; s/`$//')
  case $1 in
    scenario|vehicle) tr '.' '\n' <<<"$keys" | grep -v '^N$' | sort -u | sed 's/.*/"&: "/' >"$2" ;;
    overrides) sed 's/\.N\./.0./; s/.*/"&="/' <<<"$keys" >"$2" ;;
    cli)  # the subcommands and options of docs/cli.md
      { printf '"%s"\n' run compare scenarios keys qp plot sweep
        grep -o -- '--[a-z][a-z-]*' docs/cli.md | sort -u | sed 's/.*/"&"/'; } >"$2" ;;
    gpx) printf '%s\n' '<gpx>' '</gpx>' '<trk>' '<trkseg>' '<trkpt' 'lat="' 'lon="' \
      '<rte>' '<rtept' '/>' '<ele>' | sed 's/"/\\"/g; s/.*/"&"/' >"$2" ;;
    lanelet) printf '%s\n' '<lanelet id="' '</lanelet>' '<leftBound>' '<rightBound>' \
      '<point>' '</point>' '<x>' '</x>' '<y>' '</y>' '<successor ref="' |
      sed 's/"/\\"/g; s/.*/"&"/' >"$2" ;;
    *) return 1 ;;
  esac
}

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export FMPC_DATA_DIR=$root
status=0
for t in "${targets[@]}"; do
  bin=$build/fuzz/fuzz_$t
  regressions=(tests/fuzz/regressions/"$t"/*)
  if [[ -e ${regressions[0]} ]]; then
    echo "fuzz.sh: $t: replaying ${#regressions[@]} regression inputs"
    "$bin" -timeout=30 -rss_limit_mb=2048 "${regressions[@]}" >"$build/replay_$t.log" 2>&1 ||
      { tail -40 "$build/replay_$t.log"; echo "fuzz.sh: $t: a regression input fails"; exit 1; }
  fi
  corpus=$build/corpus/$t
  seed "$t" "$corpus"
  mkdir -p "$build/artifacts/$t"
  echo "fuzz.sh: $t: fuzzing $time_per_target s from $(ls "$corpus" | wc -l) inputs"
  extra=()
  dictionary "$t" "$build/$t.dict" && extra+=(-dict="$build/$t.dict")
  ((jobs > 1)) && extra+=(-jobs="$jobs" -workers="$jobs")  # logs in fuzz-N.log
  if ! "$bin" "$corpus" "${extra[@]}" -max_total_time="$time_per_target" -timeout=30 \
      -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$build/artifacts/$t/" >"$build/fuzz_$t.log" 2>&1; then
    tail -60 "$build/fuzz_$t.log"
    echo "fuzz.sh: $t: FAILED, reproducer in $build/artifacts/$t/"
    status=1
  fi
  grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "$build/fuzz_$t.log" |
    sed "s/^/fuzz.sh: $t: /" || true
  grep -E '#[0-9]+.*(DONE|INITED)' "$build/fuzz_$t.log" | tail -1 | sed "s/^/fuzz.sh: $t: /" || true
done
echo "fuzz.sh: done in $(( $(date +%s) - start )) s, status $status"
exit $status
