"""ament_python build of pd_cutting_controller (colcon build, or pip install)."""

from setuptools import setup

PACKAGE = "pd_cutting_controller"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=[PACKAGE],
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml", "README.md"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="arms_cell developers",
    maintainer_email="arms_cell@example.org",
    description="A Cartesian PD cutting controller for the arms_cell graph (role cutting_controller)",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{PACKAGE} = {PACKAGE}.node:main"]},
)
