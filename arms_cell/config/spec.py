"""Parameters declared once: a spec per value, typed groups built from the specs.

A :class:`ParamSpec` is one parameter: its dotted ROS name, default, allowed values and
meaning (with its unit). A parameter *group* is a frozen dataclass whose fields are declared
with :func:`param` (a spec without its prefix) or :func:`nested` (a sub-group); the group's
specs, its typed construction from flat ROS values and its cross-field checks all come from
that one declaration, in the manner of generate_parameter_library::

    @dataclass(frozen=True)
    class CameraConfig(ParamGroup):
        rate_hz: float = param(30.0, "image rate, Hz", 0.1, 1000.0)

    CameraConfig.specs("camera")                     # [ParamSpec("camera.rate_hz", ...)]
    CameraConfig.from_values({"camera.rate_hz": 60}, "camera", "my.yaml").rate_hz   # 60.0

Every value goes through :meth:`ParamSpec.validate`, and every failure is a
:class:`~arms_cell.errors.ConfigError` naming the parameter, the value, what is allowed and
the file it came from.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

from arms_cell.errors import ConfigError

G = TypeVar("G", bound="ParamGroup")

_SPEC = "arms_cell.spec"
_GROUP = "arms_cell.group"


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: its dotted name, default value, allowed range and meaning.

    ``default`` fixes the type: bool, int, float, str, or a list of floats/ints/strings.
    ``low``/``high`` bound numbers (and every element of a numeric list), inclusive.
    ``length`` fixes the length of a list; ``choices`` lists the allowed values (of each
    element, for a list).
    """

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    length: int | None = None
    choices: tuple[Any, ...] | None = None

    def allowed(self) -> str:
        """A human-readable description of the allowed values."""
        parts = [type_name(self.default)]
        if self.length is not None:
            parts.append(f"of length {self.length}")
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            parts.append(f"in [{lo}, {hi}]")
        if self.choices is not None:
            parts.append(f"one of {list(self.choices)}")
        return " ".join(parts)

    def validate(self, value: Any, source: str | None = None) -> Any:
        """``value`` converted to the spec's type (a list for a list), or ConfigError."""

        def fail() -> ConfigError:
            return ConfigError(self.name, value, self.allowed(), source)

        if isinstance(self.default, list):
            if not isinstance(value, (list, tuple)):
                raise fail()
            if self.length is not None and len(value) != self.length:
                raise fail()
            element = self.default[0] if self.default else 0.0
            return [self._scalar(v, element, fail) for v in value]
        return self._scalar(value, self.default, fail)

    def with_name(self, name: str, default: Any = dataclasses.MISSING) -> ParamSpec:
        """The same spec under another name (and default)."""
        return dataclasses.replace(self, name=name, default=self.default if default is dataclasses.MISSING
                                   else default)

    def _scalar(self, value: Any, like: Any, fail: Any) -> Any:
        if isinstance(like, bool):
            if not isinstance(value, bool):
                raise fail()
            result: Any = value
        elif isinstance(like, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise fail()
            result = value
        elif isinstance(like, float):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise fail()
            result = float(value)
            if not math.isfinite(result):
                raise fail()
        elif isinstance(like, str):
            if not isinstance(value, str):
                raise fail()
            result = value
        else:  # pragma: no cover - specs are written in code
            raise TypeError(f"unsupported parameter type for {self.name}: {type(like)}")
        if self.low is not None and result < self.low:
            raise fail()
        if self.high is not None and result > self.high:
            raise fail()
        if self.choices is not None and result not in self.choices:
            raise fail()
        return result


def type_name(default: Any) -> str:
    """"number", "list of integer", ... for a default value."""
    if isinstance(default, list):
        inner = type_name(default[0]) if default else "number"
        return f"list of {inner}"
    return {bool: "bool", int: "integer", float: "number", str: "string"}[type(default)]


def param(default: Any, description: str, low: float | None = None, high: float | None = None,
          length: int | None = None, choices: tuple[Any, ...] | None = None) -> Any:
    """A field of a :class:`ParamGroup`: its default, meaning (with unit) and allowed values.

    A list default is stored as a tuple on the (frozen) group and given as a list to ROS.
    """
    spec = ParamSpec("", default, description, low, high, length, choices)
    if isinstance(default, list):
        return dataclasses.field(default=tuple(default), metadata={_SPEC: spec})
    return dataclasses.field(default=default, metadata={_SPEC: spec})


def nested(group: type[ParamGroup], **defaults: Any) -> Any:
    """A field holding the sub-group ``group`` (parameters ``<prefix>.<field>.<name>``), with
    some of its defaults replaced (e.g. the pulling arm's URDF)."""
    return dataclasses.field(default_factory=lambda: group.from_values({}, defaults=defaults),
                             metadata={_GROUP: (group, defaults)})


class ParamGroup:
    """Base of the typed parameter groups (frozen dataclasses of :func:`param` fields).

    Every construction validates: each field against its spec (an int given for a number
    becomes a float, a list a tuple), then :meth:`check` for rules that involve several
    fields. A bad value raises ConfigError naming the field (and, through
    :meth:`from_values`, the full parameter name and the file).
    """

    __dataclass_fields__: ClassVar[dict[str, dataclasses.Field]]

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if _SPEC in f.metadata:
                value = f.metadata[_SPEC].with_name(f.name).validate(getattr(self, f.name))
                object.__setattr__(self, f.name, tuple(value) if isinstance(value, list) else value)
        self.check()

    def check(self) -> None:
        """Rules involving several fields; raise ConfigError with the field's name (relative
        to the group: the prefix and the file are added by :meth:`from_values`)."""

    @classmethod
    def specs(cls, prefix: str, defaults: Mapping[str, Any] | None = None) -> list[ParamSpec]:
        """The group's specs with full names ``<prefix>.<field>`` (sub-groups expanded; no prefix:
        the field names)."""
        defaults = defaults or {}
        result: list[ParamSpec] = []
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            name = f"{prefix}.{f.name}" if prefix else f.name
            if _SPEC in f.metadata:
                result.append(f.metadata[_SPEC].with_name(name, defaults.get(f.name, dataclasses.MISSING)))
            elif _GROUP in f.metadata:
                group, own = f.metadata[_GROUP]
                result.extend(group.specs(name, {**own, **defaults.get(f.name, {})}))
        return result

    @classmethod
    def from_values(cls: type[G], values: Mapping[str, Any], prefix: str = "", source: str | None = None,
                    defaults: Mapping[str, Any] | None = None) -> G:
        """The group from flat ROS values (``<prefix>.<field>``; missing ones take their
        defaults, other names are ignored), validated; ConfigError names what is wrong."""
        defaults = defaults or {}
        kwargs: dict[str, Any] = {}
        for f in dataclasses.fields(cls):  # type: ignore[arg-type]
            name = f"{prefix}.{f.name}" if prefix else f.name
            if _SPEC in f.metadata:
                kwargs[f.name] = values.get(name, defaults.get(f.name, f.metadata[_SPEC].default))
            elif _GROUP in f.metadata:
                group, own = f.metadata[_GROUP]
                kwargs[f.name] = group.from_values(values, name, source, {**own, **defaults.get(f.name, {})})
        try:
            return cls(**kwargs)
        except ConfigError as error:
            full = f"{prefix}.{error.name}" if prefix else error.name
            raise ConfigError(full, error.value, error.allowed, source) from None

    def values(self, prefix: str = "") -> dict[str, Any]:
        """Flat ROS values ``{<prefix>.<field>: value}`` (lists as lists): from_values' inverse."""
        flat: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            name = f"{prefix}.{f.name}" if prefix else f.name
            value = getattr(self, f.name)
            if isinstance(value, ParamGroup):
                flat.update(value.values(name))
            else:
                flat[name] = list(value) if isinstance(value, tuple) else value
        return flat
