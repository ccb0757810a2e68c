#!/usr/bin/env bash
# The mismatch and disturbance grid of docs/results.md ("The full
# controllers"): fmpc and ltv (and their paper variants) on `paper` and
# `double_lane_change` with the plant's mass, yaw inertia and cornering
# stiffness ±20 %, a μ estimate of 1.0 on a 0.6 road, a 1.5 kN side force from
# t = 3 s, a 3 % grade, a 5 % bank, and on `paper` a μ = 0.5 patch from halfway
# through the driven part of the curve. Runs into out/robustness/ and prints
# the table. Usage: scripts/robustness.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
fmpc=$(realpath "${1:-build}/bin/fmpc")
out=out/robustness
rm -rf "$out"
mkdir -p "$out"
controllers=fmpc_paper,ltv_paper,fmpc,ltv
cells=(
  "nominal|"
  "mass +20 %|plant.mass_scale=1.2"
  "mass -20 %|plant.mass_scale=0.8"
  "yaw inertia +20 %|plant.yaw_inertia_scale=1.2"
  "yaw inertia -20 %|plant.yaw_inertia_scale=0.8"
  "cornering stiffness +20 %|plant.cornering_stiffness_scale=1.2"
  "cornering stiffness -20 %|plant.cornering_stiffness_scale=0.8"
  "mu estimate 1.0, road 0.6|road.mu=0.6 controller.mu_estimate=1.0"
  "side force 1.5 kN from 3 s|disturbance.side_force=1500 disturbance.start=3"
  "grade 3 %|road.grade=0.03"
  "bank 5 %|road.bank=0.05"
)
n=0
run() {  # scenario, label, sets...
  local scenario=$1 label=$2
  shift 2
  n=$((n + 1))
  local dir
  dir="$out/$(basename "$scenario" .yaml)__$(printf '%02d' "$n")"
  local args=()
  for s in "$@"; do args+=(--set "$s"); done
  "$fmpc" compare "$scenario" --controllers "$controllers" --quiet --no-figures --out "$dir" \
    "${args[@]}" >/dev/null
  echo "$label" >"$dir/cell.txt"
}
for scenario in paper double_lane_change; do
  for cell in "${cells[@]}"; do
    label=${cell%%|*}
    read -ra sets <<<"${cell#*|}"
    run "$scenario" "$label" "${sets[@]}"
  done
done
# The μ patch: paper with road.patches (a list, so a scenario file of its own).
sed 's/^road:$/road:\n  patches:\n    - {s_start: 90, s_end: 300, mu: 0.5}/' scenarios/paper.yaml \
  | sed 's/^name: paper$/name: paper_mu_patch/' >"$out/paper_mu_patch.yaml"
FMPC_DATA_DIR=$(pwd) run "$out/paper_mu_patch.yaml" "mu patch 0.5 from s = 90 m"
/usr/bin/python3 scripts/robustness_table.py "$out"
