"""Keras 2.2 ``save_weights`` h5 files, as released by Sztrajman et al.

Datasets ``dense_k/dense_k/kernel:0`` (in x out, y = x W + b) and ``dense_k/dense_k/bias:0``,
float32, layers ordered by the file's ``layer_names`` attribute (else by k). The final Lambda
layer (``exp(x) - 1``) holds no weights; we apply ``max(expm1(x), 0)``.
"""

from __future__ import annotations

import io
import os
import re

import numpy as np

from training.formats.errors import FormatError, atomic_write_bytes
from training.weights import NetworkWeights, WeightsError

MAX_BYTES = 16 * 1024 * 1024


def _dense_names(f, path) -> list[str]:
    names = f.attrs.get("layer_names")
    if names is not None:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in names]
        dense = [n for n in names if n in f and "kernel:0" in _datasets(f[n])]
    else:
        dense = [n for n in f if "kernel:0" in _datasets(f[n])]
        dense.sort(key=lambda n: int(re.sub(r"\D", "", n) or 0))
    if not dense:
        raise FormatError(path, "no dense layers with 'kernel:0' found (not an NBRDF weights file)")
    return dense


def _datasets(group) -> dict:
    import h5py

    out: dict = {}
    if not isinstance(group, h5py.Group):
        return out

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset):
            out.setdefault(name.rsplit("/", 1)[-1], obj)

    group.visititems(visit)  # a callback returning non-None would stop the walk
    return out


def read(path: str | os.PathLike, name: str | None = None, source: str = "") -> NetworkWeights:
    """Read a released h5 file; FormatError for anything that is not a valid NBRDF."""
    import h5py

    try:
        size = os.path.getsize(path)
    except OSError as e:
        raise FormatError(path, f"cannot read ({e.strerror or e})") from e
    if size > MAX_BYTES:
        raise FormatError(path, f"file is {size} bytes, more than {MAX_BYTES} allowed")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        raise FormatError(path, f"not a readable HDF5 file ({e})") from e
    with f:
        layers = []
        for n in _dense_names(f, path):
            ds = _datasets(f[n])
            if "bias:0" not in ds:
                raise FormatError(path, f"layer {n} has a kernel but no bias")
            try:
                kernel = np.asarray(ds["kernel:0"][()])
                bias = np.asarray(ds["bias:0"][()])
            except Exception as e:  # h5py raises several types for truncated data
                raise FormatError(path, f"layer {n}: cannot read datasets ({e})") from e
            if kernel.ndim != 2:
                raise FormatError(path, f"layer {n}: kernel has shape {kernel.shape}, not 2-D")
            layers.append((kernel.T.astype(np.float32), bias.astype(np.float32)))
    stem = os.path.basename(os.fspath(path)).removesuffix(".h5")
    try:
        return NetworkWeights(layers, anisotropic=False, name=name or stem, source=source)
    except WeightsError as e:
        raise FormatError(path, str(e)) from e


def to_bytes(weights: NetworkWeights) -> bytes:
    """Weights -> h5 bytes in the released layout (kernels in x out)."""
    import h5py

    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        names = [f"dense_{j + 1}" for j in range(len(weights.layers))]
        f.attrs["backend"] = "tensorflow"
        f.attrs["keras_version"] = "2.2.4"
        f.attrs["layer_names"] = np.array([n.encode() for n in names])
        for n, (w, b) in zip(names, weights.layers):
            g = f.create_group(f"{n}/{n}")
            f[n].attrs["weight_names"] = np.array(
                [f"{n}/kernel:0".encode(), f"{n}/bias:0".encode()]
            )
            g.create_dataset("kernel:0", data=w.T.astype(np.float32))
            g.create_dataset("bias:0", data=b.astype(np.float32))
    return buf.getvalue()


def write(weights: NetworkWeights, path: str | os.PathLike) -> None:
    atomic_write_bytes(path, to_bytes(weights))
