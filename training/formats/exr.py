"""OpenEXR images of linear renders (the official ``openexr`` bindings, ``import OpenEXR``).

One scanline part, channels R, G, B of 32-bit float (``FLOAT``, not half: the values of the
``.npy`` render bit for bit), ZIP compression, row 0 at the top (``INCREASING_Y``), linear RGB
radiance as rendered (no display mapping, no clipping). Written by ``GET /api/render
?format=exr`` and beside the PNG renders of ``nbrdf eval --plots``.
"""

from __future__ import annotations

import io
import os

import numpy as np

from training.formats.errors import FormatError, atomic_write_bytes, read_bounded

MAX_BYTES = 256 * 1024 * 1024
"""``read`` refuses larger files"""


def _rgb(image: np.ndarray) -> np.ndarray:
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3 or img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError(f"an EXR render is (height, width, 3), got shape {img.shape}")
    return np.ascontiguousarray(img, dtype=np.float32)


def to_bytes(image: np.ndarray) -> bytes:
    """(H, W, 3) linear RGB -> the bytes of a float32 RGB EXR file."""
    import OpenEXR

    header = {
        "compression": OpenEXR.ZIP_COMPRESSION,
        "type": OpenEXR.scanlineimage,
        "lineOrder": OpenEXR.INCREASING_Y,
    }
    buf = io.BytesIO()
    with OpenEXR.File(header, {"RGB": _rgb(image)}, num_threads=1) as f:
        f.write(buf)
    return buf.getvalue()


def write(image: np.ndarray, path: str | os.PathLike) -> None:
    """Atomic write of a float32 RGB EXR file."""
    atomic_write_bytes(path, to_bytes(image))


def from_bytes(data: bytes, where: str = "<bytes>") -> np.ndarray:
    """EXR bytes -> (H, W, 3) float32 (half channels widened); FormatError without R, G, B."""
    import OpenEXR

    if data[:4] != b"v/1\x01":
        raise FormatError(where, "not an OpenEXR file (no magic number 76 2f 31 01)")
    try:
        with OpenEXR.File(io.BytesIO(data), separate_channels=True, num_threads=1) as f:
            channels = {name: np.asarray(c.pixels) for name, c in f.channels().items()}
    except Exception as e:  # the bindings raise RuntimeError / ValueError for damaged files
        raise FormatError(where, f"not a readable OpenEXR file ({e})") from None
    missing = [c for c in "RGB" if c not in channels]
    if missing:
        raise FormatError(where, f"no {', '.join(missing)} channel (has {sorted(channels)})")
    return np.stack([channels[c].astype(np.float32) for c in "RGB"], -1)


def read(path: str | os.PathLike) -> np.ndarray:
    return from_bytes(read_bounded(path, MAX_BYTES), str(path))
