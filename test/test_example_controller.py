"""The example controller of examples/pd_cutting_controller: written against the role contract
alone (it imports nothing from arms_cell), and, for real, a short cell whose cutting controller
it is: the run ends as a healthy short run does and the knife follows the supervisor's motion."""

from __future__ import annotations

import ast
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from arms_cell.bag import read_bag, topic_counts
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import step_of_stamp
from arms_cell.supervisor.passages import Phase
from arms_cell.supervisor.segment_codec import TickDecoder, values_of_message

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
EXAMPLE = EXAMPLES / "pd_cutting_controller"
NODE = EXAMPLE / "pd_cutting_controller" / "node.py"
#: What an example may import besides the standard library.
ALLOWED = {"rclpy", "rcl_interfaces", "std_msgs", "sensor_msgs", "tf2_msgs", "arms_cell_interfaces", "numpy",
           "pinocchio", "setuptools"}
#: The ROS domain of this module's cell run (no other test file uses it).
DOMAIN = 58
#: Sim time of the run: the approach (from 0.3 s), the descent and 0.9 s of the first cut.
SIM_TIME = 2.0
DT = 0.001  # s, sim.control_period's default


def imported_modules(path: Path) -> set[str]:
    """The top-level names of every module a file imports, statically or through
    importlib.import_module / __import__ with a literal name."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:  # a relative import stays in the example
            names.add(node.module or "")
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in (
                "import_module", "__import__"):
            names.update(arg.value for arg in node.args[:1] if isinstance(arg, ast.Constant))
    return {name.split(".")[0] for name in names}


def test_the_examples_import_nothing_from_arms_cell() -> None:
    files = sorted(EXAMPLES.rglob("*.py"))
    assert NODE in files
    for path in files:
        modules = imported_modules(path)
        assert "arms_cell" not in modules, f"{path} imports arms_cell"
        foreign = modules - ALLOWED - set(sys.stdlib_module_names) - {"pd_cutting_controller", "__future__"}
        assert not foreign, f"{path} imports {sorted(foreign)}"


def test_the_example_package_declares_its_console_script() -> None:
    setup = (EXAMPLE / "setup.py").read_text()
    assert 'PACKAGE = "pd_cutting_controller"' in setup
    assert '"console_scripts": [f"{PACKAGE} = {PACKAGE}.node:main"]' in setup
    assert (EXAMPLE / "resource" / "pd_cutting_controller").is_file()
    assert "<name>pd_cutting_controller</name>" in (EXAMPLE / "package.xml").read_text()


def followed(bag: Path) -> dict[str, np.ndarray]:
    """Per phase of the decision in use, the knife's distance (m) at each state k of the run to
    the set point the supervisor's decision of step k - 2 plans at t_k (/sim/ground_truth); over
    the whole run the rotation's angle (rad) to the planned one (/cutting_arm/tool_pose), and
    ("travel") where the knife was planned to go and went from its start to the last state (m, world)."""
    segments, knife, rotations = {}, {}, {}
    for message in read_bag(bag, [topics.SEGMENT.name, topics.GROUND_TRUTH.name, "/cutting_arm/tool_pose"]):
        msg, k = message.message, step_of_stamp(message.message.header.stamp, DT)
        if message.topic == topics.SEGMENT.name:
            segments[k] = values_of_message(msg, DT)
        elif message.topic == topics.GROUND_TRUTH.name:
            knife[k] = np.array([msg.knife_position.x, msg.knife_position.y, msg.knife_position.z])
        else:
            o = msg.pose.orientation
            rotations[k] = pin.Quaternion(o.w, o.x, o.y, o.z).toRotationMatrix()
    decode, errors, angles, planned = TickDecoder(), {}, [], {}
    for k in sorted(set(knife) & {j + 2 for j in segments}):
        tick = decode(segments[k - 2])
        target = tick.segment.sample(k * DT)
        planned[k] = target.position
        errors.setdefault(tick.phase.name, []).append(np.linalg.norm(target.position - knife[k]))
        if k in rotations:
            angles.append(np.linalg.norm(pin.log3(target.rotation @ rotations[k].T)))
    first, last = min(knife), max(planned)
    return {**{phase: np.array(e) for phase, e in errors.items()}, "angle": np.array(angles),
            "travel": np.array([planned[last] - knife[first], knife[last] - knife[first]])}


@pytest.mark.integration
def test_the_example_cuts_in_a_short_cell_answering_every_state(tmp_path: Path) -> None:
    """Measured: the knife 1.7 mm at most from its set point (the 0.4 s approach), 0.1 mm RMS
    while cutting, 1.7 deg in rotation, 1.9 mm at most from the true valley; bounds with margin."""
    out = tmp_path / "run"
    command = shlex.join([sys.executable, str(NODE)])
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run(["cell", "--experiment", "2", "--out", str(out), "--domain", str(DOMAIN),
                             "--set", f"run.max_sim_time={SIM_TIME}", "--node", f"cutting_controller={command}"],
                            capture_output=True, text=True, timeout=300, env=env)
    report = result.stdout[-3000:] + result.stderr[-3000:]
    assert result.returncode == ExitCode.NOT_SEPARATED, report  # stopped at max_sim_time
    assert "ended with exit code" not in result.stderr and "silent" not in result.stderr, report
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "stopped at max_sim_time" and summary["failure"] == ""
    assert summary["nodes"] == {"cutting_controller": command}
    assert "rejected command" not in (out / "logs" / "sim.log").read_text()
    assert "model of 7 joints" in (out / "logs" / "cutting_controller.log").read_text()

    steps = summary["steps"]
    assert steps == round(SIM_TIME / DT)
    counts = topic_counts(out / "bag")
    assert counts[topics.GROUND_TRUTH.name] == counts[topics.CUTTING_JOINTS.name] == steps + 1
    # Every integrated period's answer (states 0 .. steps - 1) is in the bag, once, stamped like its state.
    answered = [step_of_stamp(m.message.header.stamp, DT) for m in read_bag(out / "bag", "/cutting_arm/effort_command")]
    assert sorted(answered) == list(range(len(answered))) and len(answered) >= steps

    (passage,) = summary["passages"]
    assert summary["links_cut"] > 0 and summary["muscle_damage"] == 0
    assert summary["torque_clamps"]["cutting_arm"] == 0 and summary["joint_limit_crossings"]["cutting_arm"] == 0
    assert 0.0 < passage["tracking_error_rms_m"] < passage["tracking_error_max_m"] < 0.004

    errors = followed(out / "bag")
    planned, actual = errors["travel"]  # the knife went where the supervisor sent it (6.7 cm)
    assert np.linalg.norm(planned) > 0.05 and np.linalg.norm(actual - planned) < 0.002
    assert max(errors[phase].max() for phase in ("APPROACH", "DESCEND", "CUT")) < 0.004
    assert np.sqrt(np.mean(errors[Phase.CUT.name] ** 2)) < 0.0005
    assert np.degrees(errors["angle"].max()) < 4.0
