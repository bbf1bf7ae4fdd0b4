"""The cell's configuration: parameter specs, typed groups, parameter files and layering.

Pure Python (numpy for the geometry's formula): every layer of the package may import it.
"""

from arms_cell.config.cell import ARM_NAMES, CELL_SPECS, CellParams, cell_params, load_cell_params

__all__ = ["ARM_NAMES", "CELL_SPECS", "CellParams", "cell_params", "load_cell_params"]
