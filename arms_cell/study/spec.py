"""A study's SPEC file: the base parameters, the experiments, and the factors (plain YAML).

    base: [stiff.yaml]            # parameter files over the package's defaults (paths relative
                                  # to the SPEC; default none: config/cell.yaml's defaults)
    experiments: [2]              # 1 and/or 2 (default [2])
    set: {run.max_sim_time: 40}   # the same value in every run
    grid:                         # every combination of these levels
      tissue.material.young_modulus: [25000, 50000, 100000]
    cells:                        # and/or: named cells, each crossed with every grid point
      default: {}
      soft: {tissue.material.young_modulus: 25000}
    random:                       # and/or: seeded samples, each crossed with every grid point
      samples: 4
      seed: 7
      factors:
        camera.seed: {integers: [0, 999]}               # inclusive bounds
        pulling_controller.desired_force: {uniform: [60, 140]}
        tissue.material.young_modulus: {log_uniform: [2.5e4, 1e5]}
        tissue.backend: {choice: [lattice, pybullet]}
    timeout_s: 900                # wall-clock limit of one run
    nodes:                        # nodes of yours in roles of the graph (--runner graph only)
      cutting_controller: python3 my_law.py   # as `cell --node ROLE=COMMAND`; run from the SPEC's folder

Only the shape of the SPEC is checked here (:class:`StudySpecError` names the key and the
value); parameter names and values are checked by the cell's own specs when the runs are
planned (:mod:`arms_cell.study.plan`).
"""

from __future__ import annotations

import math
import random
import re
import shlex
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from arms_cell.config.cell import REPLACEABLE_ROLES
from arms_cell.config.files import parse_assignment
from arms_cell.errors import ArmsCellError

TOP_KEYS = ("base", "experiments", "set", "grid", "cells", "random", "timeout_s", "nodes")
DISTRIBUTIONS = ("integers", "uniform", "log_uniform", "choice")
#: Set by ``experiments``, so no factor may name it.
EXPERIMENT_PARAMETER = "cutting_controller.online_correction"
#: The factor that names a run's cell (``cells``).
CELL_FACTOR = "cell"


class StudySpecError(ArmsCellError, ValueError):
    """A SPEC is malformed: ``key`` (dotted, e.g. ``random.factors.camera.seed``) holds ``value``."""

    def __init__(self, source: str, key: str, value: Any, problem: str) -> None:
        self.source, self.key, self.value, self.problem = source, key, value, problem
        super().__init__(f"{source}: '{key}' = {value!r} is invalid: {problem}")


@dataclass(frozen=True)
class RandomFactor:
    """One sampled parameter: ``distribution`` over ``arguments`` (bounds, or the choices)."""

    name: str
    distribution: str
    arguments: tuple[Any, ...]

    def draw(self, rng: random.Random) -> Any:
        """One value drawn from ``rng``."""
        if self.distribution == "integers":
            return rng.randint(*self.arguments)
        if self.distribution == "uniform":
            return rng.uniform(*self.arguments)
        if self.distribution == "log_uniform":
            low, high = self.arguments
            return math.exp(rng.uniform(math.log(low), math.log(high)))
        return rng.choice(self.arguments)


@dataclass(frozen=True)
class StudySpec:
    """A parsed SPEC (see the module's docstring)."""

    source: str
    base: tuple[Path, ...] = ()
    experiments: tuple[int, ...] = (2,)
    fixed: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    cells: dict[str, dict[str, Any]] = field(default_factory=dict)  #: name -> the values that make that cell
    random_factors: tuple[RandomFactor, ...] = ()
    samples: int = 0
    seed: int = 0
    timeout_s: float = 900.0
    nodes: dict[str, str] = field(default_factory=dict)  #: role -> the command of the user's node that runs it
    directory: Path = Path(".")  #: the SPEC's folder: the graph runs' commands run there

    @property
    def factor_names(self) -> list[str]:
        """The names that vary across runs (grid first, then the cell's name, then the sampled ones)."""
        return [*self.grid, *([CELL_FACTOR] if self.cells else []), *(f.name for f in self.random_factors)]

    def draws(self) -> list[dict[str, Any]]:
        """The random samples, in order (one empty sample when nothing is sampled)."""
        if not self.random_factors:
            return [{}]
        rng = random.Random(self.seed)
        return [{f.name: f.draw(rng) for f in self.random_factors} for _ in range(self.samples)]


