# The study of the pull's damping (`sweep config/sweep_pull_damping.yaml --out DIR`, docs/studies.md):
# when one of the last links is cut, the retaining force drops by its share and the pulling arm's
# impedance (M x'' + D x' = force error) lets B go at about dF / D, so D sets how fast the valley
# moves under the knife then. The default D and 2.4, 4.8 and 9.6 times it, on the defaults, the
# two cells whose passage 5 is the weakest and the camera's images. 4 x 4 = 16 whole runs of
# experiment 2 (12 with the geometric line, about 35 s each; 4 with the camera's, 100 s).
experiments: [2]
grid:
  pulling_controller.damping: [250, 600, 1200, 2400]      # N s/m (default 250)
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}            # E x0.5 (Pa)
  pull140: {pulling_controller.desired_force: 140}        # N
  camera: {vision.source: camera}                         # the guide line from the eye-in-hand camera's images
timeout_s: 1800
