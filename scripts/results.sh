#!/usr/bin/env bash
# Reproduces the tables of docs/results.md: runs `fmpc compare` with the
# paper-faithful controllers on every shipped closed-loop scenario (with the
# default allocation, with the measured tyre force as the steering law's
# feedback, and on the model-exact plant) into out/results/, then prints the
# tables as Markdown. The full controllers' grid is scripts/robustness.sh.
# Usage: scripts/results.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
fmpc=${1:-build}/bin/fmpc
out=out/results
paper=(--controllers fmpc_paper,fmpc_paper_held,ltv_paper --quiet --no-figures)
for scenario in paper paper_clothoid double_lane_change low_mu_curve racetrack; do
  "$fmpc" compare "$scenario" "${paper[@]}" --out "$out/$scenario"
  "$fmpc" compare "$scenario" "${paper[@]}" --out "$out/${scenario}_measured" \
    --set allocation.force_feedback=measured
  "$fmpc" compare "$scenario" "${paper[@]}" --out "$out/${scenario}_kinodynamic" \
    --set sim.plant=kinodynamic
done
"$fmpc" compare paper "${paper[@]}" --out "$out/paper_prediction_cost" \
  --set controller.horizon.input_cost=prediction
"$fmpc" compare paper "${paper[@]}" --out "$out/paper_prediction_cost_kinodynamic" \
  --set controller.horizon.input_cost=prediction --set sim.plant=kinodynamic
/usr/bin/python3 scripts/results_table.py "$out"
