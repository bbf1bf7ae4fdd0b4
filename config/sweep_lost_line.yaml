# The study that set what the online correction does where the camera's line is lost
# (`sweep config/sweep_lost_line.yaml --out docs/data/study_lost_line --workers 2`, docs/camera.md):
# Delta y held for correction_return_time past the horizon, then back to the plan with that time
# constant; 10 s holds it to the passage's end in effect (correction_lost: hold). With the camera's
# images, on the defaults and two cells of the variations. 15 whole runs (about 80 s each).
experiments: [2]
set: {vision.source: camera}
grid:
  cutting_controller.correction_return_time: [0.02, 0.05, 0.1, 0.2, 10]   # s (default 0.05)
cells:
  default: {}
  soft: {tissue.material.young_modulus: 25000}
  pull140: {pulling_controller.desired_force: 140}
timeout_s: 900