def _number(value: Any) -> Any:
    """A YAML word that reads as a number (``1e5``) is that number, as for ``--set``."""
    return parse_assignment(f"x={value}")[1] if isinstance(value, str) else value


def _mapping(source: str, key: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise StudySpecError(source, key, value, "expected a mapping")
    return value


def _flat_names(source: str, key: str, value: Any) -> dict[str, Any]:
    """A mapping of flat parameter names (``a.b.c: ...``) from ``key``; nesting is refused."""
    names = dict(_mapping(source, key, value))
    for name in names:
        if not isinstance(name, str) or not name:
            raise StudySpecError(source, key, name, "parameter names are flat strings (tissue.material.young_modulus)")
        if name == EXPERIMENT_PARAMETER:
            raise StudySpecError(source, f"{key}.{name}", names[name], "set by 'experiments' (1: off, 2: on)")
    return names


def _random_factor(source: str, key: str, name: str, value: Any) -> RandomFactor:
    where = f"{key}.{name}"
    body = _mapping(source, where, value)
    if len(body) != 1 or next(iter(body)) not in DISTRIBUTIONS:
        raise StudySpecError(source, where, dict(body), f"one of {{{', '.join(DISTRIBUTIONS)}: ...}}")
    distribution, arguments = next(iter(body.items()))
    if not isinstance(arguments, list) or not arguments:
        raise StudySpecError(source, f"{where}.{distribution}", arguments, "a non-empty list")
    arguments = [_number(a) for a in arguments]
    if distribution == "choice":
        return RandomFactor(name, distribution, tuple(arguments))
    kind = int if distribution == "integers" else (int, float)
    if (len(arguments) != 2 or not all(isinstance(a, kind) and not isinstance(a, bool) for a in arguments)
            or arguments[0] > arguments[1]):
        raise StudySpecError(source, f"{where}.{distribution}", arguments,
                             f"[low, high] with low <= high ({'integers' if kind is int else 'numbers'})")
    if distribution == "log_uniform" and arguments[0] <= 0:
        raise StudySpecError(source, f"{where}.{distribution}", arguments, "bounds > 0")
    return RandomFactor(name, distribution, tuple(arguments))


def _cells(source: str, value: Any) -> dict[str, dict[str, Any]]:
    """``cells``: named cells, each a mapping of flat parameter names to values."""
    cells = dict(_mapping(source, "cells", value))
    if not cells:
        raise StudySpecError(source, "cells", value, "at least one named cell (default: {} is the defaults)")
    for name in cells:
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise StudySpecError(source, "cells", name, "a cell's name is a word (letters, digits, _ . -)")
    return {name: {n: _number(v) for n, v in _flat_names(source, f"cells.{name}", body or {}).items()}
            for name, body in cells.items()}


def parse_nodes(source: str, value: Any) -> dict[str, str]:
    """``nodes``: the roles given to the user's commands (``cell --node ROLE=COMMAND``)."""
    nodes = dict(_mapping(source, "nodes", value))
    for role, command in nodes.items():
        if role not in REPLACEABLE_ROLES:
            raise StudySpecError(source, f"nodes.{role}", command, f"a role is one of {', '.join(REPLACEABLE_ROLES)}")
        try:
            words = shlex.split(command) if isinstance(command, str) else []
        except ValueError as exc:
            raise StudySpecError(source, f"nodes.{role}", command, f"not a command line ({exc})") from None
        if not words:
            raise StudySpecError(source, f"nodes.{role}", command, "a command line (e.g. python3 my_node.py)")
    return nodes


def parse_study(document: Any, source: str, directory: Path) -> StudySpec:
    """The SPEC from its YAML document; ``directory`` anchors relative base file paths and is
    where the graph runs' ``nodes`` commands run."""
    document = _mapping(source, "(top level)", document if document is not None else {})
    unknown = [key for key in document if key not in TOP_KEYS]
    if unknown:
        raise StudySpecError(source, str(unknown[0]), document[unknown[0]], f"a SPEC key is one of {', '.join(TOP_KEYS)}")
    base = document.get("base", [])
    base = [base] if isinstance(base, str) else base
    if not isinstance(base, list) or not all(isinstance(b, str) for b in base):
        raise StudySpecError(source, "base", base, "a parameter file or a list of them")
    files = tuple(Path(b) if Path(b).is_absolute() else directory / b for b in base)
    for given, path in zip(base, files):
        if not path.is_file():
            raise StudySpecError(source, "base", given, f"no such parameter file ({path})")
    experiments = document.get("experiments", [2])
    experiments = [experiments] if isinstance(experiments, int) else experiments
    if (not isinstance(experiments, list) or not experiments or any(e not in (1, 2) or isinstance(e, bool)
                                                                   for e in experiments)
            or len(set(experiments)) != len(experiments)):
        raise StudySpecError(source, "experiments", experiments, "a list of distinct experiments, 1 and/or 2")
    fixed = {name: _number(v) for name, v in _flat_names(source, "set", document.get("set", {})).items()}
    grid: dict[str, tuple[Any, ...]] = {}
    for name, levels in _flat_names(source, "grid", document.get("grid", {})).items():
        if not isinstance(levels, list) or not levels:
            raise StudySpecError(source, f"grid.{name}", levels, "a non-empty list of levels")
        levels = [_number(level) for level in levels]
        if any(levels.count(level) > 1 for level in levels):
            raise StudySpecError(source, f"grid.{name}", levels, "distinct levels")
        grid[name] = tuple(levels)
    factors: tuple[RandomFactor, ...] = ()
    samples = seed = 0
    if "random" in document:
        block = _mapping(source, "random", document["random"])
        extra = [key for key in block if key not in ("samples", "seed", "factors")]
        if extra:
            raise StudySpecError(source, f"random.{extra[0]}", block[extra[0]], "random has samples, seed, factors")
        samples, seed = block.get("samples"), block.get("seed", 0)
        if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
            raise StudySpecError(source, "random.samples", samples, "an integer >= 1")
        if not isinstance(seed, int) or isinstance(seed, bool):
            raise StudySpecError(source, "random.seed", seed, "an integer")
        named = _flat_names(source, "random.factors", block.get("factors"))
        if not named:
            raise StudySpecError(source, "random.factors", named, "at least one sampled parameter")
        factors = tuple(_random_factor(source, "random.factors", n, v) for n, v in named.items())
    cells = _cells(source, document["cells"]) if "cells" in document else {}
    for cell, body in cells.items():
        for name in body:
            if name in grid or name in fixed:
                raise StudySpecError(source, f"cells.{cell}.{name}", body[name],
                                     "a parameter is either set, on the grid or given by the cells")
    for name in [*grid, *(f.name for f in factors)]:
        if name in fixed:
            raise StudySpecError(source, f"set.{name}", fixed[name], "a parameter is either set or a factor")
    for factor in factors:
        if factor.name in grid or any(factor.name in body for body in cells.values()):
            raise StudySpecError(source, f"random.factors.{factor.name}", factor.distribution,
                                 "a parameter is either on the grid, given by the cells or sampled")
    timeout = _number(document.get("timeout_s", 900.0))
    if not isinstance(timeout, (int, float)) or isinstance(timeout, bool) or not timeout > 0:
        raise StudySpecError(source, "timeout_s", timeout, "a wall-clock time > 0 s")
    return StudySpec(source, files, tuple(experiments), fixed, grid, cells, factors, samples, seed, float(timeout),
                     parse_nodes(source, document.get("nodes", {})), directory.resolve())


def load_study(path: str | Path) -> StudySpec:
    """The SPEC in file ``path``."""
    path = Path(path)
    if not path.is_file():
        raise StudySpecError(str(path), "(file)", str(path), "no such SPEC file")
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise StudySpecError(str(path), "(file)", str(path), f"not valid YAML: {exc}") from None
    return parse_study(document, str(path), path.parent)
