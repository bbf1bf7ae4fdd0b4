# Figures measured by the scripts in benchmarks/, as they were measured (transcribed from each
# run's output). docs/ shows them through `make docs` (arms_cell/study/docs_tables.py); to
# update one, re-run its command and change its row here (keep `measured` true), then `make docs`.
# The node graph's figures are not here: they come from speed/bench_graph.txt whole.

speed:
  measured: 2026-12-14 to 2026-12-16, on this 2-core machine (dates per row)
  columns: [what, figure, script, measured]
  rows:
    - ["tissue and cutting per 1 ms period, 960 nodes and 80 links (the default)", "0.21 ms with numba, 1.48 ms with numpy", benchmarks/bench_tissue.py, 2026-12-14]
    - ["the scene alone (both arms in PyBullet, the tissue, the cutting), 520 / 960 / 1596 nodes", "0.28 / 0.33 / 0.53 ms per period: ×3.6 / ×3.0 / ×1.9 real time", benchmarks/bench_scene.py, 2026-12-14]
    - ["the whole cell in one process (scene, camera, both controllers, supervisor, figures)", "1.06 ms per period: ×0.94 real time", benchmarks/bench_scene.py, 2026-12-16]
    - ["the graph's messaging alone (the cell's messages, topics, QoS and loop; no physics, no laws)", "×0.78–0.91 with the recorder taking every message (one run of four ×0.52); ×0.85–1.04 without it; ×2.1–2.9 for the sim and the cutting controller alone", benchmarks/bench_lockstep_floor.py, 2026-12-16]
    - ["one delivery between two processes (a JointState per ms)", "0.09–0.14 ms of CPU for the writer, 0.17–0.23 ms for the reader (a bare 1 ms sleep: 0.03–0.05 ms)", benchmarks/bench_lockstep_floor.py, 2026-12-16]
    - ["one JointState round trip between two processes, by how each side waits", "median 0.19–0.25 ms with a wait set, 0.53–1.03 ms with SingleThreadedExecutor.spin_once, 0.19 ms with EventsExecutor.spin_once", benchmarks/bench_round_trip.py, 2026-12-16]

backends:
  measured: 2026-12-16
  command: python benchmarks/bench_backends.py --mesh 16 6 5
  how: "pull at 100 N for 0.4 s, cut the top links along the guide line at 0.5 m/s, hold 0.2 s; each backend next to the lattice on the next finer mesh; cost per 1 ms period of the tissue: lattice 0.09 / 0.14 ms (numba), PyBullet 45 / 79 ms at 520 / 960 nodes"
  columns: [mesh per muscle, "13 × 5 × 4: lattice", pybullet, "16 × 6 × 5: lattice", pybullet, "19 × 7 × 6: lattice"]
  rows:
    - [guide-line drift before each cut, 6.5 mm, 6.7 mm, 6.6 mm, 6.8 mm, 6.6 mm]
    - [valley opening at the end, 10.0 mm, 9.5 mm, 7.9 mm, 7.1 mm, 6.9 mm]
    - [grip travel, 61.8 mm, 71.1 mm, 39.5 mm, 41.5 mm, 39.2 mm]
    - [top links cut / broken, 13 / 0, 13 / 0, 16 / 0, 16 / 0, 19 / 0]

camera_cost:
  measured: 2026-12-16
  command: python benchmarks/bench_camera.py
  how: 4 s of experiment 2, quiet machine, load 0.6
  columns: [what, camera, geometric]
  rows:
    - [rendering a frame (320 × 240), 32.9 ms, —]
    - [extracting its line, 1.4 ms, —]
    - ["CPU per simulated second, at 30 Hz", 1.03 s, —]
    - [in-process runner, ×0.39 real time, ×0.88]
    - [node graph while stepping, "×0.158 (7 nodes)", "×0.256 (6 nodes)"]
    - [bag size per simulated second, 6.2 MB, 0.9 MB]

