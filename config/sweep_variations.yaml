# The variations of the claims (`sweep config/sweep_variations.yaml --out DIR`, docs/results.md):
# the scorecard's cells (config/scorecard.yaml) in both experiments and both vision sources, no
# parameter tuned per cell. 11 cells x 2 experiments x 2 sources = 44 whole runs to separation
# (about 35 s each in one process with the geometric line, 100 s with the camera's images).
experiments: [1, 2]
grid:
  vision.source: [geometric, camera]
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}        # E x0.5 (Pa)
  stiff: {tissue.material.young_modulus: 100000}      # E x2
  pull60: {pulling_controller.desired_force: 60}      # N
  pull140: {pulling_controller.desired_force: 140}
  slippery: {tissue.table_friction: 0.1}              # Coulomb mu with the table
  grippy: {tissue.table_friction: 0.6}
  noisy: {camera.noise_sigma: 0.0006}                 # m: the guide line's noise x3 (geometric source)
  seed3: {camera.seed: 3}                             # another draw of that noise
  sparse: {tissue.aponeurosis.stride_x: 2}            # a link at every second node along x
  curved: {tissue.geometry.surface_curvature: 1.2}    # a more curved cutting surface
timeout_s: 1800
