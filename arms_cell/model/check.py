"""``model_check``: load both arms of the cell and print their tool poses at the initial posture."""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pinocchio as pin

from arms_cell.config.cell import ARM_NAMES
from arms_cell.config.cli import add_parameter_arguments, parameters_of
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.model.arms import load_arm

NODE_NAME = "model_check"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog=NODE_NAME, description=__doc__)
    add_parameter_arguments(parser)
    args, _ros_args = parser.parse_known_args(argv)
    try:
        params = parameters_of(args, node_name=NODE_NAME)
        for arm in ARM_NAMES:
            model = load_arm(params.arm(arm))
            q = np.asarray(params.arm(arm).initial_posture)
            rotation, position = model.tool_pose(q)
            rpy = np.degrees(pin.rpy.matrixToRpy(rotation))
            print(f"{arm}: {model.urdf_path.name} tool '{model.tool_frame}'")
            print(f"  q (deg)        = {np.array2string(np.degrees(q), precision=2)}")
            print(f"  tool p (m)     = {np.array2string(position, precision=4)}")
            print(f"  tool rpy (deg) = {np.array2string(rpy, precision=2)}")
            print(f"  mass matrix eigenvalues (kg m^2) = "
                  f"{np.array2string(np.linalg.eigvalsh(model.mass_matrix(q)), precision=4)}")
    except ArmsCellError as exc:
        print(f"{NODE_NAME}: error: {exc}", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION
    return ExitCode.OK


if __name__ == "__main__":
    sys.exit(main())
