"""The package's layering: every import runs downward, and the core knows nothing of ROS.

Layers, lowest first (README, "Architecture"); a module may import its own package and the
packages of lower layers, never a package of its own layer or of a higher one.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "arms_cell"

LAYERS: list[set[str]] = [
    {"errors", "exit_codes"},
    {"resources", "interfaces", "bag"},  # package files, wire formats and bag files: no cell logic
    {"config"},  # parameter specs and typed groups
    {"model"},  # kinematics and dynamics (pinocchio)
    {"sim", "vision", "control"},  # the physics, the camera, the laws: independent of each other
    {"supervisor"},  # the passages (plans with control's trajectories)
    {"cell"},  # the composition: tasks, timing, lockstep, in-process runner, metrics
    {"report", "view"},  # figures from bags; the live view's server (Foxglove WebSocket)
    {"study"},  # studies over many cells (SPEC, runs on Ray, table, report)
    {"nodes"},  # the rclpy nodes
    {"launch", "experiment"},  # the commands that compose the nodes' code: the launcher, the in-process run
    {"conform"},  # the check of a user's node, built on the launcher
]
LAYER_OF = {name: index for index, names in enumerate(LAYERS) for name in names}
#: Below the nodes nothing may import these (the core is plain Python over numpy/scipy/pinocchio).
ROS_MODULES = ("rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "sensor_msgs", "geometry_msgs",
               "nav_msgs", "std_srvs", "visualization_msgs", "diagnostic_msgs", "rosgraph_msgs", "tf2_msgs",
               "arms_cell_interfaces")


def unit_of(path: Path) -> str:
    """The top-level package (or module) of arms_cell a file belongs to."""
    return path.relative_to(PACKAGE).parts[0].removesuffix(".py")


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import in a file, relative imports resolved."""
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = path.relative_to(PACKAGE.parent).with_suffix("").parts[:-node.level]
                found.append((node.lineno, ".".join([*base, node.module or ""]).rstrip(".")))
            else:
                found.append((node.lineno, node.module or ""))
    return found


SOURCES = sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py" or p.parent != PACKAGE)


def test_every_unit_has_a_layer() -> None:
    units = {unit_of(p) for p in SOURCES}
    assert units <= set(LAYER_OF), f"no layer for {sorted(units - set(LAYER_OF))}"


def violations(unit: str, found: list[tuple[int, str]]) -> list[str]:
    """The imports of a module of ``unit`` that do not run downward, or bring ROS into the core."""
    wrong = []
    for line, module in found:
        parts = module.split(".")
        if parts[0] == "arms_cell" and len(parts) > 1:
            target = parts[1]
            if target != unit and LAYER_OF.get(target, -1) >= LAYER_OF[unit]:
                wrong.append(f"line {line}: {module} ({target}, layer {LAYER_OF.get(target)}) from {unit} "
                             f"(layer {LAYER_OF[unit]})")
        elif LAYER_OF[unit] < LAYER_OF["nodes"] and parts[0] in ROS_MODULES:
            wrong.append(f"line {line}: {module}: ROS in the core")
    return wrong


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_run_downward(path: Path) -> None:
    wrong = violations(unit_of(path), imports(path))
    assert not wrong, "\n".join(wrong)


def test_the_check_sees_upward_peer_and_ros_imports() -> None:
    assert violations("supervisor", [(3, "arms_cell.cell.runner")])  # upward
    assert violations("sim", [(3, "arms_cell.vision.truth")])  # a peer
    assert violations("control", [(3, "rclpy.node")])  # ROS in the core
    assert not violations("nodes", [(3, "rclpy.node"), (4, "arms_cell.cell.timing")])
    assert not violations("sim", [(3, "arms_cell.sim.cutting"), (4, "arms_cell.config.tissue")])


def test_package_xml_declares_exactly_the_ros_packages_the_code_imports() -> None:
    import xml.etree.ElementTree as ElementTree

    manifest = ElementTree.parse(PACKAGE.parent / "package.xml").getroot()
    declared = {d.text for d in manifest.iter("exec_depend")} - {None}
    ros_declared = {name for name in declared if not name.startswith("python3-") and name != "pinocchio"}
    imported = {module.split(".")[0] for path in SOURCES for _, module in imports(path)}
    ros_imported = imported & (set(ROS_MODULES) | {"ament_index_python"})
    assert ros_declared == ros_imported, (f"declared, not imported: {sorted(ros_declared - ros_imported)}; "
                                          f"imported, not declared: {sorted(ros_imported - ros_declared)}")


def test_no_module_reaches_into_private_modules_of_ros() -> None:
    private = [(str(path.relative_to(PACKAGE)), line, module) for path in SOURCES for line, module in imports(path)
               if module.split(".")[0] in ROS_MODULES and any(part.startswith("_") for part in module.split("."))]
    assert not private, private
