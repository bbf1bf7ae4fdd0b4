"""After `make setup`: every executable is where `ros2 run arms_cell <exe>` looks for it, and
tf2_msgs (the environment's, or the one `make setup` builds from resource/tf2_msgs) works."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

from arms_cell.launch import node_environment

ROOT = Path(__file__).resolve().parents[1]
#: The ROS domain of the tf2_msgs tests (the other tests' domains: 7, 61-64, 69, 71-74, 81, 91-95).
TF_DOMAIN = 67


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


# --- tf2_msgs --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def tf_message() -> type:
    """tf2_msgs/msg/TFMessage, or a failure saying where it should have come from."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError as error:
        pytest.fail(f"tf2_msgs is not importable ({error}): `make setup` builds it, `. ./env.sh` finds it")
    return TFMessage


def test_tf2_msgs_imports_with_its_definition(tf_message: type) -> None:
    from ament_index_python.packages import get_package_share_directory

    assert tf_message.get_fields_and_field_types() == {"transforms": "sequence<geometry_msgs/TransformStamped>"}
    definition = Path(get_package_share_directory("tf2_msgs")) / "msg" / "TFMessage.msg"
    assert "geometry_msgs/TransformStamped[] transforms" in definition.read_text()


def test_tf2_msgs_type_hash_is_jazzys(tf_message: type) -> None:
    """The hash the middleware announces for TFMessage (from its C type support) is the real
    Jazzy tf2_msgs', as rosbags computes it from its own copy of Jazzy's definitions."""
    import rclpy
    from rosbags.typesys import Stores, get_typestore

    from arms_cell.bag import type_description_hash

    jazzy = get_typestore(Stores.ROS2_JAZZY).hash_rihs01("tf2_msgs/msg/TFMessage")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=TF_DOMAIN)
    try:
        node = rclpy.create_node("test_tf2_msgs_hash", context=context)
        node.create_publisher(tf_message, "/test_install/tf", 1)
        announced = [str(info.topic_type_hash) for info in node.get_publishers_info_by_topic("/test_install/tf")
                     if info.node_name == "test_tf2_msgs_hash"]
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert announced == [jazzy]
    assert type_description_hash("tf2_msgs/msg/TFMessage") == jazzy  # the TFMessage.json rosidl installed



def _fix_cmake_exports() -> Any:
    """resource/rosidl_build/fix_cmake_exports.py as a module (it is a script, not in a package)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("fix_cmake_exports", ROOT / "resource/rosidl_build/fix_cmake_exports.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fix_cmake_exports_is_idempotent_and_names_what_it_changed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fix = _fix_cmake_exports()
    builder = ('  INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;'
               '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"\n')
    export = tmp_path / "share/std_msgs/cmake/export_std_msgs__rosidl_generator_pyExport.cmake"
    export.parent.mkdir(parents=True)
    export.write_text(builder)
    python_include, numpy_include = fix.include_dirs()
    assert fix.main(["--prefix", str(tmp_path)]) == 0
    assert export.read_text() == f'  INTERFACE_INCLUDE_DIRECTORIES "{python_include};{numpy_include}"\n'
    assert "share/std_msgs/cmake/" in capsys.readouterr().out
    assert fix.main(["--prefix", str(tmp_path)]) == 0
    assert "0 of 1 exported targets" in capsys.readouterr().out
    assert fix.main(["--prefix", str(tmp_path / "empty")]) == 1
    assert "no share/*/cmake/export_*__rosidl_generator_pyExport.cmake under" in capsys.readouterr().err

#: Two transforms as [frame_id, child_frame_id, sec, nanosec, translation, rotation (x, y, z, w)].
TRANSFORMS = [["world", "cutting_arm/base", 12, 500_000_000, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]],
              ["world", "pulling_arm/base", 12, 500_000_000, [0.0, 0.4, 0.0], [0.0, 0.0, 0.7071, 0.7071]]]

#: Publishes TRANSFORMS (argv[1], JSON) once on /tf_static as tf2 does (reliable, transient
#: local, so a late subscriber gets it) and keeps it until its standard input closes.
PUBLISHER = textwrap.dedent("""
    import json, sys
    import rclpy
    from geometry_msgs.msg import TransformStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage
    rclpy.init()
    node = rclpy.create_node("tf_publisher")
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    publisher = node.create_publisher(TFMessage, "/tf_static", qos)
    message = TFMessage()
    for parent, child, sec, nanosec, (x, y, z), (qx, qy, qz, qw) in json.loads(sys.argv[1]):
        t = TransformStamped(child_frame_id=child)
        t.header.frame_id, t.header.stamp.sec, t.header.stamp.nanosec = parent, sec, nanosec
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = x, y, z
        r = t.transform.rotation
        r.x, r.y, r.z, r.w = qx, qy, qz, qw
        message.transforms.append(t)
    publisher.publish(message)
    print("published", flush=True)
    sys.stdin.read()
""")

#: Takes one TFMessage from /tf_static and prints its transforms as PUBLISHER reads them.
SUBSCRIBER = textwrap.dedent("""
    import json, time
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from tf2_msgs.msg import TFMessage
    rclpy.init()
    node = rclpy.create_node("tf_subscriber")
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    received = []
    node.create_subscription(TFMessage, "/tf_static", received.append, qos)
    deadline = time.monotonic() + 30
    while not received and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.1)
    if not received:
        raise SystemExit("no TFMessage on /tf_static within 30 s")
    print(json.dumps([[t.header.frame_id, t.child_frame_id, t.header.stamp.sec, t.header.stamp.nanosec,
                       [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z],
                       [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
                        t.transform.rotation.w]] for t in received[0].transforms]))
""")


@pytest.mark.integration
def test_tf_message_between_two_processes(tf_message: type, tmp_path: Path) -> None:
    """A TFMessage published by one process reaches another over DDS, field for field."""
    env = node_environment(TF_DOMAIN)
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISHER, json.dumps(TRANSFORMS)], cwd=tmp_path, env=env,
                                 stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:  # transient local: the subscriber gets the message whenever it matches the publisher
        subscriber = subprocess.run([sys.executable, "-c", SUBSCRIBER], cwd=tmp_path, env=env,
                                    capture_output=True, text=True, timeout=60)
    finally:
        try:
            out, err = publisher.communicate(input="", timeout=30)  # closing its stdin ends it
        except subprocess.TimeoutExpired:
            publisher.kill()
            out, err = publisher.communicate()
    assert subscriber.returncode == 0, f"subscriber: {subscriber.stderr}\npublisher: {err}"
    received: list[Any] = json.loads(subscriber.stdout)
    assert received == TRANSFORMS
    assert publisher.returncode == 0 and out == "published\n", err
