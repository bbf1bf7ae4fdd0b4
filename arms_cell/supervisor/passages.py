"""The passage state machine (§III-A): passages along the guide line at increasing depth.

For each passage k at depth z_k (Table II): ACQUIRE a fresh guide line from the camera and
fit it (7) (to its points at the passage's level, :meth:`Supervisor.level_points`); APPROACH
above its start at the approach height; DESCEND to the passage depth, then fit the passage
again to the latest line, so that the cut starts from the valley as it is then (with or
without the online correction); CUT along the fitted curve (the trajectory of §III-B); RETREAT
up to the retreat height along the cutting surface's lean (to the first passage's curve at the
far end, :meth:`Supervisor.top_y_at`), out of the meat but below the approach height (above the
passage's far end the cutting arm is at the edge of its workspace: with the knife down, its
joint 6 reaches its limit near the approach height), and then, with ``retreat_to_start``, back
above the passage's start at the approach height, so that the cutting arm is out of the
eye-in-hand camera's view of the valley when the next line is taken. The run is DONE
when every link is cut (after the retreat), and FAILED when the guide line stays unavailable
or the passages run out with links left. Pure logic: it sees the knife position, the count
of intact links and the camera's guide lines, and gives the knife's motion segment.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from arms_cell.config.supervisor import SupervisorParams
from arms_cell.control.motion import LinearMove
from arms_cell.control.trajectory import R_INIT, PassageTrajectory, TrajectoryPoint, fit_quadratic
from arms_cell.errors import ArmsCellError
from arms_cell.model.robot import ArmModel


class Phase(str, Enum):
    WAIT = "wait"
    ACQUIRE = "acquire"
    APPROACH = "approach"
    DESCEND = "descend"
    CUT = "cut"
    RETREAT = "retreat"
    DONE = "done"
    FAILED = "failed"


class PassageRefused(ArmsCellError):
    """A passage cannot be planned from the guide line seen (the reason says why)."""


@dataclass
class PassageRecord:
    """What happened in one passage."""

    index: int  # 1-based, as in Table II
    depth: float  # nominal z_k, m
    knife_height: float  # z the knife actually ran at, m
    coeffs: np.ndarray  # [a0, a1, a2] of the fitted guide line (7)
    x_start: float
    x_end: float
    guide_line: np.ndarray  # (M, 3) the line seen before cutting (Fig. 7/8)
    t_start: float  # s, start of the cut
    line_stamp: float = -np.inf  # s, image time of the line the passage was planned from
    t_end: float = float("nan")
    links_before: int = 0
    links_after: int = 0


@dataclass
class Segment:
    """The knife's current motion: a trajectory started at ``t0`` (s, sim time)."""

    phase: Phase
    t0: float
    motion: LinearMove | PassageTrajectory
    passage: int = 0

    def sample(self, t: float) -> TrajectoryPoint:
        return self.motion.sample(t - self.t0)

    @property
    def t_end(self) -> float:
        return self.t0 + self.motion.duration


def knife_reach(model: ArmModel) -> Callable[[np.ndarray], str | None]:
    """The reach check of the cutting arm, the knife pointing down (R_init)."""
    return lambda point: model.reach_problem(point, R_INIT[:, 2])


def hold_segment(position: np.ndarray, rotation: np.ndarray) -> Segment:
    """The knife held where it starts, before the first decision."""
    return Segment(Phase.WAIT, 0.0, LinearMove(position, position, rotation, rotation, 1e-3))


