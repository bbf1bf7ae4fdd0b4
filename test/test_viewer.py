"""The live view (``cell --view``, the ``viewer`` node): what it forwards and how fast, its role off
the lockstep's path, its server seen by a real client of the Foxglove WebSocket protocol (the
messages decoded from the advertised schemas by mcap-ros2-support, not by the package), and bad
input: a taken port, a client that never reads, one that disconnects, a viewer that dies."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from rclpy.serialization import serialize_message
from std_msgs.msg import String

from arms_cell import launch
from arms_cell.bag.schema import message_definition
from arms_cell.cell.runner import InProcessCell
from arms_cell.config import load_cell_params
from arms_cell.config.cell import CELL_NODES, OPTIONAL_NODES
from arms_cell.config.viewer import VIEWER_SPECS
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from arms_cell.interfaces.delivery import LATCHED_TOPICS
from arms_cell.interfaces.roles import OPTIONAL_ROLES, ROLES, VIEWER
from arms_cell.interfaces.view import VIEWED, VIEWED_LATCHED, RateLimiter
from arms_cell.view.ports import ViewPortError, check_port, view_urls
from arms_cell.view.server import ViewServer
from cell_config import cell_result, overlay
from foxglove_client import Decoder, ViewClient, free_port
from waiting import wait_until

ROOT = Path(__file__).resolve().parents[1]
#: The ROS domains of this module's cell runs (no other test file uses them).
DOMAIN, VIEWER_ALONE_DOMAIN, DYING_VIEWER_DOMAIN = 92, 98, 99
MS = 1_000_000  # ns


@pytest.fixture
def taken_port() -> Iterator[int]:
    """A port another program listens on."""
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        yield holder.getsockname()[1]


# --- what is forwarded, and how fast -----------------------------------------------------------

def test_the_rate_limiter_passes_the_first_message_of_each_slot_of_sim_time() -> None:
    limiter = RateLimiter(100.0)  # 10 ms slots
    passed = [t for t in range(0, 50 * MS, MS) if limiter.admit(t)]
    assert passed == [0, 10 * MS, 20 * MS, 30 * MS, 40 * MS]


def test_the_rate_limiter_passes_a_topic_at_its_limit_whole_and_starts_again_after_a_reset() -> None:
    limiter = RateLimiter(100.0)
    at_limit = [10 * MS * k + jitter for k, jitter in enumerate([0, 3 * MS, 0, 9 * MS, 1])]
    assert all(limiter.admit(t) for t in at_limit)
    assert not limiter.admit(at_limit[-1]) and not limiter.admit(at_limit[-1] + 5 * MS)
    assert limiter.admit(0)  # the cell was reset: time starts again
    with pytest.raises(ValueError, match="max_rate 0"):
        RateLimiter(0)


def test_the_viewed_topics_are_the_layouts_and_what_a_viewer_needs() -> None:
    layout = json.loads((ROOT / "foxglove" / "cell.json").read_text())
    named = {t for t in json.dumps(layout).split('"') if t in topics.TOPIC_TYPES}
    named |= {path.split(".")[0] for panel in layout["configById"].values() for path in
              (p["value"] for p in panel.get("paths", []))}
    viewed = {t.name for t in VIEWED}
    assert named and named <= viewed, f"the layout shows {sorted(named - viewed)}, which the view does not forward"
    needed = {topics.TF, topics.TF_STATIC, *topics.ARM_DESCRIPTIONS.values(), *topics.ARM_JOINTS.values(),
              topics.WRENCH, topics.MEAT_MARKERS, topics.GUIDE_LINE, topics.TRACKING_ERROR, topics.SIM_STATUS}
    assert {t.name for t in needed} <= viewed and set(VIEWED) <= set(topics.ALL_TOPICS)
    assert VIEWED_LATCHED == viewed & LATCHED_TOPICS == {topics.TF_STATIC.name,
                                                         *(t.name for t in topics.ARM_DESCRIPTIONS.values())}


def test_the_viewer_is_an_optional_role_no_node_waits_for() -> None:
    assert VIEWER in OPTIONAL_ROLES and VIEWER not in ROLES
    assert [r.name for r in OPTIONAL_ROLES] == list(OPTIONAL_NODES) and not set(OPTIONAL_NODES) & set(CELL_NODES)
    assert not VIEWER.answers and not VIEWER.publishes and not VIEWER.sim_waits
    params_file = launch.node_parameters(load_cell_params(), Path("/run"))
    assert "viewer" not in load_cell_params([params_file]).lockstep.wait_for_nodes
    published = {t for r in ROLES for source in ("geometric", "camera") for t in r.published(source)}
    assert set(VIEWER.subscribed("geometric")) <= published


def test_the_viewer_node_subscribes_its_roles_topics_without_holding_the_cell_back(tmp_path: Path) -> None:
    """Built in this process with the launcher's parameter file and no discovery."""
    import rclpy

    from arms_cell.nodes.viewer import ViewerNode

    params_file = launch.node_parameters(load_cell_params(), tmp_path)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
        rclpy.init(args=["--ros-args", "--params-file", str(params_file), "-p", "viewer.port:=0"])
        try:
            node = ViewerNode()
            try:
                subscribed = {(s.topic_name, s.qos_profile.reliability, s.qos_profile.durability)
                              for s in node.subscriptions if s.topic_name != topics.CLOCK.name}
                assert {name for name, _, _ in subscribed} == {t.name for t in VIEWED}
                for name, reliability, durability in subscribed:
                    per_period = name in (topics.CUTTING_JOINTS.name, topics.PULLING_JOINTS.name,
                                          topics.CAMERA_JOINTS.name, topics.WRENCH.name)
                    assert reliability == (ReliabilityPolicy.BEST_EFFORT if per_period else ReliabilityPolicy.RELIABLE)
                    latched = name in VIEWED_LATCHED
                    assert durability == (DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
                assert {s.topic_name for s in node.subscriptions} == {t.name for t in VIEWER.subscribed("geometric")}
                assert not [p for p in node.publishers if p.topic_name.startswith(("/sim", "/cutting", "/pulling"))]
                assert node.server.port > 0 and node.get_parameter("use_sim_time").value
            finally:
                node.close()
                node.destroy_node()
        finally:
            rclpy.try_shutdown()


def test_the_viewers_parameters_are_in_the_guide() -> None:
    page = (ROOT / "docs" / "viewing.md").read_text()
    for spec in VIEWER_SPECS:
        assert f"`{spec.name}`" in page and str(spec.default) in page, spec.name


# --- the server, to a real client --------------------------------------------------------------

def wrench(stamp_ns: int, force_y: float) -> bytes:
    message = WrenchStamped()
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    message.wrench.force.y = force_y
    return serialize_message(message)


def test_the_server_sends_the_cells_bytes_with_their_definitions_thinned_and_latched_again() -> None:
    server = ViewServer({topics.WRENCH.name: topics.WRENCH.msg_type,
                         topics.CUTTING_DESCRIPTION.name: topics.CUTTING_DESCRIPTION.msg_type},
                        stamped=[topics.WRENCH.name], latched=[topics.CUTTING_DESCRIPTION.name], port=0, max_rate=100.0)
    try:
        server.offer(topics.CUTTING_DESCRIPTION.name, serialize_message(String(data="<robot/>")), 0)
        server.offer(topics.WRENCH.name, wrench(0, 0.0), 0)
        client = ViewClient(f"ws://127.0.0.1:{server.port}")
        assert client.subprotocol in ("foxglove.sdk.v1", "foxglove.websocket.v1")
        client.await_channels([topics.WRENCH.name, topics.CUTTING_DESCRIPTION.name], 10)
        channel = client.channels[topics.WRENCH.name]
        assert (channel["schemaName"], channel["schemaEncoding"], channel["encoding"]) == (
            topics.WRENCH.msg_type, "ros2msg", "cdr")
        assert channel["schema"] == message_definition(topics.WRENCH.msg_type)
        assert "time" in client.server_info["capabilities"]
        client.subscribe([topics.WRENCH.name, topics.CUTTING_DESCRIPTION.name])
        wait_until(lambda: server.replay_latched() or server.forwarded[topics.CUTTING_DESCRIPTION.name] > 1, 10,
                   "the description sent again to the new subscriber")
        for k in range(1, 40):  # 1 kHz for 39 ms: 10, 20, 30 ms pass at 100 Hz
            server.offer(topics.WRENCH.name, wrench(k * MS, float(k)), k * MS)
            server.set_time(k * MS)
        decode = Decoder(client.channels)
        got = {}
        while (message := client.receive(2.0)) is not None and len(got.get(topics.WRENCH.name, [])) < 3:
            got.setdefault(message.topic, []).append((message.log_time_ns, decode(message)))
        assert got[topics.CUTTING_DESCRIPTION.name][0][1].data == "<robot/>"
        assert [(t, m.wrench.force.y) for t, m in got[topics.WRENCH.name]] == [(10 * MS, 10.0), (20 * MS, 20.0),
                                                                                (30 * MS, 30.0)]
        assert server.thinned == 36 and client.times and client.times == sorted(client.times)
        client.close()
    finally:
        server.stop()


def test_a_taken_port_is_refused_naming_it(taken_port: int) -> None:
    with pytest.raises(ViewPortError, match=f"port {taken_port} of 127.0.0.1 .*in use"):
        check_port("127.0.0.1", taken_port)
    with pytest.raises(ViewPortError, match=f"cannot listen on port {taken_port} .*choose another port"):
        ViewServer({}, port=taken_port)


def test_the_launcher_refuses_a_taken_view_port_before_any_node_starts(tmp_path: Path, taken_port: int,
                                                                        capsys: pytest.CaptureFixture[str]) -> None:
    args = launch.parse_arguments(["--out", str(tmp_path / "run"), "--view", "--view-port", str(taken_port)])
    assert launch.Launcher(args).run() == ExitCode.BAD_CONFIGURATION
    assert f"cell: error: the live view cannot listen on port {taken_port}" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("port", ["0", "65536", "http"])
def test_a_bad_view_port_is_refused_naming_it(port: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as refused:
        launch.parse_arguments(["--out", "x", "--view-port", port])
    assert refused.value.code == 2 and f"--view-port: {port!r} is not a TCP port" in capsys.readouterr().err


def test_the_urls_open_the_view_in_the_foxglove_app() -> None:
    assert view_urls(8765) == ("ws://localhost:8765",
                               "https://app.foxglove.dev/~/view?ds=foxglove-websocket&ds.url=ws://localhost:8765")


# --- a running cell ------------------------------------------------------------------------------

def start_cell(out: Path, config: Path, domain: int, port: int) -> subprocess.Popen:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.Popen(["cell", "--experiment", "2", "--out", str(out), "--params-file", str(config),
                             "--domain", str(domain), "--view", "--view-port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


@pytest.mark.integration
def test_a_real_client_watches_the_cell_and_bad_clients_leave_it_running_unchanged(tmp_path: Path) -> None:
    """A client that never reads and one that drops its connection mid-run, beside one that
    decodes /tf, /tf_static, the meat and the cutting arm's joint states from the advertised
    schemas and sees sim time advance; the run ends as it would alone, with the in-process
    runner's figures to the last digit."""
    config = overlay(tmp_path, {"run.max_sim_time": 2.0})
    port, out = free_port(), tmp_path / "run"
    cell = start_cell(out, config, DOMAIN, port)
    try:
        url = f"ws://127.0.0.1:{port}"
        watched = [topics.TF.name, topics.TF_STATIC.name, topics.MEAT_MARKERS.name, topics.CUTTING_JOINTS.name]
        stalled = ViewClient(url, timeout=120, max_queue=1, receive_buffer=4096)
        stalled.await_channels(watched, 120)
        stalled.subscribe(sorted(stalled.channels))  # and never reads again
        leaving = ViewClient(url, timeout=30)
        leaving.await_channels(watched, 60)
        leaving.subscribe(sorted(leaving.channels))
        assert all(leaving.receive(10.0) is not None for _ in range(50))
        leaving.abort()  # mid-run, without a closing handshake
        client = ViewClient(url, timeout=30)
        client.await_channels(watched, 60)
        client.subscribe(watched)
        decode = Decoder(client.channels)
        got: dict[str, list] = {}
        while (message := client.receive(30.0)) is not None:
            got.setdefault(message.topic, []).append(decode(message))
        assert client.closed, "the view ends with the run"
    finally:
        stdout, stderr = cell.communicate(timeout=300)
    assert cell.returncode == ExitCode.NOT_SEPARATED, stdout[-3000:] + stderr[-3000:]
    assert f"live view on ws://localhost:{port}" in stdout and "viewer ended" not in stderr
    stamps = [s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 for s in got[topics.CUTTING_JOINTS.name]]
    assert len(stamps) > 20 and stamps == sorted(stamps) and stamps[-1] - stamps[0] > 0.5
    assert list(got[topics.CUTTING_JOINTS.name][0].name) == [f"joint_{i}" for i in range(1, 8)]
    assert client.times[-1] > client.times[0] and client.times == sorted(client.times)
    frames = {t.child_frame_id for m in got[topics.TF.name] for t in m.transforms}
    assert {"cutting_arm/link_7", "cutting_arm/knife_tip", "pulling_arm/gripper_tip"} <= frames
    assert {t.child_frame_id for t in got[topics.TF_STATIC.name][0].transforms} >= {"table", "cutting_arm/link_0"}
    meat = got[topics.MEAT_MARKERS.name][-1].markers
    assert [(m.ns, m.id) for m in meat] == [("meat", 0), ("meat", 1)] and all(len(m.points) > 100 for m in meat)
    viewer_log = (out / "logs" / "viewer.log").read_text()
    assert "forwarded: /tf" in viewer_log and "Traceback" not in viewer_log
    graph = json.loads((out / "summary.json").read_text())
    assert graph["outcome"] == "stopped at max_sim_time"
    alone = json.loads(json.dumps(InProcessCell(load_cell_params([config], experiment=2)).run()))
    assert cell_result(graph) == cell_result(alone)


@pytest.mark.integration
def test_the_viewer_alone_refuses_a_taken_port_with_exit_2(taken_port: int) -> None:
    env = dict(os.environ, ROS_DOMAIN_ID=str(VIEWER_ALONE_DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    result = subprocess.run(["viewer", "--ros-args", "-p", f"viewer.port:={taken_port}"], capture_output=True,
                            text=True, timeout=60, env=env)
    assert result.returncode == ExitCode.BAD_CONFIGURATION, result.stdout + result.stderr
    assert f"viewer: error: the live view cannot listen on port {taken_port}" in result.stderr


@pytest.mark.integration
def test_a_viewer_that_dies_mid_run_is_named_and_the_cell_runs_to_its_end(tmp_path: Path) -> None:
    config = overlay(tmp_path, {"run.max_sim_time": 1.0})
    port, out = free_port(), tmp_path / "run"
    cell = start_cell(out, config, DYING_VIEWER_DOMAIN, port)
    try:
        client = ViewClient(f"ws://127.0.0.1:{port}", timeout=120)
        client.await_channels([topics.CUTTING_JOINTS.name], 120)
        client.subscribe([topics.CUTTING_JOINTS.name])
        assert client.receive(60.0) is not None  # the cell is stepping
        pid = int(subprocess.run(["pgrep", "-f", "-n", f"viewer.port:={port}"], capture_output=True,
                                 text=True).stdout.split()[0])
        os.kill(pid, signal.SIGKILL)
    finally:
        stdout, stderr = cell.communicate(timeout=300)
    assert cell.returncode == ExitCode.NOT_SEPARATED, stdout[-3000:] + stderr[-3000:]
    assert f"cell: the viewer ended with exit code {-signal.SIGKILL}" in stderr and "the cell runs on" in stderr
    assert json.loads((out / "summary.json").read_text())["outcome"] == "stopped at max_sim_time"
