"""CDR codecs derived from the rosidl definitions of the message types.

Two levels, both built from `MsgClass.SLOT_TYPES` and `get_fields_and_field_types()` (the
generated class's own definition), never from offsets written by hand:

- `encode_tree` / `decode_tree`: any message as a tree of plain values (dicts, lists, str,
  numbers), for messages of variable shape (diagnostics) and for bytes that do not fit a layout;
- `Layout`: a message of fixed shape (every string and sequence length fixed, as the contract's
  topics are) as a numpy structured dtype over the CDR bytes, so that encoding writes a few
  fields into a prebuilt buffer and decoding is one `np.frombuffer` (for one message or a whole
  recorded topic).

CDR (Fast DDS, XCDR1): a 4-byte encapsulation header (`00 01 00 00`: little endian), then the
payload; primitives aligned to their size (at most 8) from the payload's start; strings as a
uint32 length including the NUL, the bytes and the NUL; unbounded sequences as a uint32 count,
then the elements; fixed arrays as the elements alone; nested messages inline.
Pure: imports the generated message classes, never rclpy.
"""

from __future__ import annotations

import importlib
import math
import operator
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np
from numba import njit
from rosidl_parser import definition

#: rosidl basic type name -> numpy dtype character (little endian where it matters).
PRIMITIVES = {
    'boolean': '?', 'octet': 'u1', 'char': 'u1', 'uint8': 'u1', 'int8': 'i1',
    'uint16': '<u2', 'int16': '<i2', 'uint32': '<u4', 'int32': '<i4', 'uint64': '<u8',
    'int64': '<i8', 'float': '<f4', 'double': '<f8',
}
#: Encapsulation headers of plain CDR.
LITTLE_ENDIAN_HEADER = b'\x00\x01\x00\x00'
BIG_ENDIAN_HEADER = b'\x00\x00\x00\x00'
_HEADER_SIZE = 4
_COUNT = struct.Struct('<I')


class CodecError(ValueError):
    """Bytes that are not a CDR message of the expected type (short, wrong encapsulation, a
    length past the end), or values that do not fit the type."""


def message_class(type_name: str) -> Any:
    """The generated class of 'package/msg/Type'."""
    package, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


@dataclass(frozen=True)
class _Member:
    """One field of a message: name and rosidl type."""

    name: str
    type: Any


@cache
def _members(cls: Any) -> tuple[_Member, ...]:
    return tuple(_Member(name, slot) for name, slot in
                 zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES))


def _nested_class(namespaced: Any) -> Any:
    return getattr(importlib.import_module('.'.join(namespaced.namespaces)), namespaced.name)


def _is_string(slot: Any) -> bool:
    return isinstance(slot, (definition.UnboundedString, definition.BoundedString))


def _primitive(slot: Any) -> str:
    if isinstance(slot, definition.BasicType):
        if slot.typename not in PRIMITIVES:
            raise CodecError(f'basic type {slot.typename} is not supported')
        return PRIMITIVES[slot.typename]
    raise CodecError(f'type {slot!r} is not supported')


# --- encoding -----------------------------------------------------------------------------------

@dataclass
class _Leaf:
    """Where a primitive (or a run of primitives) of a message lies: dotted path, byte offset
    from the start of the CDR bytes, numpy dtype and element count (0 for a scalar)."""

    path: str
    offset: int
    dtype: str
    count: int


class _Writer:
    """Appends CDR to a bytearray; records primitive leaves and constant byte ranges."""

    def __init__(self) -> None:
        self.out = bytearray(LITTLE_ENDIAN_HEADER)
        self.leaves: list[_Leaf] = []
        self.constants: list[tuple[int, int]] = []      # string and count bytes
        self.padding: list[tuple[int, int]] = []

    def align(self, size: int) -> None:
        gap = -(len(self.out) - _HEADER_SIZE) % size
        if gap:
            self.padding.append((len(self.out), len(self.out) + gap))
            self.out.extend(b'\x00' * gap)

    def primitives(self, path: str, dtype: str, values: Any, count: int) -> None:
        item = np.dtype(dtype)
        self.align(item.itemsize)
        array = np.asarray(values)
        if dtype == 'u1' and isinstance(values, (bytes, bytearray)):
            array = np.frombuffer(values, 'u1')
        try:
            data = np.asarray(array, dtype=item).reshape(max(count, 1))
        except (TypeError, ValueError, OverflowError) as exc:
            raise CodecError(f'{path}: {exc}') from None
        self.leaves.append(_Leaf(path, len(self.out), dtype, count))
        self.out.extend(data.tobytes())

    def count(self, value: int) -> None:
        self.align(4)
        self.constants.append((len(self.out), len(self.out) + 4))
        self.out.extend(_COUNT.pack(value))

    def string(self, value: str) -> None:
        encoded = value.encode()
        self.align(4)
        start = len(self.out)
        self.out.extend(_COUNT.pack(len(encoded) + 1) + encoded + b'\x00')
        self.constants.append((start, len(self.out)))


