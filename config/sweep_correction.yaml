# The study that set the online correction's defaults (`sweep config/sweep_correction.yaml --out
# DIR`, docs/studies.md): with the geometric line of the level cut read at the knife, whether the
# valley's shape is carried from the knife's x to where the knife will be when it follows, and
# over how long a window of lines Delta y is fitted, on the defaults and on the two cells whose
# last passage is the weakest. 2 x 3 x 3 = 18 whole runs of experiment 2.
experiments: [2]
grid:
  cutting_controller.correction_shape: [true, false]        # default true
  cutting_controller.correction_window: [0.1, 0.2, 0.4]     # s (default 0.2)
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}
  pull140: {pulling_controller.desired_force: 140}
timeout_s: 900
