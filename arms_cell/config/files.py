"""ROS 2 parameter files: reading them, layering them, and ``--set name=value``.

Parameter files use the ROS 2 layout::

    node_name:            # or "/**" for every node
      ros__parameters:
        group:
          key: value      # the parameter "group.key"

A cell's parameters are its specs' defaults, overlaid by each parameter file in turn and then
by each ``--set``: a layer changes only the names it gives.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from arms_cell.errors import ConfigError, ModelFileError

WILDCARD_NODE = "/**"
#: Parameters every ROS node has; a cell's parameter file may set them, the cell ignores them.
NODE_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})
#: At most this many names in the "did you mean" of an unknown parameter name.
SUGGESTIONS = 3


def suggested_names(name: str, known: Iterable[str]) -> list[str]:
    """The known names ``name`` was probably meant to be, closest first: those with its last
    part (``cut_speed`` -> ``supervisor.cut_speed``), else those spelt nearly as it is."""
    known = list(known)
    leaf = name.rsplit(".", 1)[-1]
    same_leaf = [k for k in known if k.rsplit(".", 1)[-1] == leaf]
    if same_leaf:
        return difflib.get_close_matches(name, same_leaf, n=SUGGESTIONS, cutoff=0.0)
    return difflib.get_close_matches(name, known, n=SUGGESTIONS, cutoff=0.8)


def unknown_name(name: str, known: Iterable[str]) -> str:
    """What a :class:`ConfigError` says is allowed instead of the unknown parameter ``name``:
    a known name, with the likely ones (``did you mean ...``) where there are any."""
    allowed = "a known parameter name (see README, 'Parameters')"
    suggested = [f"'{k}'" for k in suggested_names(name, known)]
    if not suggested:
        return allowed
    listed = suggested[0] if len(suggested) == 1 else ", ".join(suggested[:-1]) + " or " + suggested[-1]
    return f"{allowed}; did you mean {listed}?"


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{'a': {'b': 1}}`` -> ``{'a.b': 1}`` (the ROS 2 convention for nested parameters)."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """``{'a.b': 1}`` -> ``{'a': {'b': 1}}``: :func:`flatten`'s inverse."""
    tree: dict[str, Any] = {}
    for name, value in flat.items():
        *groups, key = name.split(".")
        node = tree
        for group in groups:
            node = node.setdefault(group, {})
        node[key] = value
    return tree


def read_parameter_file(path: str | Path, node_name: str) -> dict[str, Any]:
    """Flat parameters for ``node_name`` from a ROS 2 parameter file.

    Values under ``/**`` apply to every node; values under the node's own name override them.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(str(path), "parameter file not found")
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ModelFileError(str(path), f"not valid YAML: {exc}") from exc
    if not isinstance(document, Mapping):
        raise ModelFileError(str(path), "expected a mapping of node names to 'ros__parameters'")
    merged: dict[str, Any] = {}
    for key in (WILDCARD_NODE, node_name):
        section = document.get(key)
        if section is None:
            continue
        if not isinstance(section, Mapping) or "ros__parameters" not in section:
            raise ModelFileError(str(path), f"section '{key}' has no 'ros__parameters' mapping")
        merged.update(flatten(section["ros__parameters"] or {}))
    return merged


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"tissue.material.young_modulus=1e5"`` -> (name, 100000.0).

    The value is read as YAML (``true``, ``[0, 1, 0]``, ``lattice``), and a word that reads
    as a number (``1e5``, which YAML 1.1 leaves a string) is that number.
    """
    name, sep, raw = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ConfigError(text, text, "an assignment name=value (e.g. pulling_controller.desired_force=60)",
                          "--set")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        value = raw
    if isinstance(value, str):
        for number in (int, float):
            try:
                return name, number(value)
            except ValueError:
                pass
    return name, value


def layered_values(files: Iterable[str | Path], assignments: Iterable[str], node_name: str,
                   known: Iterable[str]) -> tuple[dict[str, Any], dict[str, str]]:
    """The values set by parameter files (in order) and then by ``--set`` assignments.

    Returns the values by name and, for each, where it was set (a file, or ``--set``), so an
    error can name it. A name not in ``known`` is refused (a typo must not fall back to a
    default); the ROS parameters every node has (:data:`NODE_PARAMETERS`) are skipped.
    """
    known = set(known)
    values: dict[str, Any] = {}
    origin: dict[str, str] = {}
    layers = [(str(path), read_parameter_file(path, node_name)) for path in files]
    layers.append(("--set", dict(parse_assignment(text) for text in assignments)))
    for source, layer in layers:
        for name, value in layer.items():
            if name in NODE_PARAMETERS:
                continue
            if name not in known:
                raise ConfigError(name, value, unknown_name(name, known), source)
            values[name] = value
            origin[name] = source
    return values, origin


def write_parameter_file(path: str | Path, values: Mapping[str, Any], header: str = "") -> Path:
    """A ROS 2 parameter file giving ``values`` (flat names) to every node (``/**``)."""
    path = Path(path)
    document = {WILDCARD_NODE: {"ros__parameters": unflatten(values)}}
    path.write_text(header + yaml.safe_dump(document, sort_keys=False))
    return path
