#!/usr/bin/env bash
# Reproduces the six-controller table of docs/results.md ("Against the
# nonlinear MPC"): runs `fmpc compare` with fmpc_paper, ltv_paper, fmpc, ltv,
# nmpc_rti and nmpc on every shipped closed-loop scenario (twin-track plant,
# the default) into out/nmpc_results/<scenario>/, records each scenario's
# wall time, and nmpc once more with the paper variants' options into
# <scenario>_nmpc_paper/, then prints the tables (scripts/nmpc_results_table.py).
# step_steer is skipped: it is an open-loop manoeuvre (--controller open-loop).
# nmpc solves IPOPT to 1e-8 every sample (~30 ms): a Monza lap takes minutes.
# Usage: scripts/nmpc_results.sh [BUILD_DIR] [SCENARIO...]
#   extra `fmpc compare` arguments (e.g. --set sim.duration=60) in $FMPC_ARGS,
#   another output folder in $NMPC_RESULTS_OUT.
set -euo pipefail
cd "$(dirname "$0")/.."
fmpc=${1:-build}/bin/fmpc
shift || true
scenarios=("$@")
if [ ${#scenarios[@]} -eq 0 ]; then
  scenarios=(paper paper_clothoid double_lane_change low_mu_curve gpx_loop racetrack)
fi
out=${NMPC_RESULTS_OUT:-out/nmpc_results}
controllers=fmpc_paper,ltv_paper,fmpc,ltv,nmpc_rti,nmpc
mkdir -p "$out"
for scenario in "${scenarios[@]}"; do
  start=$(date +%s.%N)
  # shellcheck disable=SC2086  # FMPC_ARGS is a list of words
  nice -n 19 "$fmpc" compare "$scenario" --controllers "$controllers" --no-figures --quiet \
    --out "$out/$scenario" ${FMPC_ARGS:-}
  end=$(date +%s.%N)
  echo "$scenario $(echo "$end - $start" | bc)" | tee -a "$out/wall_times.txt"
  # nmpc on the paper variants' problem (control::PaperOptions: no force
  # rows, corridor, resistance feedforward, estimator or back-off; the
  # delay compensation, lag model and feedforward lead nmpc does not have).
  # shellcheck disable=SC2086
  nice -n 19 "$fmpc" compare "$scenario" --controllers nmpc --no-figures --quiet \
    --out "$out/${scenario}_nmpc_paper" --set controller.limits.forces=false \
    --set controller.limits.corridor=false --set controller.resistance_feedforward=false \
    --set controller.offset_free=false --set controller.limits.margin=0 \
    ${FMPC_ARGS:-}
  echo "${scenario}_nmpc_paper $(echo "$(date +%s.%N) - $end" | bc)" | tee -a "$out/wall_times.txt"
done
/usr/bin/python3 scripts/nmpc_results_table.py "$out"
