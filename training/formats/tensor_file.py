"""Mitsuba 3 ``tensor_file`` containers (the layout of RGL ``.bsdf`` measurements), read and
checked with numpy alone, before Mitsuba sees the file.

Layout (little-endian)::

    b"tensor_file\\0"  uint8 major, uint8 minor (1, 0)  uint32 field count
    per field: uint16 name length, name (ASCII), uint16 ndim, uint8 dtype,
               uint64 byte offset, ndim x uint64 shape
    then each field's data at its offset, in header order, each start 8-byte aligned,
    zero bytes between.

Mitsuba loads a cut or damaged file without complaint and evaluates garbage (values up to
4e37 on a truncated measurement), so ``read`` insists that the fields tile the file exactly as
the header declares: a truncated, padded or re-pointed file is a ``FormatError`` naming the
expected and the actual size.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass

import numpy as np

from training.formats.errors import FormatError, read_bounded
from training.messages import quoted

MAGIC = b"tensor_file\x00"
VERSION = (1, 0)
DTYPES = {
    1: np.dtype("u1"),
    2: np.dtype("i1"),
    3: np.dtype("<u2"),
    4: np.dtype("<i2"),
    5: np.dtype("<u4"),
    6: np.dtype("<i4"),
    7: np.dtype("<u8"),
    8: np.dtype("<i8"),
    9: np.dtype("<f2"),
    10: np.dtype("<f4"),
    11: np.dtype("<f8"),
}
"""Mitsuba's ``Struct::Type`` codes -> numpy dtypes"""
MAX_BYTES = 256 * 1024 * 1024
MAX_FIELDS = 64
MAX_NDIM = 8


@dataclass(frozen=True)
class Field:
    """One tensor of the file: ``name``, ``array`` (read-only view, ``shape`` as declared),
    ``offset`` (its first byte in the file)."""

    name: str
    array: np.ndarray
    offset: int


def _align8(n: int) -> int:
    return (n + 7) // 8 * 8


def parse(data: bytes, where: str) -> dict[str, Field]:
    """The bytes of a tensor file -> {name: Field}; FormatError for any structural problem."""

    def bad(problem: str) -> FormatError:
        return FormatError(where, problem)

    if not data.startswith(MAGIC):
        raise bad(f"not a Mitsuba tensor file (starts with {data[:11]!r})")
    if len(data) < 18:
        raise bad(f"{len(data)} bytes, too short for a tensor file header (truncated)")
    version = (data[12], data[13])
    if version != VERSION:
        raise bad(f"tensor file version {version[0]}.{version[1]}, this reader knows 1.0")
    (count,) = struct.unpack_from("<I", data, 14)
    if not 0 < count <= MAX_FIELDS:
        raise bad(f"header declares {count} fields (expected 1 to {MAX_FIELDS})")
    pos = 18
    specs: list[tuple[str, np.dtype, int, tuple[int, ...]]] = []
    try:
        for _ in range(count):
            (name_len,) = struct.unpack_from("<H", data, pos)
            raw_name = data[pos + 2 : pos + 2 + name_len]
            if len(raw_name) != name_len:
                raise struct.error("name runs past the end")
            pos += 2 + name_len
            if not raw_name.isascii() or not raw_name.decode().isprintable():
                raise bad(f"field {len(specs)} has a damaged name {raw_name[:20]!r}")
            ndim, code, offset = struct.unpack_from("<HBQ", data, pos)
            pos += 11
            if ndim > MAX_NDIM or code not in DTYPES:
                raise bad(
                    f"field {quoted(raw_name.decode())}: damaged header (ndim {ndim}, type {code})"
                )
            shape = struct.unpack_from(f"<{ndim}Q", data, pos)
            pos += 8 * ndim
            specs.append(
                (raw_name.decode(), DTYPES[code], int(offset), tuple(int(s) for s in shape))
            )
    except struct.error:
        raise bad(f"{len(data)} bytes, the header runs past the end (truncated)") from None

    expected_end = pos
    for name, dtype, offset, shape in specs:
        if offset != _align8(expected_end):
            raise bad(
                f"field {quoted(name)} starts at byte {offset}, the header's layout puts it at "
                f"{_align8(expected_end)} (damaged header)"
            )
        if any(data[expected_end:offset]):
            raise bad(f"non-zero padding before field {quoted(name)} (damaged header)")
        n_bytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
        if n_bytes > MAX_BYTES:
            raise bad(f"field {quoted(name)} declares {n_bytes} bytes, more than {MAX_BYTES}")
        expected_end = offset + n_bytes
    if len(data) != expected_end:
        raise bad(
            f"{len(data)} bytes, its header declares {expected_end}"
            + (" (truncated)" if len(data) < expected_end else " (trailing bytes)")
        )
    fields = {}
    for name, dtype, offset, shape in specs:
        if name in fields:
            raise bad(f"field {quoted(name)} appears twice")
        count_values = int(np.prod(shape, dtype=np.int64))
        array = np.frombuffer(data, dtype, count_values, offset).reshape(shape)
        fields[name] = Field(name, array, offset)
    return fields


def read(path: str | os.PathLike) -> dict[str, Field]:
    """Read and structurally check a tensor file -> {name: Field}; FormatError names the
    file and the problem."""
    return parse(read_bounded(path, MAX_BYTES), os.fspath(path))
