"""Per-passage figures of a run, accumulated step by step (the same code for every runner).

A sample is taken every control period while the knife is cutting (phase CUT) and a link still
holds (once the last one is cut there is no valley to follow and the pull has ended); the
passage's figures are then: links cut (from its first period, the approach, to its end: a
descent can cut the first link of its level), the knife's distance to the *true* valley in the xy plane (RMS
and max, m; :mod:`arms_cell.sim.valley`), the knife's least clearance to the nearer muscle
face where the valley is wider than 2d (m, None if it never is), the pulling force along the pulling direction (mean and standard
deviation, N) and the pulling frame's y displacement over the passage (m).

The run's steady pulling force is taken over the cutting samples in which the pulling tool is
(nearly) at rest and off its travel stop: once the last links go, the freed muscle slides off
and no arm holds 100 N on a sliding piece, which is no longer a steady state.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from arms_cell.config.cell import CellParams
from arms_cell.supervisor.passages import Phase
from arms_cell.supervisor.segment_codec import SupervisorTick
from arms_cell.vision.guide_line import lateral_errors


@dataclass(frozen=True)
class StepSample:
    """What the figures need from one control period; every runner gives exactly these."""

    t: float  # s
    tick: SupervisorTick  # the supervisor's decision of this period
    guide_error: float | None  # m, knife to the true valley (None beyond the object's ends)
    force_along_pull: float  # N, measured pull along the pulling direction
    pulling_y: float  # m, the pulling frame's y
    pulling_speed: float  # m/s, the pulling tool's speed
    pulling_travel: float  # m, the pulling tool's travel along the pull from its start
    links_intact: int
    knife_z: float  # m, the knife tip's height
    face_clearance: float | None = None  # m, knife to the nearer face where the valley is wider than 2d

    @property
    def knife_height(self) -> float:
        """z of the current passage's knife path (NaN outside a passage), m."""
        return float(getattr(self.tick.segment.motion, "depth", math.nan))


@dataclass
class PassageFigures:
    """Running sums for one passage."""

    index: int
    depth: float
    knife_height: float
    links_before: int
    links_after: int = 0
    samples: int = 0
    error_sq_sum: float = 0.0
    error_max: float = 0.0
    force_sum: float = 0.0
    force_sq_sum: float = 0.0
    pulling_y_start: float = math.nan
    pulling_y_end: float = math.nan
    t_start: float = math.nan
    t_end: float = math.nan

    error_samples: int = 0
    clearance_min: float = math.inf

    def add(self, t: float, error: float | None, force: float, pulling_y: float, links_intact: int,
            clearance: float | None = None) -> None:
        """One period; ``error`` is None where the true valley is undefined (beyond its ends),
        ``clearance`` where it is not wider than 2d."""
        if self.samples == 0:
            self.t_start, self.pulling_y_start = t, pulling_y
        self.samples += 1
        if error is not None:
            self.error_samples += 1
            self.error_sq_sum += error * error
            self.error_max = max(self.error_max, abs(error))
        if clearance is not None:
            self.clearance_min = min(self.clearance_min, clearance)
        self.force_sum += force
        self.force_sq_sum += force * force
        self.t_end, self.pulling_y_end, self.links_after = t, pulling_y, links_intact

    def summary(self) -> dict:
        n = max(self.samples, 1)
        mean = self.force_sum / n
        variance = max(self.force_sq_sum / n - mean * mean, 0.0)
        return {
            "passage": self.index,
            "depth_m": self.depth,
            "knife_height_m": self.knife_height,
            "t_start_s": self.t_start,
            "t_end_s": self.t_end,
            "links_cut": self.links_before - self.links_after,
            "links_intact_after": self.links_after,
            "tracking_error_rms_m": math.sqrt(self.error_sq_sum / max(self.error_samples, 1)),
            "tracking_error_max_m": self.error_max,
            "face_clearance_min_m": None if math.isinf(self.clearance_min) else self.clearance_min,
            "pulling_force_mean_n": mean,
            "pulling_force_std_n": math.sqrt(variance),
            "pulling_y_displacement_m": self.pulling_y_end - self.pulling_y_start,
        }


@dataclass
class RunFigures:
    """All passages of a run, fed one control period at a time."""

    links_total: int
    passages: list[PassageFigures] = field(default_factory=list)
    steady_samples: int = 0
    steady_force_sum: float = 0.0
    steady_force_sq_sum: float = 0.0

    steady_speed: float = 0.01  # m/s
    max_travel: float = math.inf  # m
    knife_min_z: float = math.inf  # m, over the whole run
    passage_start_links: dict[int, int] = field(default_factory=dict)  # intact links at each passage's first period

    def add(self, sample: StepSample) -> None:
        """One period; only the periods of phase CUT with a link intact count (the knife's lowest
        point: all)."""
        self.knife_min_z = min(self.knife_min_z, sample.knife_z)
        tick = sample.tick
        self.passage_start_links.setdefault(tick.passage, sample.links_intact)
        if tick.phase is not Phase.CUT:
            return
        if sample.links_intact == 0:
            if self.passages and self.passages[-1].index == tick.passage:
                self.passages[-1].links_after = 0
            return
        force = sample.force_along_pull
        if sample.pulling_speed <= self.steady_speed and sample.pulling_travel < self.max_travel:
            self.steady_samples += 1
            self.steady_force_sum += force
            self.steady_force_sq_sum += force * force
        if not self.passages or self.passages[-1].index != tick.passage:
            self.passages.append(
                PassageFigures(tick.passage, tick.depth, sample.knife_height,
                               links_before=self.passage_start_links[tick.passage])
            )
        self.passages[-1].add(sample.t, sample.guide_error, force, sample.pulling_y, sample.links_intact,
                              sample.face_clearance)

    def summary(self) -> list[dict]:
        return [p.summary() for p in self.passages]

    def steady_force(self) -> dict:
        """Mean and standard deviation (N) of the pull over the steady cutting samples."""
        n = max(self.steady_samples, 1)
        mean = self.steady_force_sum / n
        return {
            "pulling_force_steady_mean_n": mean,
            "pulling_force_steady_std_n": math.sqrt(max(self.steady_force_sq_sum / n - mean * mean, 0.0)),
            "pulling_force_steady_samples": self.steady_samples,
        }



