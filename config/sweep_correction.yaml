# The study that set the online correction's defaults (`sweep config/sweep_correction.yaml --out
# DIR`, docs/studies.md): how far ahead of the knife Delta y is measured, with and without the
# valley's shape carried back to the knife, on the defaults and on the softest tissue of the
# scorecard. 4 x 2 x 2 = 16 whole runs of experiment 2.
experiments: [2]
grid:
  cutting_controller.correction_lookahead: [0.01, 0.02, 0.03, 0.04]   # m (default 0.02)
  cutting_controller.correction_shape: [true, false]                  # default true
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}
timeout_s: 900
