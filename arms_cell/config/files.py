"""ROS 2 parameter files: reading them, layering them, and ``--set name=value``.

Parameter files use the ROS 2 layout::

    node_name:            # or "/**" for every node
      ros__parameters:
        group:
          key: value      # the parameter "group.key"

A cell's parameters are its specs' defaults, overlaid by each parameter file in turn and then
by each ``--set``: a layer changes only the names it gives. Within a file, the ``/**`` section
comes first, then the sections of the cell's nodes (``pulling_controller:``), then the reader's
own (``cell:``, ``experiment:``). A node's section gives that node's parameters, by their name
in the node's group (``desired_force``) or in full (``pulling_controller.desired_force``); the
cell's parameters are one set that every node shares, so such a value is the whole cell's. A
section naming no node of the cell and no reader, or a name that is not the node's, is refused.
"""

from __future__ import annotations

import difflib
from collections.abc import Collection, Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from arms_cell.errors import ConfigError, ModelFileError

WILDCARD_NODE = "/**"
#: The programs that read a cell's parameter files, each its own section (besides the nodes').
READERS = ("cell", "experiment", "model_check")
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
    merged: dict[str, Any] = {}
    for key, section in _sections(path).items():
        if key in (WILDCARD_NODE, node_name):
            merged.update(flatten(section))
    return merged


def parameter_file_layers(path: str | Path, reader: str, nodes: Collection[str],
                          known: Collection[str]) -> list[tuple[str, dict[str, Any]]]:
    """The layers of a cell's parameter file for ``reader`` (one of READERS), each with where it
    was set: ``/**``, then each section of one of the cell's ``nodes`` (its names resolved in the
    node's group), then the reader's own. ModelFileError for a section naming none of these."""
    sections = _sections(path)
    for key in sections:
        if key != WILDCARD_NODE and key not in nodes and key not in READERS:
            raise ModelFileError(str(path), f"section '{key}' names no node of the cell (nodes: "
                                            f"{', '.join(nodes)}; or '{WILDCARD_NODE}' for every node)")
    layers = [(str(path), flatten(sections[WILDCARD_NODE]))] if WILDCARD_NODE in sections else []
    for key, section in sections.items():
        if key in nodes:
            source = f"{path}, section '{key}'"
            layers.append((source, {_node_parameter(key, name, value, known, source): value
                                    for name, value in flatten(section).items()}))
    if reader in sections:
        layers.append((f"{path}, section '{reader}'", flatten(sections[reader])))
    return layers


def _node_parameter(node: str, name: str, value: Any, known: Collection[str], source: str) -> str:
    """The cell's name of parameter ``name`` in ``node``'s section: ``name`` itself if it is one
    of the node's full names, else the node's group's ``name``."""
    if name in NODE_PARAMETERS or (name in known and name.split(".", 1)[0] == node):
        return name
    if name in known:
        raise ConfigError(name, value, f"a parameter of {node} (this one is the cell's or another node's: "
                                       f"give it under '{WILDCARD_NODE}')", source)
    full = f"{node}.{name}"
    if full not in known:
        raise ConfigError(name, value, unknown_name(full, known), source)
    return full


def _sections(path: str | Path) -> dict[str, dict[str, Any]]:
    """Each section of a ROS 2 parameter file: its ``ros__parameters`` tree, by node name."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(str(path), "parameter file not found")
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ModelFileError(str(path), f"not valid YAML: {exc}") from exc
    if not isinstance(document, Mapping):
        raise ModelFileError(str(path), "expected a mapping of node names to 'ros__parameters'")
    sections = {}
    for key, section in document.items():
        if not isinstance(section, Mapping) or "ros__parameters" not in section:
            raise ModelFileError(str(path), f"section '{key}' has no 'ros__parameters' mapping")
        sections[str(key)] = section["ros__parameters"] or {}
    return sections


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
                   known: Iterable[str], nodes: Collection[str] = ()) -> tuple[dict[str, Any], dict[str, str]]:
    """The values set by parameter files (in order, each as :func:`parameter_file_layers` for
    reader ``node_name`` and the cell's ``nodes``) and then by ``--set`` assignments.

    Returns the values by name and, for each, where it was set (a file and its section, or
    ``--set``), so an error can name it. A name not in ``known`` is refused (a typo must not
    fall back to a default); the ROS parameters every node has (:data:`NODE_PARAMETERS`) are skipped.
    """
    known = set(known)
    values: dict[str, Any] = {}
    origin: dict[str, str] = {}
    layers = [layer for path in files for layer in parameter_file_layers(path, node_name, nodes, known)]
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