@dataclass
class CameraLineFigures:
    """How far the guide line extracted from the camera's images is from the true top line (the
    noise-free visual primitive of the intact links, at the same ceiling), frame by frame:
    per frame the RMS and the max of :func:`arms_cell.vision.guide_line.lateral_errors` (m),
    summarised over the run and per passage (0: before the first)."""

    frames: dict[int, list[tuple[float, float]]] = field(default_factory=dict)  # passage -> (rms, max) per frame
    missed: dict[int, int] = field(default_factory=dict)  # passage -> frames with a true line and none seen

    def add(self, passage: int, seen: np.ndarray | None, truth: np.ndarray | None) -> None:
        """One frame: the line seen (None: none) and the true one (None: none to see)."""
        if truth is None:
            return
        errors = lateral_errors(seen, truth) if seen is not None else np.empty(0)
        if errors.size == 0:
            self.missed[passage] = self.missed.get(passage, 0) + 1
            return
        self.frames.setdefault(passage, []).append((float(np.sqrt(np.mean(errors**2))), float(errors.max())))

    @staticmethod
    def _figures(frames: list[tuple[float, float]], missed: int) -> dict[str, Any]:
        rms = [f[0] for f in frames]
        return {"frames": len(frames), "frames_missed": missed,
                "rms_mean_m": float(np.mean(rms)) if rms else None, "rms_max_m": max(rms, default=None),
                "max_m": max((f[1] for f in frames), default=None)}

    def summary(self) -> dict[str, Any]:
        passages = sorted(set(self.frames) | set(self.missed))
        return {**self._figures([f for p in passages for f in self.frames.get(p, [])], sum(self.missed.values())),
                "passages": [{"passage": p, **self._figures(self.frames.get(p, []), self.missed.get(p, 0))}
                             for p in passages]}


@dataclass(frozen=True)
class RunTotals:
    """Counts at the end of a run (from the tissue, or from the last ground-truth message)."""

    links_total: int
    links_cut: int
    links_broken: int
    links_intact: int
    muscle_damage: int
    muscle_damage_max_depth_m: float
    torque_clamps: dict[str, int]
    joint_limit_crossings: dict[str, int]


#: summary.json's ``outcome``: how the run ended.
SEPARATED = "separated"  # the supervisor ran its passages and no link is left
NOT_SEPARATED = "not separated"  # it ran its passages, and links are left
STOPPED_AT_MAX_SIM_TIME = "stopped at max_sim_time"  # run.max_sim_time came first
FAILED = "failed"  # the supervisor failed the run, or (graph) a node died or fell silent: ``failure`` says why
INTERRUPTED = "interrupted"  # (graph) Ctrl-C, SIGTERM or SIGHUP to the launcher


def run_outcome(phase: Phase, links_intact: int) -> str:
    """The outcome of a run whose supervisor's last phase is ``phase``, ``links_intact`` left."""
    if phase is Phase.FAILED:
        return FAILED
    if phase is Phase.DONE:
        return SEPARATED if links_intact == 0 else NOT_SEPARATED
    return STOPPED_AT_MAX_SIM_TIME


def make_summary(
    params: CellParams, figures: RunFigures, totals: RunTotals, phase: Phase, failure: str,
    steps: int, wall_time: float, camera_line: CameraLineFigures | None = None,
) -> dict[str, Any]:
    """The summary.json of a run (the same keys for the in-process runner and the graph) whose
    supervisor's last phase is ``phase``, with ``camera_line_error`` when the line came from the
    camera's images."""
    online = params.cutting_controller.online_correction
    sim_time = steps * params.dt
    return {
        "experiment": 2 if online else 1,
        "online_correction": online,
        "outcome": run_outcome(phase, totals.links_intact),
        "separated": totals.links_intact == 0,
        "failure": failure,
        **asdict(totals),
        "passages": figures.summary(),
        "pulling_force_target_n": params.pulling_controller.desired_force,
        **figures.steady_force(),
        "knife_min_height_m": figures.knife_min_z,
        "sim_time_s": sim_time,
        "wall_time_s": wall_time,
        "real_time_factor": sim_time / wall_time if wall_time > 0 else float("inf"),
        "steps": steps,
        **({} if camera_line is None else {"camera_line_error": camera_line.summary()}),
    }