@dataclass
class Supervisor:
    """Runs the passages; call :meth:`update` every control period, then :meth:`target`."""

    params: SupervisorParams
    start_position: np.ndarray
    start_rotation: np.ndarray
    phase: Phase = Phase.WAIT
    passages: list[PassageRecord] = field(default_factory=list)
    failure: str = ""
    segment: Segment | None = None
    planned: PassageTrajectory | None = None
    #: Why the knife cannot reach a tool point (None when it can); None: no reach check.
    reach_check: Callable[[np.ndarray], str | None] | None = None
    #: After the retreat up, go back above the passage's start (out of the camera's view).
    retreat_to_start: bool = False
    #: Run each passage over the widest x extent of the passages' lines so far, not its own line's.
    span_widest: bool = False
    _phase_since: float = 0.0
    _back_at_start: bool = False
    _knife: np.ndarray | None = None
    _separated: bool = False

    def __post_init__(self) -> None:
        self.segment = hold_segment(self.start_position, self.start_rotation)

    @property
    def passage_index(self) -> int:
        """1-based index of the current (or last) passage; 0 before the first."""
        return len(self.passages)

    @property
    def finished(self) -> bool:
        return self.phase in (Phase.DONE, Phase.FAILED)

    @property
    def pulling(self) -> bool:
        """The pulling arm pulls while a link holds and the run lasts: once the last link is cut
        the free muscle would only be dragged over the table by the set force."""
        return not self.finished and not self._separated

    def target(self, t: float) -> TrajectoryPoint:
        """The knife's desired state at t."""
        return self.segment.sample(t)

    def _enter(self, phase: Phase, t: float, motion: LinearMove | PassageTrajectory | None = None) -> None:
        self.phase = phase
        self._phase_since = t
        if motion is not None:
            self.segment = Segment(phase, t, motion, self.passage_index)

    def _move(self, t: float, phase: Phase, p1: np.ndarray, r1: np.ndarray) -> None:
        """A straight move from where the knife is (its set point's orientation) to (p1, r1)."""
        here = self.segment.sample(t)
        move = LinearMove.at_speed(
            self._knife, p1, here.rotation, r1, self.params.move_speed,
            self.params.min_move_duration,
        )
        self._enter(phase, t, move)

    def top_y_at(self, x: float) -> float:
        """y (m) at ``x`` of the first passage's curve (7), the valley at the top: a retreat lifting
        the knife to it from a deeper passage's end follows the cutting surface's lean out of the
        valley (straight up, it would cross the upper part of the face that leans over the knife,
        into the muscle)."""
        return float(np.polynomial.polynomial.polyval(x, self.passages[0].coeffs))

    def depth_of(self, passage: int) -> float:
        """Nominal depth of 1-based passage ``passage`` (the last depth repeats)."""
        return self.params.depth_of(passage)

    def knife_height(self, depth: float) -> float:
        """The knife runs just below the depth, but never closer to the table than its clearance."""
        floor = self.params.table_height + self.params.table_clearance
        return max(depth - self.params.cut_clearance, floor)

    def level_points(self, guide_line: np.ndarray, passage: int) -> np.ndarray:
        """The points of ``guide_line`` within ``fit_level_band`` of the passage's depth, or the
        whole line when that band is 0 or fewer than 3 distinct x are in it. Where the object's end columns are deformed,
        the line's end points can lie on the hull of a lower level (a bottom corner sticking out
        further in x than the top one), whose y differs by the surface's lean and the valley's
        opening; fitted with the rest they bend the whole curve (7) away from the valley."""
        if self.params.fit_level_band <= 0.0:
            return guide_line
        depth = self.depth_of(passage)
        level = guide_line[np.abs(guide_line[:, 2] - depth) <= self.params.fit_level_band]
        return level if len(np.unique(level[:, 0])) >= 3 else guide_line

    def plan(self, guide_line: np.ndarray, passage: int) -> tuple[PassageTrajectory, np.ndarray]:
        """Fit (7) to the line seen and time the passage (8)-(11) over the line's extent in x plus
        ``end_margin`` (with ``span_widest``, over the widest extent of the passages so far);
        raises PassageRefused."""
        if guide_line is None or len(guide_line) < 3:
            raise PassageRefused(f"passage {passage}: guide line has {0 if guide_line is None else len(guide_line)} points, 3 needed")
        coeffs = fit_quadratic(self.level_points(guide_line, passage))
        margin = self.params.end_margin
        x_start, x_end = float(guide_line[0, 0]) - margin, float(guide_line[-1, 0]) + margin
        if self.span_widest and self.passages:
            x_start = min(x_start, *(record.x_start for record in self.passages))
            x_end = max(x_end, *(record.x_end for record in self.passages))
        trajectory = PassageTrajectory.with_mean_speed(
            coeffs, x_start, x_end, self.knife_height(self.depth_of(passage)), self.params.cut_speed
        )
        if self.reach_check is not None:
            approach = self.params.approach_height
            for s in np.linspace(0.0, trajectory.duration, 9):
                point = trajectory.sample(s).position
                for probe in (point, np.array([point[0], point[1], approach])):
                    problem = self.reach_check(probe)
                    if problem is not None:
                        raise PassageRefused(f"passage {passage}: the guide line is out of reach: {problem}")
        return trajectory, coeffs

    def update(self, t: float, knife_position: np.ndarray, links_intact: int,
               guide_line: np.ndarray | None, guide_stamp: float) -> Phase:
        """Advance the state machine at sim time t (s).

        Moves start from ``knife_position`` (m), so that the set point stays continuous when
        the online correction has moved the knife off the planned line. ``guide_line`` is the camera's latest line (M, 3) or None, ``guide_stamp`` its time; a
        line counts as fresh for a passage when taken after the passage's ACQUIRE began.
        """
        self._knife = np.asarray(knife_position, dtype=float)
        self._separated = self._separated or links_intact == 0
        phase = self.phase
        segment_done = t >= self.segment.t_end
        if phase is Phase.WAIT and t >= self.params.start_delay:
            self._enter(Phase.ACQUIRE, t)
        elif phase is Phase.ACQUIRE:
            self._acquire(t, links_intact, guide_line, guide_stamp)
        elif phase is Phase.APPROACH and segment_done:
            start = self.planned.start
            self._move(t, Phase.DESCEND, start, self.planned.sample(0.0).rotation)
        elif phase is Phase.DESCEND and segment_done:
            record = self.passages[-1]
            if guide_line is not None and guide_stamp > record.line_stamp:
                self._replan(record, guide_line, guide_stamp)
            record.t_start = t
            record.links_before = links_intact
            self._enter(Phase.CUT, t, self.planned)
        elif phase is Phase.CUT and segment_done:
            record = self.passages[-1]
            record.t_end = t
            record.links_after = links_intact
            end = self.planned.end
            lift = np.array([end[0], self.top_y_at(end[0]), self.params.retreat_height])
            self._move(t, Phase.RETREAT, lift, self.segment.sample(t).rotation)
            self._back_at_start = not self.retreat_to_start
        elif phase is Phase.RETREAT and segment_done and not self._back_at_start:
            start = self.planned.start
            self._move(t, Phase.RETREAT, np.array([start[0], start[1], self.params.approach_height]),
                       self.segment.sample(t).rotation)
            self._back_at_start = True
        elif phase is Phase.RETREAT and segment_done:
            if links_intact == 0:
                self._enter(Phase.DONE, t)
            elif self.passage_index >= self.params.max_passages:
                self.failure = f"{links_intact} links still intact after {self.passage_index} passages"
                self._enter(Phase.FAILED, t)
            else:
                self._enter(Phase.ACQUIRE, t)
        return self.phase

    def _replan(self, record: PassageRecord, guide_line: np.ndarray, guide_stamp: float) -> None:
        """Fit the passage again to a newer line (the end of the descent); keep the plan if refused."""
        try:
            trajectory, coeffs = self.plan(guide_line, record.index)
        except ArmsCellError:
            return
        self.planned = trajectory
        record.coeffs, record.guide_line, record.line_stamp = coeffs, np.array(guide_line), guide_stamp
        record.x_start, record.x_end = trajectory.start[0], trajectory.end[0]

    def _acquire(self, t: float, links_intact: int, guide_line: np.ndarray | None, guide_stamp: float) -> None:
        if links_intact == 0:
            self._enter(Phase.DONE, t)
            return
        fresh = guide_line is not None and guide_stamp >= self._phase_since
        if not fresh:
            if t - self._phase_since > self.params.acquire_timeout:
                self.failure = f"no guide line for {t - self._phase_since:.2f} s before passage {self.passage_index + 1}"
                self._enter(Phase.FAILED, t)
            return
        passage = self.passage_index + 1
        try:
            trajectory, coeffs = self.plan(guide_line, passage)
        except ArmsCellError as exc:
            self.failure = f"passage {passage} refused: {exc}"
            self._enter(Phase.FAILED, t)
            return
        self.planned = trajectory
        self.passages.append(
            PassageRecord(
                index=passage, depth=self.depth_of(passage), knife_height=trajectory.depth, coeffs=coeffs,
                x_start=trajectory.start[0], x_end=trajectory.end[0], guide_line=np.array(guide_line), t_start=t,
                line_stamp=guide_stamp,
            )
        )
        start = trajectory.start
        above = np.array([start[0], start[1], self.params.approach_height])
        self._move(t, Phase.APPROACH, above, trajectory.sample(0.0).rotation)
