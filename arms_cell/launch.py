"""``cell``: the launcher. Starts every node of the cell as its own process, watches them,
shows progress, stops them, and writes the run's summary from its bag.

    cell --experiment {1,2} --out DIR [--overwrite] [--params-file FILE ...]
         [--set NAME=VALUE ...] [--node ROLE=COMMAND ...] [--domain N] [--timeout S]
         [--view [--view-port PORT]]

The run's parameters are the package's defaults overlaid by each ``--params-file`` and then
by each ``--set``; they are validated and checked (preflight) before any node starts, and
written in full to DIR/params.yaml, which every node gets. Each node runs as ``ros2 run
arms_cell <node> --ros-args --params-file DIR/params.yaml -r __node:=<node>`` where a ros2
command line is installed, else as the same installed executable
(``<prefix>/lib/arms_cell/<node>``). They start at once; nothing is published before the
recorder hears every node, so nothing is missed. Output:
DIR/params.yaml, DIR/bag/ (the rosbag2 MCAP bag), DIR/logs/<node>.log, DIR/summary.json; a
DIR that holds an earlier run is refused unless ``--overwrite`` is given. Every run that ends
writes DIR/summary.json: its ``outcome`` is separated, not separated, stopped at max_sim_time,
failed (``failure`` says why: the supervisor's reason, or the node that died or fell silent) or
interrupted. Exit status (:class:`arms_cell.exit_codes.ExitCode`): 0 when the muscles were separated, 1
when the run ended otherwise, 2 for a bad configuration (before any motion), 3 when a node
died or fell silent (named on stderr), 130 after Ctrl-C / SIGTERM / SIGHUP. A run that does not
reach its end (a node died, the sim fell silent, an interruption, --timeout) first has the sim
brake and hold the arms (SIGINT mid-run), then the recorder close the bag on the sim's last
state; a stopped process (SIGSTOP) is named, and continued so that it ends. Our nodes cannot
outlive the launcher: killed, it leaves none running (:mod:`arms_cell.nodes.lifeline`: the
sim holds the arms, the recorder closes the bag, the others end).

``--node ROLE=COMMAND`` (repeatable, one per role) runs a node of yours in a role of the graph:
sim, vision, cutting_controller, pulling_controller, supervisor, or camera_controller (with
``vision.source: camera``); not the recorder, which keeps the run's books. COMMAND is split as
a shell would (``ros2 run my_pkg my_law``, ``python3 law.py``, ``/path/to/exe --flag``) and
run in place of ours, with the arguments ours get appended (``--ros-args --params-file
DIR/params.yaml -r __node:=ROLE``: the remap gives your node the role's name, which the other
nodes wait for), the same environment, log
(DIR/logs/ROLE.log), start order and fault handling (a node of yours that dies or falls silent
is named, the arms held, exit 3). An unknown or repeated role, an empty COMMAND or one whose
program is not found is refused before any node starts (exit 2). summary.json's ``nodes`` and
params.yaml's header name the roles replaced and their commands. A node of yours does not
watch the launcher's lifeline: the launcher ends it through its process group (SIGINT, then
SIGKILL after 10 s), so it outlives a launcher that is killed (SIGKILL).

``--view`` also starts the ``viewer`` node, the live view for the Foxglove app (desktop or web)
on ws://localhost:PORT (``--view-port``, default 8765; docs/viewing.md): off the lockstep's path,
no node waits for it, and a viewer that ends is named while the cell runs on. A port already in
use is refused before any node starts (exit 2).
"""

from __future__ import annotations

import argparse
import enum
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from arms_cell.cell.bag_summary import summary_from_bag
from arms_cell.cell.metrics import FAILED, INTERRUPTED
from arms_cell.cell.cli import add_output_arguments, claim_output, print_summary, write_run_parameters, write_summary
from arms_cell.cell.preflight import check_cell
from arms_cell.config.cell import CELL_NODES, OPTIONAL_NODES, REPLACEABLE_ROLES, CellParams
from arms_cell.config.cli import add_parameter_arguments, help_text, parameters_of
from arms_cell.config.viewer import VIEWER, ViewerParams
from arms_cell.errors import ArmsCellError
from arms_cell.exit_codes import ExitCode
from arms_cell.interfaces import topics
from arms_cell.nodes.lifeline import LAUNCHER_PID_ENV, STOP_SIGNALS, accept_stop_signals
from arms_cell.resources import PACKAGE_NAME
from arms_cell.view.ports import check_port, view_urls

