"""npy files in the layout of the authors' Mitsuba 0.6 plugin (``nbrdf_npy``).

Six files per material: ``<name>_fc1.npy`` .. ``<name>_fc3.npy`` (kernels, in x out, float32)
and ``<name>_b1.npy`` .. ``<name>_b3.npy`` (biases). ``to_zip`` packs them into one zip.
Only the 3-layer (two hidden layers) shape exists in that plugin.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np

from training.formats.errors import FormatError, atomic_write_folder
from training.weights import NetworkWeights, WeightsError


def _npy_bytes(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(a, dtype=np.float32), allow_pickle=False)
    return buf.getvalue()


def to_files(weights: NetworkWeights, name: str | None = None) -> dict[str, bytes]:
    """Weights -> {filename: npy bytes}."""
    if len(weights.layers) != 3:
        raise ValueError("the Mitsuba 0.6 npy layout holds exactly 3 layers (two hidden)")
    name = name or weights.name or "material"
    out = {}
    for j, (w, b) in enumerate(weights.layers, start=1):
        out[f"{name}_fc{j}.npy"] = _npy_bytes(w.T)
        out[f"{name}_b{j}.npy"] = _npy_bytes(b)
    return out


def to_zip(weights: NetworkWeights, name: str | None = None) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for fname, data in to_files(weights, name).items():
            z.writestr(fname, data)
    return buf.getvalue()


def write(weights: NetworkWeights, folder: str | os.PathLike, name: str | None = None) -> None:
    """Write the six files into ``folder``, all or none of them (``atomic_write_folder``)."""
    atomic_write_folder(folder, to_files(weights, name))


def read(folder: str | os.PathLike, name: str, source: str = "") -> NetworkWeights:
    layers = []
    for j in (1, 2, 3):
        arrays = []
        for key in (f"fc{j}", f"b{j}"):
            p = Path(folder) / f"{name}_{key}.npy"
            try:
                arrays.append(np.load(p, allow_pickle=False))
            except (OSError, ValueError) as e:
                raise FormatError(p, f"cannot read npy ({e})") from e
        kernel, bias = arrays
        if kernel.ndim != 2:
            raise FormatError(folder, f"{name}_fc{j}.npy has shape {kernel.shape}, not 2-D")
        layers.append((kernel.T, bias))
    try:
        return NetworkWeights(layers, name=name, source=source)
    except WeightsError as e:
        raise FormatError(folder, str(e)) from e
