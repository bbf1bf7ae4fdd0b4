# How long the commands take, as measured (wall time on a 2-core machine). docs/ shows them
# through `make docs` (arms_cell/study/docs_tables.py); after measuring again, change the row
# (its date and conditions too), then `make docs`.

timings:
  columns: [command, wall time, measured, conditions]
  rows:
    - [make setup (first time), 1 min 34 s, 2026-12-16, "clean clone, quiet machine; building tf2_msgs took 13.7 s of it"]
    - [make setup (first time), 2 min 13 s, 2026-12-18, "fresh clone, loaded machine"]
    - [make run, 2 min 14 s, 2026-12-24, "working checkout, quiet machine: 32.8 s simulated at x0.29 while stepping"]
    - [experiment (one in-process run to separation), about 35 s, 2026-12-14, alone on a free core]
    - [experiment --set vision.source=camera, about 100 s, 2026-12-16, alone on a free core]
    - [experiment (one in-process run to separation), 12 s to 13 s, 2026-12-24, "the variations study's geometric runs, two at once on 2 cores (a faster machine than the 2026-12-14 row's)"]
    - [experiment --set vision.source=camera, 78 s to 80 s, 2026-12-24, "two at once on 2 cores"]
    - [make test, 20 min 22 s, 2026-12-24, "clean clone (.ci/run), 1347 tests, quiet machine; 21 min 30 s with the set-up, pip's cache warm; the slowest test (the camera's claims, two camera runs) 1 min 55 s (`make test` lists the 25 slowest)"]
    - [make test, 16 min 31 s, 2026-12-24, "working checkout, quiet machine, 1328 tests"]
    - [make test, 16 min 43 s, 2026-12-24, "clean clone (.ci/run), 1331 tests, quiet machine; 17 min 45 s with the set-up"]
    - [make test-fast, 1 min 37 s to 2 min 4 s, 2026-12-23, "1048 tests (the unit tier), in the working checkout, two runs"]
    - [make docs-data, 4 min 51 s, 2026-12-24, "the 14 in-process runs of docs/data/runs, one at a time, beside light work on the other core"]
    - [make docs-studies, 33 min 11 s, 2026-12-24, "the six committed studies (124 runs, 37 of them with the camera) on 2 workers"]
    - [score --runner process (the reference scorecard), 2 min 39 s, 2026-12-24, "12 cells on 2 workers"]
