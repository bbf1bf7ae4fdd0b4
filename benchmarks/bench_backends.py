"""The two tissue backends side by side on the same short scenario.

Both get the configured tissue (config/cell.yaml) at the same mesh: the default lattice and
PyBullet's Neo-Hookean soft bodies (``tissue.backend: pybullet``). The scenario
(arms_cell.sim.tissue_scenario) pulls muscle B at 100 N, cuts the top layer of links along
the guide line and holds; printed per backend: the step cost and real-time factor of the
tissue alone, the guide line's drift before each cut, the valley opening, the grip's travel
and the links cut. The lattice at the next finer mesh is printed too, as a measure of the
discretisation error against which the backends' difference can be read.

    python benchmarks/bench_backends.py [--mesh 13 5 4]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict

from arms_cell.config import load_cell_params
from arms_cell.config.tissue import TissueParams
from arms_cell.sim.bullet_tissue import BulletTissue
from arms_cell.sim.lattice_tissue import LatticeTissue
from arms_cell.sim.tissue_scenario import run_cutting_scenario

#: the next finer mesh (the lattice takes the substeps its stability needs)
FINER = {(13, 5, 4): (16, 6, 5), (16, 6, 5): (19, 7, 6)}


def tissue_params(mesh: tuple[int, int, int]) -> TissueParams:
    """The cell's tissue on this mesh (nodes per muscle along x, y, z), its bottom only kept from
    going below the table, as PyBullet's soft bodies can do (tissue.table_contact)."""
    counts = [f"tissue.mesh.nodes_{axis}={n}" for axis, n in zip("xyz", mesh)]
    return load_cell_params(assignments=[*counts, "tissue.table_contact=one_sided"]).tissue


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", type=int, nargs=3, default=[13, 5, 4], metavar=("NX", "NY", "NZ"),
                        help="nodes per muscle (the lattice needs 13 5 4 or finer)")
    mesh = tuple(parser.parse_args().mesh)
    LatticeTissue(tissue_params(mesh)).step(1e-3)  # load the compiled numba kernel before timing
    rows = {}
    finer = FINER.get(mesh, mesh)
    for name, build in (("lattice", lambda: LatticeTissue(tissue_params(mesh))),
                        ("pybullet", lambda: BulletTissue(tissue_params(mesh))),
                        (f"lattice {finer}", lambda: LatticeTissue(tissue_params(finer)))):
        began = time.perf_counter()
        tissue = build()
        setup = time.perf_counter() - began
        figures = run_cutting_scenario(tissue)
        rows[name] = {"nodes": tissue.n_nodes, "setup_s": setup, **asdict(figures),
                      "real_time_factor": figures.real_time_factor}
    print(f"mesh {mesh} per muscle; scenario: pull 100 N 0.4 s, cut the top links at 0.5 m/s, hold 0.2 s")
    names = list(rows)
    print(f"{'':24s}" + "".join(f"{n:>20s}" for n in names))
    units = {"step_cost_s": 1e3, "guide_line_drift_m": 1e3, "valley_opening_m": 1e3, "grip_displacement_m": 1e3}
    labels = {"step_cost_s": "step cost (ms)", "guide_line_drift_m": "guide-line drift (mm)",
              "valley_opening_m": "valley opening (mm)", "grip_displacement_m": "grip travel (mm)"}
    for key in rows["lattice"]:
        scale = units.get(key, 1.0)
        cells = "".join(f"{rows[n][key] * scale:20.4g}" for n in names)
        print(f"{labels.get(key, key):24s}{cells}")
    print(f"pybullet / lattice step cost: {rows['pybullet']['step_cost_s'] / rows['lattice']['step_cost_s']:.0f}x")


if __name__ == "__main__":
    main()