def _field(tree: Any, name: str) -> Any:
    if isinstance(tree, dict):
        return tree.get(name)
    return getattr(tree, name)


def _encode_message(writer: _Writer, cls: Any, tree: Any, path: str) -> None:
    for member in _members(cls):
        value = _field(tree, member.name) if tree is not None else None
        _encode_value(writer, member.type, value, f'{path}{member.name}')


def _default(slot: Any) -> Any:
    if _is_string(slot):
        return ''
    if isinstance(slot, definition.NamespacedType):
        return None
    if isinstance(slot, definition.Array):
        return [0] * slot.size
    if isinstance(slot, definition.AbstractSequence):
        return []
    return 0


def _encode_value(writer: _Writer, slot: Any, value: Any, path: str) -> None:
    if value is None:
        value = _default(slot)
    if _is_string(slot):
        writer.string(str(value))
    elif isinstance(slot, definition.NamespacedType):
        _encode_message(writer, _nested_class(slot), value, f'{path}.')
    elif isinstance(slot, definition.Array):
        _encode_items(writer, slot.value_type, value, path, slot.size, fixed=True)
    elif isinstance(slot, definition.AbstractSequence):
        items = value if not isinstance(value, np.ndarray) else value.ravel()
        writer.count(len(items))
        _encode_items(writer, slot.value_type, items, path, len(items), fixed=False)
    else:
        writer.primitives(path, _primitive(slot), value, 0)


def _encode_items(writer: _Writer, value_type: Any, items: Any, path: str, size: int,
                  fixed: bool) -> None:
    if isinstance(value_type, definition.BasicType):
        if fixed and len(items) != size:
            raise CodecError(f'{path}: {len(items)} values, the type has {size}')
        if size:
            writer.primitives(path, _primitive(value_type), items, size)
        return
    for index, item in enumerate(items):
        _encode_value(writer, value_type, item, f'{path}.{index}')


def _encode_whole(cls: Any, tree: Any) -> _Writer:
    """A writer holding the whole message, as `serialize_message` makes it (Fast DDS then pads
    the length to a multiple of 4 on the wire)."""
    writer = _Writer()
    _encode_message(writer, cls, tree, '')
    return writer


def encode_tree(cls: Any, tree: Any) -> bytes:
    """CDR bytes of the message `tree` of class `cls` (nested dicts or message objects; missing
    fields take their defaults); padding is zeros."""
    return bytes(_encode_whole(cls, tree).out)


def padding_ranges(cls: Any, tree: Any) -> list[tuple[int, int]]:
    """The byte ranges of alignment padding in the CDR of `tree`: CDR leaves their content open
    (Fast DDS leaves them uninitialised), so two encoders agree on every byte but these."""
    return _encode_whole(cls, tree).padding


# --- decoding -----------------------------------------------------------------------------------

class _Reader:
    """Reads CDR of either byte order, checking every length against the end."""

    def __init__(self, data: bytes | memoryview) -> None:
        data = bytes(data)
        if len(data) < _HEADER_SIZE:
            raise CodecError(f'{len(data)} bytes: shorter than the CDR encapsulation header')
        if data[:2] not in (LITTLE_ENDIAN_HEADER[:2], BIG_ENDIAN_HEADER[:2]):
            raise CodecError(f'encapsulation {data[:2].hex()} is not plain CDR (0001 or 0000)')
        self.data = data
        self.order = '<' if data[1] == 1 else '>'
        self.position = _HEADER_SIZE

    def take(self, size: int, align: int) -> int:
        self.position += -(self.position - _HEADER_SIZE) % align
        start = self.position
        if start + size > len(self.data):
            raise CodecError(f'message ends at byte {len(self.data)}, a field needs bytes up to '
                             f'{start + size}')
        self.position = start + size
        return start

    def primitives(self, dtype: str, count: int) -> Any:
        item = np.dtype(dtype).newbyteorder(self.order) if dtype[0] in '<>' else np.dtype(dtype)
        start = self.take(item.itemsize * max(count, 1), item.itemsize)
        values = np.frombuffer(self.data, item, count=max(count, 1), offset=start)
        return values.astype(item.newbyteorder('=')) if count else values[0].item()

    def count(self) -> int:
        start = self.take(4, 4)
        value = struct.unpack_from(f'{self.order}I', self.data, start)[0]
        if value > len(self.data):
            raise CodecError(f'a length of {value} is past the end of the {len(self.data)}-byte '
                             'message')
        return value

    def string(self) -> str:
        length = self.count()
        start = self.take(length, 1)
        raw = self.data[start:start + length]
        if length == 0 or raw[-1] != 0:
            raise CodecError('a string is not NUL-terminated')
        try:
            return raw[:-1].decode()
        except UnicodeDecodeError:
            raise CodecError('a string is not UTF-8') from None


