"""What the report draws, read from one bag: the passages, the time series, the run's summary,
and every problem met on the way (one sentence each, for the user).

A bag is read once for the series (decoded by :func:`arms_cell.bag.read_bag`, no ROS graph)
and once more by :func:`summary_from_bag` for the summary table, so the table's figures are
those of the cell's own summary.json. Whatever a missing topic or a truncated file leaves is
still loaded; :attr:`Run.problems` says what is lost.
"""

from __future__ import annotations

import json
import math
import tempfile
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arms_cell.bag import (
    BagError,
    BagTruncatedError,
    BagTruncatedWarning,
    load_metadata,
    read_bag,
    topic_counts,
)
from arms_cell.cell.bag_summary import summary_from_bag
from arms_cell.config.cell import SPECS_BY_NAME, CellParams, cell_params, load_cell_params
from arms_cell.config.files import read_parameter_file
from arms_cell.config.recorder import PARAMS_KEY
from arms_cell.control.trajectory import PassageTrajectory
from arms_cell.errors import ArmsCellError
from arms_cell.interfaces import topics
from arms_cell.interfaces.ground_truth import COLUMNS, GroundTruth
from arms_cell.interfaces.stamps import NS_PER_S
from arms_cell.report.scenes import INSTANTS, Scenes, load_scenes
from arms_cell.supervisor.passages import Phase
from arms_cell.supervisor.segment_codec import SupervisorTick, TickDecoder, values_of_message

#: The node whose view of the parameter file the runners use.
PARAMS_NODE = "experiment"

#: The topics the figures use, and what is lost without each.
USED = {
    topics.SEGMENT.name: "the passages are unknown, so the x-y plots are omitted and the other plots have no "
                         "passage marks",
    topics.GROUND_TRUTH.name: "the x-y plots have no knife path, and the pulling-frame and links-cut plots are "
                              "omitted",
    topics.WRENCH.name: "the force plot is omitted",
    topics.GUIDE_LINE.name: "the x-y plots are drawn without the camera lines",
}


@dataclass
class Passage:
    """One passage's CUT phase: what the x-y plot of Fig. 7/8 shows."""

    number: int
    depth: float  # m, nominal (Table II)
    t_start: float  # s, first period of CUT
    t_end: float  # s, last period of CUT
    trajectory: PassageTrajectory  # the planned knife path (quadratic fit of the guide line)
    line_before: np.ndarray | None = None  # (M, 2) xy, m: last camera line before t_start
    line_before_t: float = math.nan  # s
    lines_during: list[np.ndarray] = field(default_factory=list)  # camera lines during CUT
    knife_xy: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))  # ground truth during CUT

    def planned_xy(self, points: int = 200) -> np.ndarray:
        """The planned quadratic between the passage's x ends, (points, 2), m."""
        a0, a1, a2 = self.trajectory.coeffs
        x = np.linspace(self.trajectory.start[0], self.trajectory.end[0], points)
        return np.column_stack([x, a0 + a1 * x + a2 * x * x])


@dataclass
class Run:
    """One bag, loaded."""

    bag: Path
    experiment: int
    params: CellParams
    params_source: str
    label: str = ""
    passages: list[Passage] = field(default_factory=list)
    truth_t: np.ndarray = field(default_factory=lambda: np.empty(0))  # s, per control period
    links_total: int = 0  # intact at the first period
    links_cut: np.ndarray = field(default_factory=lambda: np.empty(0))
    links_broken: np.ndarray = field(default_factory=lambda: np.empty(0))
    pulling_y: np.ndarray = field(default_factory=lambda: np.empty(0))  # m
    force_t: np.ndarray = field(default_factory=lambda: np.empty(0))  # s
    force: np.ndarray = field(default_factory=lambda: np.empty(0))  # N, along the pulling direction
    has_guide_lines: bool = False
    scenes: Scenes = field(default_factory=Scenes)  # the cell at the start and end of each passage
    summary: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def empty(self) -> bool:
        """Nothing to draw and no summary."""
        return not (self.passages or self.truth_t.size or self.force_t.size or self.summary)


