"""The launcher's own node: listens to the supervisor and the sim."""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from arms_cell.interfaces import topics
from arms_cell.nodes.callbacks import run_ready_callbacks
from arms_cell.nodes.lifeline import LAUNCHER_NODE
from arms_cell.nodes.qos import qos_of


class Monitor(Node):
    def __init__(self, progress: Any, context: Context | None = None) -> None:
        super().__init__(LAUNCHER_NODE, context=context)
        self.progress = progress
        self.create_subscription(DiagnosticArray, topics.SUPERVISOR_STATE.name, self.on_supervisor,
                                 qos_of(topics.SUPERVISOR_STATE.name))
        self.create_subscription(DiagnosticArray, topics.SIM_STATUS.name, self.on_sim, qos_of(topics.SIM_STATUS.name))
        self._hearing = SingleThreadedExecutor(context=self.context)  # held here: a node holds its executor weakly
        self._hearing.add_node(self)

    def hear(self, first_wait: float) -> int:
        """Take every message that has come, waiting up to ``first_wait`` s for the first; how many."""
        return run_ready_callbacks(self._hearing, first_wait)

    def destroy_node(self) -> None:
        self._hearing.remove_node(self)
        super().destroy_node()

    @staticmethod
    def _values(msg: DiagnosticArray) -> dict[str, str]:
        return {kv.key: kv.value for kv in msg.status[0].values} if msg.status else {}

    def on_supervisor(self, msg: DiagnosticArray) -> None:
        values = self._values(msg)
        self.progress.phase = values.get("phase", self.progress.phase)
        self.progress.passage = values.get("passage", self.progress.passage)
        self.progress.failure = values.get("failure", "")

    def on_sim(self, msg: DiagnosticArray) -> None:
        values = self._values(msg)
        message = msg.status[0].message if msg.status else ""
        self.progress.sim_ended = message == topics.RUN_ENDED
        self.progress.holding = message in topics.HOLDING
        self.progress.sim_heard_at = time.monotonic()
        if self.progress.holding:
            self.progress.held_step = int(values["step"])
        self.progress.links_intact = values.get("links_intact", "?")
        self.progress.sim_time = values.get("sim_time_s", "0")
        self.progress.rtf = values.get("real_time_factor", "?")

    def cell_nodes_seen(self, names: Iterable[str], wait: float) -> list[str]:
        """The nodes of ``names`` the graph shows within ``wait`` s (another cell's, before this
        one starts its own)."""
        names, deadline = set(names), time.monotonic() + wait
        while True:
            seen = sorted(names & set(self.get_node_names()))
            if seen or time.monotonic() >= deadline:
                return seen
            time.sleep(0.05)
