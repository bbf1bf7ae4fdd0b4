# The scorecard's standard set of cells, version 1 (`score --out DIR`, docs/scorecard.md): the
# defaults and one change at a time of the tissue, the pull, the table, the camera, the links
# and the vision, each to a finished separation in experiment 2 (online correction). A
# controller's card is its figures on these cells; change a cell only with a new version
# (scorecard_v2.yaml), so that cards of one version compare.
experiments: [2]
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}        # E x0.5 (Pa)
  stiff: {tissue.material.young_modulus: 100000}      # E x2
  pull60: {pulling_controller.desired_force: 60}      # N
  pull140: {pulling_controller.desired_force: 140}
  slippery: {tissue.table_friction: 0.1}              # Coulomb mu with the table
  grippy: {tissue.table_friction: 0.6}
  noisy: {camera.noise_sigma: 0.0006}                 # m: the guide line's noise x3
  seed3: {camera.seed: 3}                             # another draw of that noise
  sparse: {tissue.aponeurosis.stride_x: 2}            # a link at every second node along x
  curved: {tissue.geometry.surface_curvature: 1.2}    # a more curved cutting surface
  camera: {vision.source: camera}                     # the guide line from the eye-in-hand camera's images
timeout_s: 1800
