"""ament_python build of arms_cell (colcon build, or ``python setup.py install`` as colcon runs it)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arms_cell"

# One console script per executable: ``ros2 run arms_cell <name>``.
EXECUTABLES = {
    "model_check": "arms_cell.model.check:main",
    "experiment": "arms_cell.experiment:main",
    "sim": "arms_cell.nodes.sim:main",
    "vision": "arms_cell.nodes.vision:main",
    "cutting_controller": "arms_cell.nodes.controllers:cutting_main",
    "pulling_controller": "arms_cell.nodes.controllers:pulling_main",
    "camera_controller": "arms_cell.nodes.controllers:camera_main",
    "supervisor": "arms_cell.nodes.supervisor:main",
    "recorder": "arms_cell.nodes.recorder:main",
    "viewer": "arms_cell.nodes.viewer:main",
    "cell": "arms_cell.launch:main",
    "conform": "arms_cell.conform:main",
    "report": "arms_cell.report.cli:main",
    "sweep": "arms_cell.study.cli:main",
    "score": "arms_cell.study.scorecard:main",
    "bag": "arms_cell.bag.repair:main",
}

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", sorted(glob("config/*.yaml"))),
        (f"share/{PACKAGE}/urdf", sorted(glob("urdf/*.urdf"))),
        (f"share/{PACKAGE}/rviz", sorted(glob("rviz/*.rviz"))),
        (f"share/{PACKAGE}/foxglove", sorted(glob("foxglove/*.json"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="arms_cell developers",
    maintainer_email="arms_cell@example.org",
    description="Simulated dual-arm robotic meat-cutting cell (ROS 2 Jazzy, PyBullet, pinocchio)",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{name} = {target}" for name, target in EXECUTABLES.items()]},
)
