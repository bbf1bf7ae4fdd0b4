"""CDR bytes of ROS 2 messages without ROS: what a ``raw=True`` subscription hands the recorder.

:func:`serialize` writes a message built with the rosidl-generated Python classes (any object
whose class has ``get_fields_and_field_types()``, as ``sensor_msgs.msg.JointState`` has; this
module imports no ROS package) as ROS 2's default RMW does. A sequence of flat messages (Point,
ColorRGBA: fields of one primitive type) may be held as an (N, fields) numpy array of that type
instead of N message objects (rclpy cannot publish such a message; its bytes can be): plain CDR (XCDR1), little endian,
after the 4-byte encapsulation header ``00 01 00 00``; each primitive aligned to its size (at
most 8) from the end of the header, strings as a uint32 length counting a closing NUL, the
characters and the NUL, sequences as a uint32 count and their elements, fixed arrays as their
elements alone, padding bytes zero. The bytes are exact: Fast DDS's transport may add up to
three zero bytes after a payload that fits one datagram (so that its length is a multiple of
4), which CDR readers ignore; :func:`serialize` adds none.

:func:`leading_stamp_ns` reads the time a message starts with (its header's stamp, or the
time itself for ``rosgraph_msgs/Clock``) from such bytes, for the bag's time axis.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Callable
from functools import lru_cache
from operator import attrgetter
from typing import Any

import numpy as np

ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR, little endian, no options
NS_PER_S = 1_000_000_000

#: IDL name -> (struct format, numpy dtype) of each primitive type a message may hold.
_PRIMITIVES: dict[str, tuple[str, str]] = {
    "boolean": ("?", "?"), "octet": ("B", "u1"), "uint8": ("B", "u1"), "int8": ("b", "i1"),
    "char": ("B", "u1"), "uint16": ("H", "<u2"), "int16": ("h", "<i2"), "uint32": ("I", "<u4"),
    "int32": ("i", "<i4"), "uint64": ("Q", "<u8"), "int64": ("q", "<i8"), "float": ("f", "<f4"),
    "double": ("d", "<f8"),
}
_BYTE_TYPES = frozenset({"boolean", "octet", "char"})  # held as bool or bytes, not numbers
_STRING = re.compile(r"string(<=\d+)?")
_SEQUENCE = re.compile(r"sequence<(.+?)(, ?\d+)?>")
_ARRAY = re.compile(r"(.+)\[(\d+)\]")
_UINT32 = struct.Struct("<I")
_TIME_TYPES = ("std_msgs/Header", "builtin_interfaces/Time")
_STAMP = {0: struct.Struct(">iI"), 1: struct.Struct("<iI")}  # by the encapsulation's byte 1

Writer = Callable[[Any, bytearray], None]


def serialize(message: Any) -> bytes:
    """The CDR bytes of ``message`` (a rosidl Python message), encapsulation header included.

    Raises:
        TypeError: a field's type is not one CDR writes here (wstring).
    """
    buffer = bytearray()
    _writer(type(message))(message, buffer)
    return ENCAPSULATION + buffer


def leads_with_time(message_class: type) -> bool:
    """Whether the CDR bytes of ``message_class`` start with a time (its first field a
    ``std_msgs/Header`` or a ``builtin_interfaces/Time``)."""
    first_type = next(iter(message_class.get_fields_and_field_types().values()))
    return first_type in _TIME_TYPES


def leading_stamp_ns(data: bytes | memoryview) -> int:
    """The time (ns) at the start of CDR bytes whose message :func:`leads_with_time`."""
    sec, nanosec = _STAMP[data[1]].unpack_from(data, len(ENCAPSULATION))
    return sec * NS_PER_S + nanosec


def _align(buffer: bytearray, size: int) -> None:
    buffer.extend(bytes(-len(buffer) % size))


@lru_cache(maxsize=None)
def _writer(message_class: type) -> Writer:
    """The writer of one message class: one writer per field, in declaration order."""
    fields = [(name, _field_writer(kind)) for name, kind in message_class.get_fields_and_field_types().items()]
    if not fields:  # rosidl gives an empty message one uint8 member
        return lambda message, buffer: buffer.append(0)

    def write(message: Any, buffer: bytearray) -> None:
        for name, field in fields:
            field(getattr(message, name), buffer)

    return write


def _field_writer(kind: str) -> Writer:
    """The writer of a field's value of IDL type ``kind`` (as ``get_fields_and_field_types`` names it)."""
    if kind in _PRIMITIVES:
        return _primitive_writer(kind)
    if _STRING.fullmatch(kind):
        return _write_string
    if match := _SEQUENCE.fullmatch(kind):
        return _sequence_writer(match.group(1), counted=True)
    if match := _ARRAY.fullmatch(kind):
        return _sequence_writer(match.group(1), counted=False)
    if "/" in kind:
        return _nested_writer()
    raise TypeError(f"CDR of field type '{kind}' is not supported")


