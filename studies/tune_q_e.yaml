# Tuning example (docs/sweep.md): the FMPC's lateral-error weight against
# tracking and steering effort on the paper scenario.
#   fmpc sweep studies/tune_q_e.yaml --out out/tune_q_e
scenario: paper
controllers: [fmpc]
grid:
  controller.fmpc.q_e: [1, 3, 10, 34.08, 100, 300, 1000, 3000]
