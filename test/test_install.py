"""After `make setup`: every executable is where `ros2 run arms_cell <exe>` looks for it."""

from __future__ import annotations

import ast
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def declared_executables() -> dict[str, str]:
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "EXECUTABLES":
            return ast.literal_eval(node.value)
    raise AssertionError("setup.py defines no EXECUTABLES")


@pytest.fixture(scope="module")
def prefix() -> Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        return Path(get_package_prefix("arms_cell"))
    except PackageNotFoundError:
        pytest.fail(f"arms_cell is not in the ament index (AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH')})")


def test_ament_index_lists_arms_cell(prefix: Path) -> None:
    from ament_index_python.packages import get_packages_with_prefixes

    assert "arms_cell" in get_packages_with_prefixes()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "arms_cell").is_file()
    for data in ("package.xml", "config/cell.yaml", "config/lwr4.yaml", "urdf/lwr4_knife.urdf", "rviz/cell.rviz",
                 "foxglove/cell.json"):
        assert (prefix / "share" / "arms_cell" / data).is_file(), data


def test_every_executable_is_in_lib_arms_cell(prefix: Path) -> None:
    executables = declared_executables()
    assert "model_check" in executables
    for name in executables:
        path = prefix / "lib" / "arms_cell" / name
        assert path.is_file() and os.access(path, os.X_OK), f"{path} missing or not executable"


@pytest.mark.integration
def test_installed_model_check_runs_outside_the_checkout(prefix: Path, tmp_path: Path) -> None:
    exe = prefix / "lib" / "arms_cell" / "model_check"
    result = subprocess.run([str(exe)], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "cutting_arm" in result.stdout and "pulling_arm" in result.stdout
    assert "tool p (m)     = [0.22 0.19 0.38]" in result.stdout


@pytest.mark.integration
def test_model_check_reports_a_bad_parameter(prefix: Path, tmp_path: Path) -> None:
    params = tmp_path / "bad.yaml"
    params.write_text("/**:\n  ros__parameters:\n    cutting_arm:\n      base_position: [0.0, 9.0, 0.0]\n")
    exe = prefix / "lib" / "arms_cell" / "model_check"
    result = subprocess.run([str(exe), "--params-file", str(params)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert "cutting_arm.base_position" in result.stderr and "[-2, 2]" in result.stderr
