# The study of muscle B's restraint (`sweep config/sweep_restraint.yaml --out DIR`, docs/studies.md):
# does the tie of B to the rest of the carcass make passage 5's peak? Its slack (0: taut from the
# start) and its total stiffness (halved and doubled: the carcass as E A / w with E x0.5 and x2),
# on the defaults and on the two cells whose passage 5 is the weakest (the softest tissue, the
# strongest pull). 3 x 3 x 3 = 27 whole runs of experiment 2 with the geometric line.
experiments: [2]
grid:
  tissue.restraint.slack: [0.0, 0.005, 0.01]              # m (default 0.01)
  tissue.restraint.stiffness: [6250, 12500, 25000]        # N/m (default 12500)
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}            # E x0.5 (Pa)
  pull140: {pulling_controller.desired_force: 140}        # N
timeout_s: 900