#: With ``vision.source: camera`` the camera arm's controller runs too.
CAMERA_NODES = ["camera_controller"]
#: The nodes of a geometric-camera run (CELL_NODES' order: the order they are started in, and stopped in reverse).
NODES = [name for name in CELL_NODES if name not in CAMERA_NODES]


def cell_nodes(params: CellParams) -> list[str]:
    """The nodes of a run, in start order."""
    camera = params.vision.source == "camera"
    return [name for name in CELL_NODES if camera or name not in CAMERA_NODES]
STOP_TIMEOUT = 10.0  # s a node gets to end after SIGINT before SIGKILL
#: s the launcher looks for another cell's nodes on its ROS domain before starting its own
#: (discovery on localhost takes tens of milliseconds; the nodes check again as they start)
DISCOVERY_WAIT = 1.0
#: s the sim may be silent (no /sim/status though it holds no state) beyond lockstep.timeout
#: (what it waits for a silent node) and three of its status periods, before it is named silent
SIM_SILENCE_MARGIN = 5.0
#: s without a message from the sim after which its last word is taken as heard
LAST_WORD_WAIT = 0.2
#: The progress line: redrawn in place every TTY_PERIOD s on a terminal; elsewhere (a log, a
#: pipe) written as a whole line when the phase or passage changes, and every LOG_PERIOD s.
TTY_PERIOD, LOG_PERIOD = 0.5, 10.0


class Interrupted(Exception):
    """SIGINT or SIGTERM reached the launcher."""


class RunEnd(enum.Enum):
    """How the launcher's watch of a run ended."""

    FINISHED = "finished"  #: the sim ended the run: the supervisor is done or failed, or run.max_sim_time
    WALL_TIMEOUT = "wall timeout"  #: --timeout seconds of wall time went by first
    NODE_FAILED = "node failed"  #: a node ended on its own (or did not start)
    NODE_REFUSED = "node refused"  #: a node refused its configuration (exit 2), e.g. another cell on the domain
    INTERRUPTED = "interrupted"  #: Ctrl-C, SIGTERM or SIGHUP to the launcher


@dataclass
class NodeProcess:
    name: str
    process: subprocess.Popen
    log: Path
    log_file: IO[str]

    def close_log(self) -> None:
        """Close the launcher's handle on the log (the process has ended)."""
        self.log_file.close()

    def tail(self, lines: int = 15) -> str:
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""


@dataclass
class Progress:
    phase: str = "starting"
    passage: str = "0"
    links_intact: str = "?"
    sim_time: str = "0"
    rtf: str = "?"
    failure: str = ""
    sim_ended: bool = False  # the sim holds the last state of the run (it ends it itself)
    held_step: int | None = None  # the step of the state the sim said it holds (run ended, paused, arms held)
    holding: bool = False  # the sim's last word: it holds its state (it is not advancing time)
    sim_heard_at: float | None = None  # monotonic time of the sim's last /sim/status
    started_at: float | None = None  # monotonic time the nodes were started
    last_print: float = field(default=0.0)
    shown: tuple[str, str] = ("", "")  # the phase and passage of the last line written
    open_line: bool = False  # a line redrawn in place is on the terminal, not yet ended
    width: int = 0  # the length of the line drawn last (a shorter one is padded over it)


def our_program(name: str) -> list[str]:
    """Our node ``name``: ``ros2 run arms_cell <name>`` where a ros2 command line is installed,
    else its installed executable."""
    if shutil.which("ros2"):
        return ["ros2", "run", PACKAGE_NAME, name]
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        executable = Path(get_package_prefix(PACKAGE_NAME)) / "lib" / PACKAGE_NAME / name
    except PackageNotFoundError as exc:
        raise ArmsCellError("arms_cell is not in the ament index: run `make setup` and `. ./env.sh`") from exc
    if not executable.is_file():
        raise ArmsCellError(f"executable {executable} not found: run `make setup`")
    return [str(executable)]


