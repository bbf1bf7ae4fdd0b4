"""Parameters of the simulation, its lockstep with the controllers, and the run."""

from __future__ import annotations

from dataclasses import dataclass

from arms_cell.config.spec import ParamGroup, param

#: The nodes the sim waits for before the first state (the launcher adds the recorder).
LOCKSTEP_NODES = ["cutting_controller", "pulling_controller", "supervisor", "vision"]
#: What to ``--set`` for watching a run live (docs/outputs.md): the LWR's 5 ms FRI cycle with
#: FRI's one-period command delay, at which the graph keeps up with real time on a small machine
#: and the paper's claims hold (docs/speed.md; test/test_experiment.py checks them).
LIVE_VIEWING = ("sim.control_period=0.005", "sim.command_delay=1")


@dataclass(frozen=True)
class SimParams(ParamGroup):
    """The PyBullet world and what the sim node publishes for people."""

    control_period: float = param(0.001, "control period = sim step, s: one of the LWR's FRI cycles",
                                  choices=(0.001, 0.002, 0.005, 0.01))
    command_delay: int = param(1, "periods between a state and the period that applies the command answering "
                               "it: 0 = zero-delay co-simulation, 1 = the robot under FRI (applied from the next "
                               "cycle on)", 0, 2)
    gravity: float = param(9.81, "gravity along -z for the arms, m/s^2", 0.0, 20.0)
    table_size: tuple[float, ...] = param([0.6, 0.6, 0.05], "table box (x, y, thickness), m", 0.01, 5.0, 3)
    table_center_xy: tuple[float, ...] = param([0.40, 0.20], "table centre in the world, m", -2.0, 2.0, 2)
    gui: bool = param(False, "show the PyBullet window (sim node, experiment --gui)")
    marker_period: float = param(0.1, "sim time between link markers and status, s", 0.001, 10.0)
    tf_period: float = param(0.01, "sim time between /tf messages (the arms' moving frames), s; 0: no /tf", 0.0, 10.0)
    meat_markers: bool = param(True, "publish the muscles' outer surfaces on /sim/meat_markers at the marker period")
    clock_period: float = param(0.01, "sim time between /clock messages, s (node clocks tick at this rate;"
                                " the lockstep itself runs on message stamps)", 0.0001, 1.0)


@dataclass(frozen=True)
class LockstepParams(ParamGroup):
    """How the sim node keeps (and breaks off) the lockstep with the controllers."""

    timeout: float = param(10.0, "wall-clock wait for a command before the safe stop, s", 0.05, 600.0)
    wait_for_nodes: tuple[str, ...] = param(list(LOCKSTEP_NODES),
                                            "nodes that must be up before the first state is published (the "
                                            "launcher adds the recorder, and camera_controller with vision.source "
                                            "camera)")
    start_grace: float = param(1.0, "wall-clock pause after discovery before the first state, s", 0.0, 60.0)
    start_timeout: float = param(120.0, "wall-clock limit of a node's wait for the graph (the nodes it waits for "
                                 "seen, its publishers matched, the recorder hearing every node); beyond it the "
                                 "node names what is missing and exits 3, s", 1.0, 3600.0)
    hold_damping: float = param(20.0, "rate at which the safe stop brakes every joint (q_ddot = -rate q_dot), 1/s",
                                0.0, 500.0)
    hold_time: float = param(0.5, "sim time of the safe stop before the node exits, s", 0.0, 60.0)


@dataclass(frozen=True)
class RunParams(ParamGroup):
    """When a run ends, and how its figures are taken."""

    max_sim_time: float = param(90.0, "stop the run after this much simulated time, s", 0.1, 3600.0)
    steady_speed: float = param(0.01, "the pull is steady while the pulling tool is slower than this "
                                "(and off its travel stop), m/s", 0.0, 1.0)
