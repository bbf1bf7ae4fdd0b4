# An example study (`sweep config/sweep_example.yaml --out DIR`, README "Studies"): how
# experiment 2 depends on the meat's stiffness and the pull, under two camera noise draws.
# 3 x 3 x 2 = 18 whole runs to separation (about 35-60 s each in one process).
experiments: [2]
grid:
  tissue.material.young_modulus: [25000, 50000, 100000]   # Pa: x0.5, the default, x2
  pulling_controller.desired_force: [60, 100, 140]         # N
  camera.seed: [0, 3]
timeout_s: 600