def load_run(bag: str | Path) -> Run:
    """Load a bag directory for the report.

    Raises:
        ArmsCellError: nothing can be read from it: not a bag, its file is not MCAP (BagError),
            or a supervisor segment is not decodable (SegmentDecodeError).
    """
    bag = Path(bag)
    problems: list[str] = []
    truncation = None
    try:
        counts = topic_counts(bag)
    except BagTruncatedError as error:
        truncation = error
        with _truncation_reported():
            counts = topic_counts(bag, allow_truncated=True)
    sibling = _sibling_summary(bag, problems)
    params, source = run_parameters(bag, sibling, problems)
    run = Run(bag, params.experiment, params, source, problems=problems)
    present = [name for name in USED if counts.get(name, 0) > 0]
    problems += [f"{bag}: no message on {name}: {USED[name]}" for name in USED if name not in present]
    if present:
        _load_series(run, present)
    if run.passages:
        instants = [(p.number, instant, t) for p in run.passages for instant, t in zip(INSTANTS, (p.t_start, p.t_end))]
        with _truncation_reported():
            run.scenes = load_scenes(bag, params, instants, counts)
        problems += [f"{bag}: {sentence}" for sentence in run.scenes.not_shown]
    if truncation is not None:
        until = f" (up to sim time {run.truth_t[-1]:.2f} s)" if run.truth_t.size else ""
        problems.insert(0, f"{truncation.path}: truncated ({truncation.reason}); {truncation.recovered} "
                           f"messages recovered{until}: the report shows the run up to there")
    run.summary = _summary(bag, params, sibling.get("wall_time_s", math.nan), problems)
    return run


def run_parameters(bag: Path, sibling: dict[str, Any], problems: list[str]) -> tuple[CellParams, str]:
    """The run's cell parameters and where they come from: the parameter file kept in the
    bag's metadata, else the package's defaults (experiment from the summary.json next to the
    bag, if any), with a problem saying so."""
    try:
        text = (load_metadata(bag).get("custom_data") or {}).get(PARAMS_KEY)
    except BagError:
        text = None
    if text is not None:
        origin = f"{bag}/metadata.yaml custom_data '{PARAMS_KEY}'"
        with tempfile.TemporaryDirectory() as directory:
            path = Path(directory) / "params.yaml"
            path.write_text(text)
            try:
                return _resolved(path, origin), origin
            except ArmsCellError as error:
                problems.append(f"{bag}: the parameters kept in the bag are unusable ({error})")
    experiment = sibling.get("experiment") if sibling.get("experiment") in (1, 2) else None
    params = load_cell_params(experiment=experiment)
    because = (f"experiment {experiment} from {bag.parent / 'summary.json'}" if experiment is not None
               else f"experiment {params.experiment} as in the defaults")
    problems.append(f"{bag}: no parameters in the bag (metadata custom_data '{PARAMS_KEY}'); "
                    f"using the package defaults, {because}")
    return params, f"package defaults ({because})"


def _resolved(path: Path, origin: str) -> CellParams:
    """The cell's parameters from a parameter file; names that are not the cell's are left out
    (the launcher's file also sets ``use_sim_time``; an older bag may name retired ones)."""
    values = {name: value for name, value in read_parameter_file(path, PARAMS_NODE).items() if name in SPECS_BY_NAME}
    return cell_params(values, dict.fromkeys(values, origin))


def _sibling_summary(bag: Path, problems: list[str]) -> dict[str, Any]:
    """The summary.json the launcher writes next to the bag (``{}`` if none or unreadable)."""
    path = bag.parent / "summary.json"
    if not path.is_file():
        return {}
    try:
        summary = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        problems.append(f"{path}: unreadable ({error}); wall time unknown")
        return {}
    return summary if isinstance(summary, dict) else {}


