"""The bag of an in-process run: what the graph's nodes publish, written as the graph's recorder
writes it, so that ``report`` and the viewers read an ``experiment`` run as they read a ``cell`` run.

:class:`InProcessBag` observes an :class:`~arms_cell.cell.runner.InProcessCell` (its
``observer``). At each state it builds the messages of :mod:`arms_cell.nodes.publications` (the
sim's, the vision's, each arm's command, the cutting controller's and the supervisor's) from the
runner's values, turns them into CDR bytes with :func:`arms_cell.bag.cdr.serialize` (no ROS
graph, no rclpy) and writes those on the recorder's topics (``recorder.topics``) with the
recorder's offered QoS, compression and chunking and the run's parameter file in the bag's
metadata. The time axis is the recorder's: a message that starts with a stamp is logged at its
stamp; the others (/tf, /tf_static, the robot descriptions) at the sim time of the state they answer, which the graph's recorder reads from
/clock on reception (there, up to ``sim.clock_period`` earlier).

Compared with the graph's bag of the same run, this one lacks the answers to the state the run
ends at (the graph's controllers, supervisor and vision answer it before the sim ends the run:
the last message on each command topic and on /supervisor/segment, and any message of the
cutting controller, the supervisor or the vision stamped then), and its /sim/status reports
this process's real-time factor and no rejected command.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable
from pathlib import Path

from arms_cell.bag import BagWriter
from arms_cell.bag.cdr import leading_stamp_ns, leads_with_time, serialize
from arms_cell.cell.periods import Period
from arms_cell.cell.runner import InProcessCell
from arms_cell.config.recorder import PARAMS_KEY
from arms_cell.interfaces import topics
from arms_cell.interfaces.stamps import ns_of_step
from arms_cell.nodes import convert
from arms_cell.nodes.publications import (CuttingPublications, Publication, SimPublications,
                                          SupervisorPublications, effort_command, guide_line, sim_status)
from arms_cell.nodes.recorder import offered_qos


class InProcessBag:
    """Writes the bag of ``cell``'s run into ``directory`` (created; an old bag there is an
    error), with the parameter file ``params_file`` in its metadata; :meth:`close` ends it."""

    def __init__(self, directory: str | os.PathLike[str], cell: InProcessCell, params_file: Path) -> None:
        params = cell.params
        recorder = params.recorder
        self.dt, self.scene = cell.dt, cell.scene
        self.writer = BagWriter(directory, compression=recorder.compression, chunk_size=recorder.chunk_size,
                                flush_period_s=recorder.flush_period,
                                custom_data={PARAMS_KEY: Path(params_file).read_text()})
        self.recorded = set(recorder.topics)
        for name in dict.fromkeys(recorder.topics):
            self.writer.add_topic(name, topics.TOPIC_TYPES[name], offered_qos(name))
        self.sim = SimPublications(params, cell.scene)
        self.cutting = CuttingPublications(self.dt)
        self.supervisor = SupervisorPublications(self.dt)
        self.wall_start = time.monotonic()
        self.write(self.sim.fixed(), 0)

    def period(self, cell: InProcessCell, period: Period) -> None:
        """The messages of the state of ``period.step`` and of every node's answer to it."""
        k, scene = period.step, self.scene
        now = ns_of_step(k, self.dt)
        frame = period.frame
        self.write(self.sim.state(scene, lambda: frame.images, self.status), now)
        if frame is not None:
            self.write(guide_line(k, self.dt, frame.line), now)
        stamp = convert.stamp_of_step(k, self.dt)
        self.write([(topics.ARM_COMMANDS[arm].name, effort_command(stamp, torque))
                    for arm, torque in period.torques.items()], now)
        self.write(self.cutting.answer(k, period.cutting, period.decision), now)
        self.write(self.supervisor.decision(k, cell.supervisor, scene.tissue.n_intact), now)

    def close(self) -> None:
        """The state the run ended at and the sim's "run ended" status; then the bag is closed."""
        scene = self.scene
        now = ns_of_step(scene.step_index, self.dt)
        try:
            self.write(self.sim.state(scene, scene.render_camera, self.status), now)
            stamp = convert.stamp_of_step(scene.step_index, self.dt)
            self.write([(topics.SIM_STATUS.name, self.status(stamp, topics.RUN_ENDED))], now)
        finally:
            self.writer.close()

    def status(self, stamp, message: str = "running") -> object:
        """/sim/status, with the real-time factor of this process since the first state."""
        return sim_status(self.scene, stamp, 0, time.monotonic() - self.wall_start, message)

    def write(self, messages: Iterable[Publication], now_ns: int) -> None:
        """Serialize and write each message on a recorded topic, logged as the recorder logs it."""
        for name, message in messages:
            if name not in self.recorded:
                continue
            data = serialize(message)
            self.writer.write(name, data, leading_stamp_ns(data) if leads_with_time(type(message)) else now_ns)