def _primitive_writer(kind: str) -> Writer:
    packer = struct.Struct("<" + _PRIMITIVES[kind][0])
    size, pack = packer.size, packer.pack

    def write(value: Any, buffer: bytearray) -> None:
        if isinstance(value, bytes):  # octet and char fields hold one byte
            value = value[0]
        _align(buffer, size)
        buffer += pack(value)

    return write


def _write_string(value: str, buffer: bytearray) -> None:
    encoded = value.encode()
    _align(buffer, 4)
    buffer += _UINT32.pack(len(encoded) + 1)
    buffer += encoded
    buffer.append(0)


def _sequence_writer(element: str, counted: bool) -> Writer:
    """Sequences (a uint32 count first) and fixed arrays of primitives, strings or messages."""
    if element in _PRIMITIVES:
        dtype = np.dtype(_PRIMITIVES[element][1])

        def write_items(values: Any, buffer: bytearray) -> None:
            data = values if isinstance(values, bytes) else np.asarray(values, dtype=dtype).tobytes()
            if data:
                _align(buffer, dtype.itemsize)
            buffer += data
    elif "/" in element:
        def write_items(values: Any, buffer: bytearray) -> None:
            if isinstance(values, np.ndarray):  # flat messages as (N, fields) rows of their primitive type
                if values.size:
                    _align(buffer, values.dtype.itemsize)
                    buffer += np.ascontiguousarray(values, dtype=values.dtype.newbyteorder("<")).tobytes()
                return
            if not values:
                return
            flat = _flat_layout(type(values[0]))
            if flat is None:
                write = _writer(type(values[0]))
                for value in values:
                    write(value, buffer)
                return
            fields, dtype = flat  # e.g. geometry_msgs/Point: the whole sequence as one array
            _align(buffer, dtype.itemsize)
            buffer += np.array([fields(value) for value in values], dtype=dtype).tobytes()
    else:
        item = _field_writer(element)

        def write_items(values: Any, buffer: bytearray) -> None:
            for value in values:
                item(value, buffer)

    if not counted:
        return write_items

    def write(values: Any, buffer: bytearray) -> None:
        _align(buffer, 4)
        buffer += _UINT32.pack(len(values))
        write_items(values, buffer)

    return write


@lru_cache(maxsize=None)
def _flat_layout(message_class: type) -> tuple[Callable[[Any], tuple], np.dtype] | None:
    """For a message of two or more fields of one numeric type (Point, Quaternion, ColorRGBA),
    the getter of its values and their dtype: a sequence of them is one array in CDR (the
    elements are multiples of the alignment). None for any other message."""
    kinds = set(message_class.get_fields_and_field_types().values())
    names = list(message_class.get_fields_and_field_types())
    if len(names) < 2 or len(kinds) != 1 or (kind := kinds.pop()) not in _PRIMITIVES or kind in _BYTE_TYPES:
        return None
    return attrgetter(*names), np.dtype(_PRIMITIVES[kind][1])


def _nested_writer() -> Writer:
    """A field holding a message: written by its own class's writer."""
    return lambda value, buffer: _writer(type(value))(value, buffer)