def _summary(bag: Path, params: CellParams, wall_time: float, problems: list[str]) -> dict[str, Any] | None:
    """The run's summary.json computed from the bag; None (with a problem) when it cannot be."""
    try:
        with _truncation_reported():
            return summary_from_bag(bag, params, wall_time)
    except (ArmsCellError, LookupError, ValueError) as error:  # the latter two: e.g. an older message layout
        reason = error.problem if isinstance(error, BagError) else f"{type(error).__name__}: {error}"
        problems.append(f"{bag}: no summary table: {reason}")
        return None


@contextmanager
def _truncation_reported() -> Iterator[None]:
    """Silence the reader's truncation warnings: a truncation is reported once, as a problem."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BagTruncatedWarning)
        yield


def _load_series(run: Run, present: list[str]) -> None:
    """One pass over the bag (log-time order): passages, ground truth, force and camera lines
    into ``run``."""
    dt = run.params.dt
    direction = run.params.pulling_controller.direction
    ticks: list[tuple[int, SupervisorTick]] = []
    truth: list[list[float]] = []
    force: list[tuple[float, float]] = []
    lines: list[tuple[float, np.ndarray]] = []
    decode = TickDecoder()
    with _truncation_reported():
        for message in read_bag(run.bag, present, allow_truncated=True):
            msg, t = message.message, message.log_time_ns / NS_PER_S
            if message.topic == topics.SEGMENT.name:
                tick = decode(values_of_message(msg, dt))
                ticks.append((tick.step, tick))
            elif message.topic == topics.GROUND_TRUTH.name:
                truth.append(GroundTruth.of_message(msg, dt).encode())
            elif message.topic == topics.WRENCH.name:
                f = msg.wrench.force
                force.append((t, float(np.array([f.x, f.y, f.z]) @ direction)))
            elif msg.poses:
                lines.append((t, np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses])))
    run.has_guide_lines = bool(lines)
    columns = COLUMNS["pulling_position"].stop  # the columns used here
    gt = np.array([row[:columns] for row in truth], dtype=float).reshape(-1, columns)
    gt = gt[np.argsort(gt[:, COLUMNS["step"]], kind="stable")]
    run.truth_t = gt[:, COLUMNS["step"]] * dt
    run.links_cut, run.links_broken = gt[:, COLUMNS["links_cut"]], gt[:, COLUMNS["links_broken"]]
    run.links_total = int(gt[0, COLUMNS["links_intact"]]) if gt.size else 0
    run.pulling_y = gt[:, COLUMNS["pulling_position"]][:, 1]
    if force:
        run.force_t, run.force = np.array(force).T
    run.passages = _passages(sorted(ticks, key=lambda st: st[0]), dt, gt, lines)


def _passages(ticks: list[tuple[int, SupervisorTick]], dt: float, gt: np.ndarray,
              lines: list[tuple[float, np.ndarray]]) -> list[Passage]:
    """The passages in the order they were cut (the first CUT segment of each)."""
    steps: dict[int, list[int]] = {}
    passages: dict[int, Passage] = {}
    for step, tick in ticks:
        if tick.phase is not Phase.CUT:
            continue
        if tick.passage not in passages:
            passages[tick.passage] = Passage(tick.passage, tick.depth, step * dt, step * dt, tick.segment.motion)
        steps.setdefault(tick.passage, []).append(step)
    line_times = np.array([t for t, _ in lines])
    for number, passage in passages.items():
        passage.t_end = steps[number][-1] * dt
        rows = np.isin(gt[:, COLUMNS["step"]].astype(int), steps[number])
        passage.knife_xy = gt[rows][:, COLUMNS["knife_position"]][:, :2]
        before = np.flatnonzero(line_times < passage.t_start)
        if before.size:
            passage.line_before_t, passage.line_before = lines[before[-1]]
        passage.lines_during = [xy for t, xy in lines if passage.t_start <= t <= passage.t_end]
    return list(passages.values())
