"""The runs of a study: every experiment × grid point × named cell × random sample, each
validated by the cell's own specs and keyed by a hash of its fully resolved parameters."""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from arms_cell.config.cell import CELL_NODES, SPECS_BY_NAME, cell_params
from arms_cell.config.files import layered_values
from arms_cell.study.spec import CELL_FACTOR, EXPERIMENT_PARAMETER, StudySpec, StudySpecError

RUNNERS = ("process", "graph")
KEY_LENGTH = 16  # hex digits of the SHA-256 kept in a run's key


@dataclass(frozen=True)
class RunPlan:
    """One run: its place in the study, its key, what varies, every parameter's value, and the
    roles the user's nodes take (graph runs, run from ``directory``: the SPEC's folder)."""

    index: int
    key: str
    experiment: int
    runner: str
    factors: dict[str, Any]
    values: dict[str, Any]
    nodes: dict[str, str] = field(default_factory=dict)
    directory: Path = Path(".")


def run_key(values: dict[str, Any], experiment: int, runner: str, nodes: Mapping[str, str] | None = None) -> str:
    """The run's identity: a hash of its resolved parameters, experiment, runner and the user's
    nodes (a run with none keeps the key it had before nodes could be given)."""
    identity: dict[str, Any] = {"values": values, "experiment": experiment, "runner": runner}
    if nodes:
        identity["nodes"] = dict(nodes)
    canonical = json.dumps(identity, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:KEY_LENGTH]


def plan_runs(spec: StudySpec, runner: str = "process") -> list[RunPlan]:
    """Every run of ``spec``, in order, duplicates (same key) once.

    Each run's values are the package's defaults, then the base files, then ``set``, the
    grid point, the named cell and the sample, then the experiment; a bad name or value raises the cell's own
    ConfigError (its source says which part of the SPEC gave it) before anything runs. The
    user's ``nodes`` exist only in the graph: with another runner StudySpecError.
    """
    if runner not in RUNNERS:
        raise ValueError(f"runner {runner!r} is not one of {RUNNERS}")
    if spec.nodes and runner != "graph":
        raise StudySpecError(spec.source, "nodes", spec.nodes,
                             f"a node of yours runs only in the node graph: --runner graph, not {runner}")
    base, origin = layered_values(spec.base, [], "cell", SPECS_BY_NAME, CELL_NODES)
    points = [dict(zip(spec.grid, levels)) for levels in itertools.product(*spec.grid.values())]
    plans: list[RunPlan] = []
    seen: set[str] = set()
    named: dict[str, str] = {}  # key -> the cell that gave it
    cells = list(spec.cells.items()) or [(None, {})]
    for experiment, point, (cell, cell_values), sample in itertools.product(spec.experiments, points, cells,
                                                                            spec.draws()):
        layers = [(f"{spec.source} set", spec.fixed), (f"{spec.source} grid", point),
                  (f"{spec.source} cells.{cell}", cell_values), (f"{spec.source} random", sample)]
        values, where = dict(base), dict(origin)
        for source, layer in layers:
            values.update(layer)
            where.update(dict.fromkeys(layer, source))
        values[EXPERIMENT_PARAMETER] = experiment == 2
        where[EXPERIMENT_PARAMETER] = f"{spec.source} experiments"
        resolved = cell_params(values, where).values()
        key = run_key(resolved, experiment, runner, spec.nodes)
        if key in seen:
            if cell is not None and named.get(key, cell) != cell:
                raise StudySpecError(spec.source, f"cells.{cell}", cell_values,
                                     f"the same cell as cells.{named[key]} (same parameters)")
            continue
        seen.add(key)
        if cell is not None:
            named[key] = cell
        factors = {"experiment": experiment} if len(spec.experiments) > 1 else {}
        factors.update(point)
        if cell is not None:
            factors[CELL_FACTOR] = cell
        factors.update(sample)
        plans.append(RunPlan(len(plans), key, experiment, runner, factors, resolved, spec.nodes, spec.directory))
    return plans