def _decode_message(reader: _Reader, cls: Any) -> dict[str, Any]:
    return {member.name: _decode_value(reader, member.type) for member in _members(cls)}


def _decode_value(reader: _Reader, slot: Any) -> Any:
    if _is_string(slot):
        return reader.string()
    if isinstance(slot, definition.NamespacedType):
        return _decode_message(reader, _nested_class(slot))
    if isinstance(slot, definition.Array):
        return _decode_items(reader, slot.value_type, slot.size)
    if isinstance(slot, definition.AbstractSequence):
        return _decode_items(reader, slot.value_type, reader.count())
    return reader.primitives(_primitive(slot), 0)


def _decode_items(reader: _Reader, value_type: Any, size: int) -> Any:
    if isinstance(value_type, definition.BasicType):
        return reader.primitives(_primitive(value_type), size) if size else np.zeros(0)
    return [_decode_value(reader, value_type) for _ in range(size)]


def decode_tree(cls: Any, data: bytes | memoryview) -> dict[str, Any]:
    """The message of class `cls` in CDR `data` as a tree (dicts; primitive arrays and
    sequences as numpy arrays). CodecError if the bytes do not decode or are left over."""
    reader = _Reader(data)
    tree = _decode_message(reader, cls)
    if len(reader.data) - reader.position >= 8:          # the end may be padded to 4 or 8
        raise CodecError(f'{len(reader.data) - reader.position} bytes left after the message')
    return tree


# --- fixed layouts ------------------------------------------------------------------------------

_STAMP = struct.Struct('<iI')
NANOSECONDS = 1_000_000_000


def stamp_ns(data: bytes | memoryview) -> int:
    """The builtin_interfaces/Time that opens every contract message (a header's stamp or the
    clock), in integer nanoseconds; either byte order. CodecError for a time before 0, which
    the message type allows (sec is int32) but ROS time (rclcpp refuses a negative time point)
    and a bag's log time (MCAP: uint64) do not."""
    if len(data) < 12:
        raise CodecError(f'{len(data)} bytes: too short for a stamp')
    sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
    if sec < 0:
        raise CodecError(f'a stamp {sec} s before 0: ROS time is not negative')
    return sec * NANOSECONDS + nanosec


_NO_DOUBLES = np.empty(0)
_FLOAT64 = np.dtype('<f8')


@njit(cache=True)
def _finite_runs(doubles: np.ndarray, runs: np.ndarray) -> bool:
    """Whether doubles[start:start + count] is all finite for every row (start, count) of
    `runs`."""
    for run in range(runs.shape[0]):
        for i in range(runs[run, 0], runs[run, 0] + runs[run, 1]):
            if not math.isfinite(doubles[i]):
                return False
    return True


