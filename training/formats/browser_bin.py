"""Compact little-endian binary of an NBRDF (``.nbrdf.bin``), for the browser and the API.

Layout (all little-endian)::

    offset 0   4 bytes   magic b"NBRF"
    offset 4   uint32    version = 1
    offset 8   uint32    flags: bit 0 = anisotropic input ("hd6-aniso"); other bits 0
    offset 12  uint32    L = number of layers (hidden layers + 1)
    offset 16  L x (uint32 in, uint32 out)     layer shapes, input to output
    then       float32 values, for each layer: W row-major (out x in), then b (out)

That is the documented flattening order of ``training.model``; a 6-21-21-3 network is
16 + 3*8 + 675*4 = 2740 bytes. Activations as in ``.nbrdf.json`` (ReLU, expm1_relu).
"""

from __future__ import annotations

import os
import struct

import numpy as np

from training.formats.errors import FormatError, atomic_write_bytes
from training.weights import NetworkWeights, WeightsError

MAGIC = b"NBRF"
VERSION = 1
MAX_LAYERS = 16


def to_bytes(weights: NetworkWeights) -> bytes:
    shapes = [(w.shape[1], w.shape[0]) for w, _ in weights.layers]
    header = MAGIC + struct.pack("<III", VERSION, int(weights.anisotropic), len(shapes))
    header += b"".join(struct.pack("<II", i, o) for i, o in shapes)
    return header + weights.flat().astype("<f4").tobytes()


def from_bytes(
    data: bytes, where: str = "<bytes>", name: str = "", source: str = ""
) -> NetworkWeights:
    def bad(problem: str) -> FormatError:
        return FormatError(where, problem)

    if len(data) < 16:
        raise bad(f"only {len(data)} bytes, shorter than the 16-byte header")
    if data[:4] != MAGIC:
        raise bad(f"bad magic {data[:4]!r}, expected {MAGIC!r}")
    version, flags, n_layers = struct.unpack_from("<III", data, 4)
    if version != VERSION:
        raise bad(f"unsupported version {version} (this reader knows 1)")
    if flags & ~1:
        raise bad(f"unknown flag bits {flags:#x}")
    if not 1 <= n_layers <= MAX_LAYERS:
        raise bad(f"{n_layers} layers, expected 1 to {MAX_LAYERS}")
    if len(data) < 16 + 8 * n_layers:
        raise bad("truncated layer table")
    shapes = [struct.unpack_from("<II", data, 16 + 8 * j) for j in range(n_layers)]
    if any(not (0 < i <= 4096 and 0 < o <= 4096) for i, o in shapes):
        raise bad(f"layer shapes out of range: {shapes}")
    n_values = sum(i * o + o for i, o in shapes)
    start = 16 + 8 * n_layers
    if len(data) != start + 4 * n_values:
        raise bad(
            f"{len(data)} bytes, expected {start + 4 * n_values} for layer shapes {shapes}"
            + (" (truncated)" if len(data) < start + 4 * n_values else " (trailing bytes)")
        )
    flat = np.frombuffer(data, dtype="<f4", count=n_values, offset=start).astype(np.float32)
    layers, pos = [], 0
    for i, o in shapes:
        w = flat[pos : pos + i * o].reshape(o, i)
        pos += i * o
        layers.append((w, flat[pos : pos + o]))
        pos += o
    try:
        return NetworkWeights(layers, anisotropic=bool(flags & 1), name=name, source=source)
    except WeightsError as e:
        raise bad(str(e)) from e


def write(weights: NetworkWeights, path: str | os.PathLike) -> None:
    atomic_write_bytes(path, to_bytes(weights))


def read(path: str | os.PathLike, name: str = "", source: str = "") -> NetworkWeights:
    try:
        with open(path, "rb") as f:
            data = f.read(1 << 24)
    except OSError as e:
        raise FormatError(path, f"cannot read ({e.strerror or e})") from e
    stem = os.path.basename(os.fspath(path)).removesuffix(".bin").removesuffix(".nbrdf")
    return from_bytes(data, str(path), name or stem, source)
