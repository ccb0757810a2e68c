#!/usr/bin/env bash
# Resource-limit test (docs/reliability.md): under prlimit (address space
# 2 GiB, CPU 60 s) every hostile input ends with exit 2 and one clean line
# naming the limit, never an out-of-memory kill or a CPU-time kill.
#   tests/reliability/resource_limits.sh FMPC_BINARY [WORK_DIR]
set -uo pipefail
fmpc=$(realpath "$1")
work=${2:-$(mktemp -d)}
mkdir -p "$work"
cd "$work" || exit 1
failures=0

# expect_ok NAME ARGS...: fmpc ARGS exits 0 within the limits.
expect_ok() {
  local name=$1
  shift
  local start=$SECONDS status
  prlimit --as=2147483648 --cpu=60 -- timeout 90 "$fmpc" "$@" >"$name.out" 2>"$name.err"
  status=$?
  if [[ $status -eq 0 ]]; then
    echo "ok   $name ($((SECONDS - start)) s): exit 0"
  else
    echo "FAIL $name: exit $status after $((SECONDS - start)) s, stderr:"
    head -5 "$name.err"
    failures=$((failures + 1))
  fi
}

# expect NAME PATTERN ARGS...: fmpc ARGS exits 2 within the limits, with one
# stderr line "fmpc: ..." matching PATTERN.
expect() {
  local name=$1 pattern=$2
  shift 2
  local start=$SECONDS status
  prlimit --as=2147483648 --cpu=60 -- timeout 90 "$fmpc" "$@" >"$name.out" 2>"$name.err"
  status=$?
  local lines
  lines=$(wc -l <"$name.err")
  if [[ $status -eq 2 && $lines -eq 1 ]] && grep -q '^fmpc: ' "$name.err" &&
     grep -qE -- "$pattern" "$name.err"; then
    echo "ok   $name ($((SECONDS - start)) s): $(cut -c1-150 "$name.err")"
  else
    echo "FAIL $name: exit $status after $((SECONDS - start)) s, stderr:"
    head -5 "$name.err"
    failures=$((failures + 1))
  fi
}

# A QP file asking for n = 100 000 (dense storage would take 80 GB).
printf 'name HUGE\nn 100000\nm 0\nbound_rows 0\nr 0\nP_nnz 0\nq\n' >huge_n.txt
expect qp_huge_n 'n \+ m|5000' qp huge_n.txt
# Reading from a device that never ends.
expect qp_dev_zero 'regular QP problem file' qp /dev/zero
# A YAML file above the size limit (sparse: takes no disk).
truncate -s 100M big.yaml
expect yaml_100mb 'MiB|bytes' run big.yaml --no-figures
# The largest YAML file allowed (1 MiB): one list of numbers, read and refused quickly.
/usr/bin/python3 -c "
import sys
head = 'path:\\n  type: waypoints\\n  x: ['
body = ', '.join(str(i) for i in range(200000))
text = (head + body)[:(1 << 20) - 3] .rsplit(',', 1)[0] + ']\\n'
open('largest.yaml', 'w').write(text)
"
expect yaml_largest_allowed 'path\.y' run largest.yaml --no-figures
# Nesting deeper than the parser allows (within the size limit).
/usr/bin/python3 -c "open('deep.yaml', 'w').write('a: ' + '[' * 400000 + ']' * 400000 + '\\n')"
expect yaml_deep_nesting 'nested less deeply' run deep.yaml --no-figures
# An unterminated quote: named at its line, not as a later key.
printf 'name: x\ndescription: "a road\npath:\n  type: segments\n' >quote.yaml
expect yaml_unterminated_quote 'quote.yaml:2: expected a closing "' run quote.yaml --no-figures
# A track of 1e7 m radius (6.3e7 m of centre line): refused before fitting.
/usr/bin/python3 -c "
import math
with open('huge_radius.csv', 'w') as f:
    f.write('# x_m,y_m,w_tr_right_m,w_tr_left_m\\n')
    for i in range(200):
        a = 2 * math.pi * i / 200
        f.write(f'{1e7 * math.cos(a):.3f},{1e7 * math.sin(a):.3f},5,5\\n')
"
expect track_radius_1e7 'at most 2e\+06 nodes' run racetrack --set path.file="$work/huge_radius.csv" --no-figures
# A track of a million rows 5 cm apart (it ran out of 2 GB in the spline fit).
/usr/bin/python3 -c "
import math
n = 1000000
r = n * 0.05 / (2 * math.pi)
with open('many_rows.csv', 'w') as f:
    for i in range(n):
        f.write(f'{r * math.cos(2 * math.pi * i / n):.4f},{r * math.sin(2 * math.pi * i / n):.4f},5,5\\n')
"
expect track_million_rows 'at most 100000 points' run racetrack --set path.file="$work/many_rows.csv" --no-figures
# A segment of 1e7 m, and a path of 1e8 nodes.
expect segment_length_1e7 'segments\.0\.length' run paper --set path.segments.0.length=1e7 --no-figures
expect path_nodes_1e8 'at most 2e\+06 nodes' run paper --set path.segments.1.length=1e5 \
  --set path.sample_spacing=0.001 --no-figures
# A speed ramp 5e7 m long (accel 1e-6 m/s^2): its table would have 1e8 nodes.
expect speed_ramp_nodes 'speed table of at most' run paper --set speed.accel=1e-6 --no-figures
# The finest speed spacing on a race track: linear in 1 / spacing (it was
# quadratic: 50 s on Monza), so it runs.
expect_ok speed_spacing_fine run racetrack --set speed.sample_spacing=0.01 --set sim.duration=0.05 \
  --out "$work/fine" --no-figures --quiet

if ((failures)); then
  echo "resource_limits: $failures failed"
  exit 1
fi
echo "resource_limits: all passed"