class Layout:
    """The fixed CDR layout of one message type with given strings and sequence lengths.

    `fields` names runs of same-typed primitives by the path of their common prefix
    ('pose.pose.position' -> 3 doubles; 'points.0.transforms.0' -> 7); together with the stamp
    they become the fields of `dtype`, a structured dtype the size of the message. Whatever no
    field covers keeps the prototype's value (frame ids, joint names).
    """

    def __init__(self, cls: Any, fields: dict[str, str | tuple[str, str]],
                 prototype: Any = None) -> None:
        self.message_class = cls
        writer = _encode_whole(cls, prototype)
        self.template = bytes(writer.out)
        self.size = len(self.template)
        #: As serialised, and as received (the wire pads the length to a multiple of 4).
        self._sizes = (self.size, self.size + (-self.size % 4))
        self._constants = [(slice(a, b), self.template[a:b])
                           for a, b in ((0, 2), *writer.constants)]
        # `fits` takes them all at once: one slice gives its bytes, more a tuple of them.
        self._constant_bytes = operator.itemgetter(*(part for part, _ in self._constants))
        expected = tuple(value for _, value in self._constants)
        self._constant_values = expected if len(expected) > 1 else expected[0]
        names, formats, offsets = ['sec', 'nanosec'], ['<i4', '<u4'], [4, 8]
        first = writer.leaves[:2]
        if [leaf.dtype for leaf in first] != ['<i4', '<u4'] or first[0].offset != 4:
            raise CodecError(f'{cls.__name__} does not start with a builtin_interfaces/Time')
        for name, prefix in fields.items():
            offset, dtype, count = self._run(writer.leaves, prefix)
            names.append(name)
            formats.append(dtype if count == 0 else (dtype, (count,)))
            offsets.append(offset)
        self.dtype = np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                               'itemsize': self.size})
        self._spec = {'names': names, 'formats': formats, 'offsets': offsets}
        #: The message buffer behind `views`.
        self.buffer = bytearray(self.template)
        #: Writable arrays over the message buffer, one per named field: write, then `pack`.
        self.views = {name: np.frombuffer(self.buffer, form if isinstance(form, str) else form[0],
                                          count=1 if isinstance(form, str) else form[1][0],
                                          offset=offset)
                      for name, form, offset in zip(names[2:], formats[2:], offsets[2:])}
        self._blocks = self._contiguous_blocks(names[2:], formats[2:], offsets[2:])
        #: (start in `doubles`, count) of each block of float64 fields.
        self._double_runs = np.array([(self._double_index(start), length) for dtype, start,
                                      length, _ in self._blocks if dtype == '<f8'],
                                     dtype=np.int64).reshape(-1, 2)
        #: The buffer's payload read as float64 (`doubles` of what `views` hold).
        self.buffer_doubles = self.doubles(self.buffer)

    @staticmethod
    def _contiguous_blocks(names: list[str], formats: list[Any], offsets: list[int]
                           ) -> list[tuple[str, int, int, list[tuple[str, slice | int]]]]:
        """Fields grouped into runs of one dtype that follow each other without a gap: each is
        read with one np.frombuffer and sliced (a structured scalar's fields cost ~1 us each)."""
        blocks: list[tuple[str, int, int, list[tuple[str, slice | int]]]] = []
        for name, form, offset in sorted(zip(names, formats, offsets), key=lambda f: f[2]):
            dtype, count = (form, 0) if isinstance(form, str) else (form[0], form[1][0])
            size = np.dtype(dtype).itemsize
            if blocks and blocks[-1][0] == dtype and blocks[-1][1] + blocks[-1][2] * size == offset:
                kind, start, length, members = blocks[-1]
            else:
                kind, start, length, members = dtype, offset, 0, []
                blocks.append((kind, start, length, members))
            members.append((name, slice(length, length + count) if count else length))
            blocks[-1] = (kind, start, length + max(count, 1), members)
        return blocks

    @staticmethod
    def _run(leaves: list[_Leaf], prefix: str | tuple[str, str]) -> tuple[int, str, int]:
        """(offset, dtype, count) of the leaves under `prefix`, or from leaf `prefix[0]` to leaf
        `prefix[1]`; CodecError unless they are one gapless run of one dtype."""
        if isinstance(prefix, tuple):
            paths = [leaf.path for leaf in leaves]
            if prefix[0] not in paths or prefix[1] not in paths:
                raise CodecError(f'no fields {prefix[0]} .. {prefix[1]}')
            run = leaves[paths.index(prefix[0]):paths.index(prefix[1]) + 1]
        else:
            run = [leaf for leaf in leaves
                   if leaf.path == prefix or leaf.path.startswith(prefix + '.')]
        if not run:
            raise CodecError(f'no field {prefix}')
        dtype = run[0].dtype
        size = np.dtype(dtype).itemsize
        position, count = run[0].offset, 0
        for leaf in run:
            if leaf.dtype != dtype or leaf.offset != position + count * size:
                raise CodecError(f'{prefix} is not one run of {dtype}')
            count += max(leaf.count, 1)
        scalar = len(run) == 1 and run[0].count == 0
        return run[0].offset, dtype, 0 if scalar else count

    def fits(self, data: bytes | memoryview) -> bool:
        """Whether `data` has this layout: the size, little-endian CDR, and the strings and
        sequence counts of the prototype (padding may differ)."""
        return len(data) in self._sizes and self._constant_bytes(data) == self._constant_values

    def fields(self, data: bytes | memoryview) -> dict[str, Any]:
        """The named fields of one message that `fits` (the caller checks: a decode checks
        once) as read-only arrays (scalars for scalar fields) over `data`."""
        values: dict[str, Any] = {}
        for dtype, start, length, members in self._blocks:
            block = np.frombuffer(data, dtype, count=length, offset=start)
            for name, index in members:
                values[name] = block[index]
        return values

    def doubles(self, data: bytes | memoryview) -> np.ndarray:
        """The payload of one message (after the encapsulation header) read as float64, a
        read-only array over `data`: where CDR aligns the float64 fields (`double_starts`);
        empty for a message without any (the clock)."""
        if not self._double_runs.size:
            return _NO_DOUBLES
        return np.frombuffer(data, _FLOAT64, count=(self.size - 4) // 8, offset=4)

    def double_starts(self, names: Iterable[str]) -> np.ndarray:
        """Where each of the named float64 fields starts in `doubles` (int64); CodecError for a
        field that is not float64."""
        starts = []
        for name in names:
            index = self._spec['names'].index(name)
            form = self._spec['formats'][index]
            if (form if isinstance(form, str) else form[0]) != '<f8':
                raise CodecError(f'{name} is not a float64 field of {self.message_class.__name__}')
            starts.append(self._double_index(self._spec['offsets'][index]))
        return np.array(starts, dtype=np.int64)

    def _double_index(self, offset: int) -> int:
        """The index in `doubles` of a float64 at byte `offset` of the message (CDR aligns it to
        8 bytes from the end of the 4-byte encapsulation header)."""
        if (offset - 4) % 8:
            raise CodecError(f'a float64 of {self.message_class.__name__} at byte {offset} is not '
                             f'aligned')
        return (offset - 4) // 8

    def finite(self, doubles: np.ndarray) -> bool:
        """Whether every float64 value of the named fields of one message is finite, from its
        `doubles` (the contract's messages have no other floating-point type)."""
        return not doubles.size or _finite_runs(doubles, self._double_runs)

    def decode_many(self, messages: list[bytes]) -> np.ndarray:
        """Records of many messages of this layout (a recorded topic), one array."""
        bad = next((i for i, data in enumerate(messages) if not self.fits(data)), None)
        if bad is not None:
            raise CodecError(f'message {bad} does not have the layout of '
                             f'{self.message_class.__name__}')
        sizes = {len(data) for data in messages}
        if len(sizes) > 1:                                   # some padded, some not: pad all
            messages = [bytes(data).ljust(self._sizes[1], b'\x00') for data in messages]
        itemsize = len(messages[0]) if messages else self.size
        return np.frombuffer(b''.join(messages), self._dtype_of(itemsize))

    def fitting(self, rows: np.ndarray) -> np.ndarray:
        """Which rows of an (n, width) uint8 array have this layout (bool per row): the width,
        and the strings and sequence counts of the prototype."""
        fit = np.full(len(rows), rows.ndim == 2 and rows.shape[-1] in self._sizes)
        if fit.any():
            for part, expected in self._constants:
                fit &= np.all(rows[:, part] == np.frombuffer(expected, np.uint8), axis=1)
        return fit

    def decode_fitting(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which rows of an (n, width) uint8 array (a bag reader's gather) have this layout
        (`fitting`, checked once), and the records of those rows."""
        fit = self.fitting(rows)
        kept = rows if fit.all() else rows[fit]
        return fit, np.ascontiguousarray(kept).view(self._dtype_of(kept.shape[1]))[:, 0]

    def _dtype_of(self, itemsize: int) -> np.dtype:
        """The record dtype for messages of `itemsize` bytes (as serialised, or padded)."""
        if itemsize == self.size:
            return self.dtype
        return np.dtype({**self._spec, 'itemsize': itemsize})

    def pack(self, stamp_ns: int) -> bytes:
        """CDR bytes of the buffer behind `views`, stamped `stamp_ns` (ns)."""
        sec, nanosec = divmod(stamp_ns, NANOSECONDS)
        _STAMP.pack_into(self.buffer, 4, sec, nanosec)
        return bytes(self.buffer)
