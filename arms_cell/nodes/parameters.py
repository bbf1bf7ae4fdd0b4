"""Declaring a node's parameters in rclpy from the cell's specs, validated.

Every value goes through :meth:`ParamSpec.validate` and the typed groups of
:mod:`arms_cell.config`, so a bad value is reported the same way as in a parameter file read
by the in-process runner (a :class:`~arms_cell.errors.ConfigError` naming the parameter, the
value and what is allowed), and an integer given for a number (``-p gain:=2``) is accepted,
which rclpy's static typing would refuse. A value not given keeps the spec's default (the
package's config/cell.yaml), so a parameter file needs to name only what it changes.
"""

from __future__ import annotations

import array
import math
from collections.abc import Iterable
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from arms_cell.config.cell import NODE_GROUPS, CellParams, cell_params, group_specs
from arms_cell.config.spec import ParamSpec

_INT64_MIN, _INT64_MAX = -(2**63), 2**63 - 1
_ARRAY_TYPES = {
    bool: Parameter.Type.BOOL_ARRAY,
    int: Parameter.Type.INTEGER_ARRAY,
    float: Parameter.Type.DOUBLE_ARRAY,
    str: Parameter.Type.STRING_ARRAY,
}


def declare_and_validate(
    node: Node, specs: Iterable[ParamSpec], *, read_only: bool = True
) -> dict[str, Any]:
    """Declare each spec as a parameter of ``node`` and return the validated values by name.

    A value set at launch (``-p``, ``--params-file``, a launch file) overrides the default.
    Each parameter ends up statically typed (the default's type), with the spec's description,
    its allowed values as ``additional_constraints`` and, for numbers with bounds, an
    ``IntegerRange``/``FloatingPointRange``, so ``ros2 param describe`` shows them and rclpy
    refuses wrong values set later. ``read_only`` (the default) refuses any change after start,
    for nodes that read their parameters once. A list parameter whose value is empty is declared
    with its type but unset (rclpy cannot declare a typed empty list) and returned as ``[]``.

    Raises:
        ConfigError: a value has the wrong type or is not allowed.
    """
    source = f"node '{node.get_fully_qualified_name()}'"
    values: dict[str, Any] = {}
    for spec in specs:
        # Read the value with any type first, so that a wrong one reaches spec.validate (and its
        # message) instead of rclpy's type check; then declare it again, statically typed.
        given = node.declare_parameter(
            spec.name, spec.default, ParameterDescriptor(dynamic_typing=True)).value
        value = spec.validate(_plain(given), source)
        node.undeclare_parameter(spec.name)
        node.declare_parameter(
            spec.name, value if value != [] else _array_type(spec), _descriptor(spec, read_only),
            ignore_override=True)
        values[spec.name] = value
    return values


def _plain(value: Any) -> Any:
    """rclpy gives numeric lists as ``array.array``; ParamSpec expects lists."""
    return value.tolist() if isinstance(value, array.array) else value


def _array_type(spec: ParamSpec) -> Parameter.Type:
    element = spec.default[0] if spec.default else 0.0  # as ParamSpec: an empty default is float
    return _ARRAY_TYPES[type(element)]


def _descriptor(spec: ParamSpec, read_only: bool) -> ParameterDescriptor:
    descriptor = ParameterDescriptor(description=spec.description,
                                     additional_constraints=f"allowed: {spec.allowed()}",
                                     read_only=read_only)
    bounded = spec.low is not None or spec.high is not None
    # rclpy's ranges apply to scalars; the bounds of a list's elements stay in the constraints.
    if bounded and isinstance(spec.default, float):
        descriptor.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if spec.low is None else float(spec.low),
            to_value=math.inf if spec.high is None else float(spec.high),
            step=0.0)]
    elif bounded and isinstance(spec.default, int) and not isinstance(spec.default, bool):
        descriptor.integer_range = [IntegerRange(
            from_value=_INT64_MIN if spec.low is None else math.ceil(spec.low),
            to_value=_INT64_MAX if spec.high is None else math.floor(spec.high),
            step=0)]
    return descriptor


def declare_cell_parameters(node: Node, *, read_only: bool = True) -> CellParams:
    """Declare the parameter groups this node uses (:data:`~arms_cell.config.cell.NODE_GROUPS`)
    and return the cell's typed parameters (groups the node does not declare are at their
    defaults and must not be used by it).

    Raises:
        ConfigError: a value has the wrong type or is not allowed.
    """
    values = declare_and_validate(node, group_specs(NODE_GROUPS[node.get_name()]), read_only=read_only)
    source = f"node '{node.get_fully_qualified_name()}'"
    return cell_params(values, dict.fromkeys(values, source))