def node_command(name: str, params_file: Path, program: list[str] | None = None) -> list[str]:
    """The command line of node ``name``: ``program`` (a node of the user's; default ours) and the
    arguments every node gets: the run's parameter file, and the remap to the role's name."""
    return [*(program or our_program(name)), "--ros-args", "--params-file", str(params_file),
            "-r", f"__node:={name}"]


def own_nodes(values: list[str], params: CellParams) -> dict[str, list[str]]:
    """The roles ``--node ROLE=COMMAND`` gives to the user's commands: each role's COMMAND split
    as a shell would (shlex). ArmsCellError naming the value for an unknown role, a role given
    twice, camera_controller in a run without the eye-in-hand camera, an empty COMMAND, or one
    whose program is neither on PATH nor an executable file."""
    roles = cell_nodes(params)
    nodes: dict[str, list[str]] = {}
    for value in values:
        role, equals, command = value.partition("=")
        where = f"--node {value!r}"
        if not equals or role not in REPLACEABLE_ROLES:
            raise ArmsCellError(f"{where}: ROLE=COMMAND with ROLE one of {', '.join(REPLACEABLE_ROLES)}")
        if role in nodes:
            raise ArmsCellError(f"{where}: the role {role} is given twice")
        if role not in roles:
            raise ArmsCellError(f"{where}: {role} runs only with the eye-in-hand camera (vision.source: camera)")
        try:
            words = shlex.split(command)
        except ValueError as exc:
            raise ArmsCellError(f"{where}: COMMAND is not a command line ({exc})") from None
        if not words:
            raise ArmsCellError(f"{where}: COMMAND is empty (e.g. {role}='python3 my_node.py')")
        if shutil.which(words[0]) is None:
            raise ArmsCellError(f"{where}: the program {words[0]!r} is neither on PATH nor an executable file")
        nodes[role] = words
    return nodes


def node_parameters(params: CellParams, out: Path, nodes: dict[str, list[str]] | None = None) -> Path:
    """DIR/params.yaml: every parameter of the run, plus what the launcher sets (sim time, the
    nodes the sim waits for, the bag), for every node; its header names the roles ``nodes``
    gives to the user's commands."""
    waited = [name for name in cell_nodes(params) if name != "sim"]  # the recorder too
    replaced = "".join(f"# {role} is run by {json.dumps(shlex.join(words))}\n" for role, words in (nodes or {}).items())
    return write_run_parameters(params, out, {"use_sim_time": True, "lockstep.wait_for_nodes": waited},
                                header=f"# Parameters of the cell run in {out} (every node).\n{replaced}")


def node_environment(domain: int | None) -> dict[str, str]:
    env = dict(os.environ)
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env["PYTHONUNBUFFERED"] = "1"
    return env


def interrupt(node: NodeProcess) -> None:
    """SIGINT to the node's process group, then SIGCONT (a stopped process acts on it then)."""
    for signum in (signal.SIGINT, signal.SIGCONT):
        try:
            os.killpg(node.process.pid, signum)
        except ProcessLookupError:
            return


def stopped_groups(processes: list[NodeProcess]) -> list[str]:
    """The nodes with a stopped process in their group (SIGSTOP, a debugger: state T in /proc)."""
    groups = {node.process.pid: node.name for node in processes if node.process.poll() is None}
    stopped = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        state, group = fields[0], int(fields[2])  # stat fields 3 (state) and 5 (process group)
        if state in ("T", "t") and group in groups:
            stopped.add(groups[group])
    return sorted(stopped)


