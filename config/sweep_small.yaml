# A small study (`sweep config/sweep_small.yaml --out DIR`, docs/studies.md): how much slack
# muscle B's restraint may have before passage 5 suffers, in experiment 2.
# 4 whole runs to separation (one in-process cell each): about two rounds of one run on 2 workers.
experiments: [2]
grid:
  tissue.restraint.slack: [0.0, 0.01, 0.03, 0.05]   # m: a taut tie, the default, looser ties
timeout_s: 600
