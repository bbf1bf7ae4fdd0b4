# The study that set the online correction's defaults (`sweep config/sweep_correction.yaml --out
# DIR`, docs/studies.md): with the geometric line of the level cut read at the knife, how far
# beyond the line's ends Delta y may still be read (correction_lookahead: the passage's start and
# end), with and without the valley's shape carried from the knife's x to where it will be when
# it follows, on the defaults and on the two cells whose last passage is the weakest.
# 4 x 2 x 3 = 24 whole runs of experiment 2.
experiments: [2]
grid:
  cutting_controller.correction_lookahead: [0.005, 0.01, 0.02, 0.04]  # m (default 0.02)
  cutting_controller.correction_shape: [true, false]                  # default true
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}
  pull140: {pulling_controller.desired_force: 140}
timeout_s: 900
