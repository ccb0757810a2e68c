#!/usr/bin/env bash
# Reproduces the tables of docs/results.md: runs `fmpc compare` on every
# shipped closed-loop scenario (with the default allocation, and with the
# measured tyre force as the steering law's feedback) into out/results/, then
# prints the tables as Markdown. Usage: scripts/results.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
fmpc=${1:-build}/bin/fmpc
out=out/results
for scenario in paper paper_clothoid double_lane_change low_mu_curve racetrack; do
  "$fmpc" compare "$scenario" --quiet --no-figures --out "$out/$scenario"
  "$fmpc" compare "$scenario" --quiet --no-figures --out "$out/${scenario}_measured" \
    --set allocation.force_feedback=measured
  "$fmpc" compare "$scenario" --quiet --no-figures --out "$out/${scenario}_kinodynamic" \
    --set sim.plant=kinodynamic
done
"$fmpc" compare paper --quiet --no-figures --out "$out/paper_prediction_cost" \
  --set controller.horizon.input_cost=prediction
"$fmpc" compare paper --quiet --no-figures --out "$out/paper_prediction_cost_kinodynamic" \
  --set controller.horizon.input_cost=prediction --set sim.plant=kinodynamic
/usr/bin/python3 scripts/results_table.py "$out"