class Launcher:
    def __init__(self, args: argparse.Namespace) -> None:
        self.args = args
        self.out: Path = args.out
        self.processes: list[NodeProcess] = []
        self.progress = Progress()
        self.tty = sys.stdout.isatty()
        self.env = {**node_environment(args.domain), LAUNCHER_PID_ENV: str(os.getpid())}  # the nodes' lifeline
        self.failure = ""  # why the run ended early, for the summary
        self.own_nodes: dict[str, list[str]] = {}  # role -> the user's command that runs it (--node)
        self.optional_ended: set[str] = set()  # the optional nodes whose end was said

    # -- processes --------------------------------------------------------------------------
    def start(self, name: str, params_file: Path, arguments: tuple[str, ...] = ()) -> NodeProcess:
        """Start node ``name`` with the run's parameter file (and ``arguments`` after its own)."""
        log = self.out / "logs" / f"{name}.log"
        handle = open(log, "w")
        process = subprocess.Popen([*node_command(name, params_file, self.own_nodes.get(name)), *arguments],
                                   stdout=handle, stderr=subprocess.STDOUT, env=self.env, start_new_session=True)
        node = NodeProcess(name, process, log, handle)
        self.processes.append(node)
        return node

    def dead(self) -> NodeProcess | None:
        """The first node of the cell that has ended; an optional node that has ended is named
        once on stderr, and the cell runs on."""
        for node in self.processes:
            if node.process.poll() is None:
                continue
            if node.name not in OPTIONAL_NODES:
                return node
            if node.name not in self.optional_ended:
                self.optional_ended.add(node.name)
                self.end_progress_line()
                print(f"cell: the {node.name} ended with exit code {node.process.returncode} (its log: {node.log}); "
                      f"the cell runs on. Its last lines:\n{node.tail(5)}", file=sys.stderr)
        return None

    def start_viewer(self, params_file: Path) -> None:
        """The live view (``--view``), on ``--view-port``; says where to open it."""
        self.start(VIEWER, params_file, ("-p", f"{VIEWER}.port:={self.args.view_port}"))
        address, app = view_urls(self.args.view_port)
        print(f"cell: live view on {address}: open {app} (or, in the Foxglove desktop app, Open connection -> "
              f"Foxglove WebSocket -> {address}) with the layout foxglove/cell.json", flush=True)

    def stop(self, names: list[str] | None = None) -> None:
        """SIGINT the nodes (all, in reverse start order, or ``names``; then SIGCONT, so that a
        stopped one acts on it), then wait, then SIGKILL those still running after STOP_TIMEOUT
        (named on stderr)."""
        chosen = [n for n in reversed(self.processes) if names is None or n.name in names]
        for node in chosen:
            if node.process.poll() is None:
                interrupt(node)
        deadline = time.monotonic() + STOP_TIMEOUT
        for node in chosen:
            try:
                node.process.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(node.process.pid, signal.SIGKILL)
                node.process.wait()
                print(f"cell: node '{node.name}' did not end within {STOP_TIMEOUT:g} s of SIGINT; killed (SIGKILL)",
                      file=sys.stderr)
            node.close_log()

    # -- the run ------------------------------------------------------------------------------
    def run(self) -> int:
        try:
            params = parameters_of(self.args, self.args.experiment)
            check_cell(params)
            self.own_nodes = own_nodes(self.args.node, params)
            if self.args.view:
                check_port(ViewerParams().host, self.args.view_port)
            claim_output(self.out, self.args.overwrite)
        except ArmsCellError as exc:
            print(f"cell: error: {exc}", file=sys.stderr)
            return ExitCode.BAD_CONFIGURATION
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from arms_cell.nodes.launch_monitor import Monitor

        rclpy.init(args=[], domain_id=self.args.domain, signal_handler_options=SignalHandlerOptions.NO)
        monitor = Monitor(self.progress)
        running = monitor.cell_nodes_seen(CELL_NODES, DISCOVERY_WAIT)
        if running:
            print(f"cell: error: ROS domain {self.env.get('ROS_DOMAIN_ID', '0')} already runs a cell (nodes: "
                  f"{', '.join(running)}); give each cell its own --domain", file=sys.stderr)
            monitor.destroy_node()
            rclpy.shutdown()
            return ExitCode.BAD_CONFIGURATION
        (self.out / "logs").mkdir(parents=True, exist_ok=True)
        params_file = node_parameters(params, self.out, self.own_nodes)
        start = time.monotonic()
        try:
            # all at once: nothing is published before the recorder hears every node (the nodes'
            # wait for the graph, arms_cell.nodes.base.DrainingNode.graph_missing)
            for name in cell_nodes(params):
                self.start(name, params_file)
            if self.args.view:
                self.start_viewer(params_file)
            end = self.watch(monitor, params)
        except Interrupted:
            for signum in STOP_SIGNALS:  # the stop below is bounded; a second Ctrl-C would cut it short
                signal.signal(signum, signal.SIG_IGN)
            self.end_progress_line()
            print("cell: interrupted; stopping every node", file=sys.stderr)
            self.finish_recording(monitor, hold=True)
            self.stop()
            end, self.failure = RunEnd.INTERRUPTED, "Ctrl-C, SIGTERM or SIGHUP to the launcher"
        except ArmsCellError as exc:
            print(f"cell: error: {exc}", file=sys.stderr)
            self.stop()
            end, self.failure = RunEnd.NODE_FAILED, str(exc)
        finally:
            monitor.destroy_node()
            rclpy.shutdown()
        summary = self.summary(params, end, time.monotonic() - start)
        write_summary(summary, self.out)
        if summary["steps"]:
            print_summary(summary)
        print(f"summary: {self.out / 'summary.json'}  bag: {self.out / 'bag'}")
        if end is RunEnd.NODE_REFUSED:
            return ExitCode.BAD_CONFIGURATION
        if end is RunEnd.NODE_FAILED:
            return ExitCode.NODE_FAILED
        if end is RunEnd.INTERRUPTED:
            return ExitCode.INTERRUPTED
        separated = summary["separated"] and end is RunEnd.FINISHED
        return ExitCode.SEPARATED if separated else ExitCode.NOT_SEPARATED

    def summary(self, params: CellParams, end: RunEnd, wall_time: float) -> dict[str, Any]:
        """summary.json of the run from its bag, whatever ended it: after a fault, an interruption
        or the wall-clock limit its outcome says so (failed, interrupted) and ``failure`` why; a
        bag without one whole period gives only the outcome, the failure and ``steps`` 0."""
        try:
            summary = summary_from_bag(self.out / "bag", params, wall_time)
        except ArmsCellError as exc:
            print(f"cell: no figures from the bag: {exc}", file=sys.stderr)
            summary = {"outcome": FAILED, "separated": False, "failure": "", "steps": 0}
        if end is not RunEnd.FINISHED:
            summary["outcome"] = FAILED if end in (RunEnd.NODE_FAILED, RunEnd.NODE_REFUSED) else INTERRUPTED
            summary["failure"] = self.failure
        summary["sim_steps"] = self.progress.held_step
        if self.progress.held_step is not None and summary["steps"] != self.progress.held_step:
            print(f"cell: warning: the bag ends at step {summary['steps']}, the sim at step "
                  f"{self.progress.held_step} (the recorder's log names what is missing)", file=sys.stderr)
        summary["params_files"] = list(self.args.params_file)
        summary["params_set"] = list(self.args.assignments)
        summary["graph"] = True
        summary["nodes"] = {role: shlex.join(words) for role, words in self.own_nodes.items()}
        # the sim's own figure: simulated time over wall time since its first step
        summary["stepping_real_time_factor"] = float(self.progress.rtf) if self.progress.rtf != "?" else None
        return summary

    def watch(self, monitor, params: CellParams) -> RunEnd:
        """Show progress until the run ends; every node is stopped when this returns."""
        max_wall = self.args.timeout
        start = self.progress.started_at = time.monotonic()
        while True:
            monitor.hear(0.1)
            self.show_progress(monitor)
            dead = self.dead()
            fault = (f"node '{dead.name}' ended with exit code {dead.process.returncode}" if dead is not None
                     else self.sim_silence(params))
            if fault:
                self.end_progress_line()
                stopped = stopped_groups(self.processes)
                self.failure = fault + (f"; stopped (SIGSTOP): {', '.join(stopped)}" if stopped else "")
                tail = f" Its last lines:\n{dead.tail()}" if dead is not None else ""
                print(f"cell: {self.failure}; stopping the others.{tail}", file=sys.stderr)
                self.finish_recording(monitor, hold=True)
                self.stop()
                refused = dead is not None and dead.process.returncode == ExitCode.BAD_CONFIGURATION
                return RunEnd.NODE_REFUSED if refused else RunEnd.NODE_FAILED
            if self.progress.sim_ended:
                self.end_progress_line()
                self.finish_recording(monitor, hold=False)
                self.stop()
                return RunEnd.FINISHED
            if max_wall and time.monotonic() - start > max_wall:
                self.end_progress_line()
                self.failure = f"no end after {max_wall:.0f} s of wall time (--timeout)"
                print(f"cell: {self.failure}; stopping", file=sys.stderr)
                self.finish_recording(monitor, hold=True)
                self.stop()
                return RunEnd.WALL_TIMEOUT

    def sim_silence(self, params: CellParams) -> str:
        """Why the sim is deemed silent ("" while it is not): it holds no state, yet has said
        nothing for lockstep.timeout (its own wait for a silent node) + SIM_SILENCE_MARGIN +
        three of its status periods in wall time (sim.marker_period over its real-time factor);
        or it has said nothing at all for lockstep.start_timeout (the nodes' bound on their
        wait for the graph) + lockstep.timeout + SIM_SILENCE_MARGIN since the nodes started."""
        p = self.progress
        if p.sim_heard_at is None:
            if p.started_at is None:
                return ""
            waited = time.monotonic() - p.started_at
            limit = params.lockstep.start_timeout + params.lockstep.timeout + SIM_SILENCE_MARGIN
            return (f"node 'sim' is silent: no {topics.SIM_STATUS.name} in the {waited:.1f} s since the nodes "
                    f"started" if waited > limit else "")
        if p.holding:
            return ""
        rtf = float(p.rtf) if p.rtf != "?" else 0.0
        status_wall = params.sim.marker_period / max(rtf, 1e-3)
        limit = params.lockstep.timeout + SIM_SILENCE_MARGIN + 3.0 * status_wall
        silent_for = time.monotonic() - p.sim_heard_at
        if silent_for <= limit:
            return ""
        return f"node 'sim' is silent: no {topics.SIM_STATUS.name} for {silent_for:.1f} s"

    def finish_recording(self, monitor, hold: bool) -> None:
        """End the recording. With ``hold`` (the run did not reach its end) the sim first stops
        the arms safely: SIGINT (mid-run it brakes and holds the arms, says so and exits; before
        time starts it ends at once), heard until it has exited, at most STOP_TIMEOUT. Then the
        recorder is stopped: on SIGINT it records until the bag holds the sim's final period
        (arms_cell.nodes.recorder) and closes the bag."""
        sim = next((n for n in self.processes if n.name == "sim"), None)
        if hold and sim is not None and sim.process.poll() is None:
            interrupt(sim)
            deadline = time.monotonic() + STOP_TIMEOUT
            while sim.process.poll() is None and time.monotonic() < deadline:
                monitor.hear(0.1)
        while monitor.hear(LAST_WORD_WAIT):  # what the sim said last may still be on its way
            pass
        if sim is not None and sim.process.poll() == ExitCode.NODE_FAILED:
            said = [line for line in sim.tail(40).splitlines() if "silent" in line or "held" in line]
            print("cell: the sim stopped the arms safely:\n" + "\n".join(said), file=sys.stderr)
            self.failure += "".join(f"; {line.split(']: ', 1)[-1]}" for line in said if "silent" in line)
        self.stop(["recorder"])

    def show_progress(self, monitor) -> None:
        """The progress line: redrawn in place on a terminal, else whole lines (TTY_PERIOD,
        LOG_PERIOD); before the first state, what the start still waits for."""
        p = self.progress
        now = time.monotonic()
        starting = p.phase == Progress.phase
        state = (self.awaited(monitor) if starting else p.phase, p.passage)
        due = (now - p.last_print >= TTY_PERIOD if self.tty
               else state != p.shown or now - p.last_print >= LOG_PERIOD)
        if not due:
            return
        p.last_print, p.shown = now, state
        line = (f"cell: starting, waiting for {state[0]}" if starting else
                f"cell: {p.phase:8s} passage {p.passage}  links intact {p.links_intact:>3}  "
                f"sim {float(p.sim_time):7.2f} s  x{p.rtf} real time")
        if self.tty:
            print(f"\r{line:<{p.width}} ", end="", flush=True)
            p.open_line, p.width = True, len(line)
        else:
            print(line, flush=True)

    def awaited(self, monitor) -> str:
        """What the start waits for: the nodes the launcher's node does not see yet, else the
        sim's first state (the nodes' own wait for the graph, ``lockstep.start_grace``)."""
        seen = set(monitor.get_node_names())
        unseen = [node.name for node in self.processes if node.name not in seen and node.name not in OPTIONAL_NODES]
        return f"nodes: {', '.join(unseen)}" if unseen else "the first state (discovery)"

    def end_progress_line(self) -> None:
        """End the line redrawn in place on the terminal, if one is open (before other output)."""
        if self.progress.open_line:
            print(flush=True)
            self.progress.open_line = False