ray:
  measured: 2026-12-16
  command: python benchmarks/bench_sweep.py --runs N
  how: "N in-process runs of 6 s simulated time, first one after the other in one process, then on a local Ray with 2 workers; quiet machine"
  columns: [runs, load before → after, sequential, "Ray, 2 workers", speed-up, "with Ray's start-up", ray.init, no-op task round trip, overhead per run (mean / max)]
  rows:
    - [6, 1.95 → 1.53, 39.7 s, 24.0 s, ×1.65, ×1.43, 2.2 s, 1.6 ms, 0.33 / 0.77 s]
    - [12, 1.39 → 1.64, 77.7 s, 38.4 s, ×2.02, ×1.85, 2.5 s, 2.1 ms, 0.19 / 0.88 s]

startup:
  measured: 2026-12-23
  command: python benchmarks/bench_startup.py --repeats 3
  how: "three runs per load on this 2-core machine; 'before': the launcher that started the recorder first and waited for it, two runs earlier the same day; import times by package (the self time of its modules) for the sim and the controllers"
  columns: [what, idle, CPU hog on every core]
  rows:
    - [from `cell` to the sim's first state, 10.7–11.6 s, 11.5–13.9 s]
    - [the same before every node started at once, 10.8 / 11.6 s, 12.0 / 15.2 s]
    - ["a node's set-up (from its process's start: imports, parameters, models)", 4.5–6.1 s, 5.1–8.1 s]
    - ["then its wait for the graph (discovery, 1 s of lockstep.start_grace)", 1.0–4.7 s, 1.0–4.7 s]
    - [import time per node, "scipy 0.47–0.50 s (scipy.interpolate through arms_cell.vision.guide_line), numpy 0.21–0.24 s, numba 0.19–0.24 s, pinocchio 0.08–0.09 s, rclpy 0.08–0.09 s", —]

orphaned_cell:
  measured: 2026-12-23
  command: python benchmarks/bench_orphaned_cell.py --repeats 3
  how: "experiment 2 at the defaults, `cell` killed once the first approach has begun; before: the sim waited 2 s for every reader's acknowledgement, the dead launcher's too"
  columns: [what, figure]
  rows:
    - ["`cell` killed (SIGKILL) mid-run: no process of the cell left after", "1.93–2.64 s (the sim's 0.5 s hold of the arms included; before: 4.81–5.13 s)"]

correction_bound:
  measured: 2026-12-24
  command: python benchmarks/correction_bound.py [--set ...]
  how: "experiment 2 in one process, geometric line; the bound replaces each new line's measurement by the true valley's offset from the plan at the knife, read when the line arrives: no latency, no noise"
  columns: [cell, "the cell's correction: RMS per passage (mm)", max per passage (mm), "the true valley at the knife: RMS per passage (mm)", max per passage (mm)]
  rows:
    - [the defaults, 0.13/0.12/0.16/0.13/0.32, 0.39/0.58/0.46/0.48/0.97, 0.09/0.10/0.11/0.11/0.30, 0.33/0.41/0.41/0.37/1.02]
    - ["soft (`tissue.material.young_modulus=25000`)", 0.20/0.24/0.27/0.25/1.04, 0.98/1.13/0.89/1.01/4.12, 0.18/0.23/0.24/0.24/1.00, 0.77/0.99/1.06/1.04/3.91]
    - ["pull140 (`pulling_controller.desired_force=140`)", 0.17/0.19/0.20/0.18/0.48, 0.74/0.76/0.67/0.69/1.51, 0.14/0.15/0.17/0.17/0.47, 0.55/0.68/0.74/0.63/1.72]
    - ["sparse (`tissue.aponeurosis.stride_x=2`)", 0.15/0.17/0.16/0.18/0.30, 0.65/0.65/0.55/0.58/1.19, 0.10/0.09/0.09/0.11/0.25, 0.63/0.52/0.53/0.49/1.24]
    - ["soft, a line every period (`camera.rate_hz=1000 camera.latency=0 cutting_controller.correction_window=0.01`)", 0.14/0.19/0.19/0.20/0.85, 0.60/0.99/1.04/0.95/3.46, 0.13/0.17/0.18/0.17/0.79, 0.57/1.01/1.08/0.96/3.49]
    - ["soft, a line every period and the knife's loop 3.3 times as fast (the same and `cutting_controller.kp_position=10000 cutting_controller.kd_position=200`)", 0.10/0.12/0.13/0.13/0.34, 0.70/1.11/1.23/1.13/2.13, 0.10/0.12/0.13/0.12/0.32, 0.68/1.12/1.20/1.08/2.16]