def parse_arguments(argv: list[str] | None = None) -> argparse.Namespace:
    """``cell``'s command line (argparse exits 2 on a bad one)."""
    parser = argparse.ArgumentParser(prog="cell", **help_text(__doc__))
    parser.add_argument("--experiment", type=int, choices=(1, 2), default=2,
                        help="1: the guide line fixed at each passage's start; 2 (default): corrected online "
                             "from the camera")
    add_output_arguments(parser)
    add_parameter_arguments(parser)
    parser.add_argument("--node", action="append", default=[], metavar="ROLE=COMMAND",
                        help=f"run COMMAND (split as a shell would) in the role ROLE ({', '.join(REPLACEABLE_ROLES)}) "
                             "in place of our node, with the same arguments, environment and log; repeatable, "
                             "one per role")
    parser.add_argument("--domain", type=int, default=None, metavar="N", help="ROS_DOMAIN_ID for every node (0-101)")
    parser.add_argument("--timeout", type=float, default=900.0, metavar="S",
                        help="wall-clock limit of the run, s (default 900; 0: none)")
    parser.add_argument("--view", action="store_true",
                        help="also serve the live view for the Foxglove app on ws://localhost:PORT (docs/viewing.md)")
    parser.add_argument("--view-port", type=_port, default=ViewerParams().port, metavar="PORT",
                        help=f"the live view's TCP port (default {ViewerParams().port})")
    return parser.parse_args(argv)


def _port(text: str) -> int:
    """A TCP port from the command line (argparse's type: a bad one exits 2 naming it)."""
    try:
        port = int(text)
    except ValueError:
        port = 0
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a TCP port (1-65535)")
    return port


def run_cell(launcher: Launcher) -> int:
    """Run ``launcher``'s cell, Ctrl-C, SIGTERM and SIGHUP stopping it (and accepted by the nodes
    it starts): ``cell``'s exit status. ``launcher.processes`` then holds every node started."""
    domain = launcher.args.domain
    if domain is not None and not 0 <= domain <= 101:
        print(f"cell: error: --domain {domain} is outside 0-101", file=sys.stderr)
        return ExitCode.BAD_CONFIGURATION

    def interrupt(signum: int, frame: Any) -> None:
        raise Interrupted()

    accept_stop_signals()  # and so do the nodes it starts
    for signum in STOP_SIGNALS:  # SIGHUP: the terminal closed
        signal.signal(signum, interrupt)
    return launcher.run()


def main(argv: list[str] | None = None) -> int:
    return run_cell(Launcher(parse_arguments(argv)))


if __name__ == "__main__":
    sys.exit(main())
