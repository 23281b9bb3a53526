"""MERL ``.binary`` tables (Matusik et al. 2003): reading, lookup, tabulating, writing.

File layout: three int32 (90, 90, 180) = (theta_h, theta_d, phi_d) bins, then float64 blocks
R, G, B of 90*90*180 values each (34,992,012 bytes in all). Entry index
``phi_d + 180 * (theta_d + 90 * theta_h)``. Stored values times the channel scales
(1/1500, 1.15/1500, 1.66/1500) give f_r (linear RGB, no cosine). Negative entries are
invalid (unmeasured / below the horizon).

Bins (radians): theta_h bin i sits at (i/90)^2 * pi/2 (square-root spacing, dense near the
specular peak); theta_d bin j at j/90 * pi/2; phi_d bin k at k/180 * pi. phi_d is folded to
[0, pi) by reciprocity (phi_d and phi_d + pi are the same entry: swapping wi and wo adds pi
to phi_d). Tabulating stores, at each bin position, the mean of f_r(wi, wo) and f_r(wo, wi):
the reciprocal BRDF nearest (least squares) to a source that is not exactly reciprocal, such
as a released NBRDF. Nearest lookup takes the
floor index, as the original MERL code does; interpolated lookup is trilinear in the angles
between bin positions, skipping invalid entries.

``from_network(weights)`` tabulates an NBRDF that way (``nbrdf convert NAME -o x.binary``,
``GET /api/materials/{name}/weights?format=binary``): network inputs from the bin directions in
float64, the forward pass in float32, 65,536 bins at a time (2 x 1,458,000 evaluations: about
2 s on 2 cores).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from training.conventions import angles_to_directions, directions_to_angles
from training.formats.errors import FormatError, atomic_write_bytes

if TYPE_CHECKING:
    from training.weights import NetworkWeights

N_TH, N_TD, N_PD = 90, 90, 180
N = N_TH * N_TD * N_PD
SCALE = np.array([1.0 / 1500, 1.15 / 1500, 1.66 / 1500])
FILE_BYTES = 12 + 3 * N * 8


def theta_h_bins() -> np.ndarray:
    return (np.arange(N_TH) / N_TH) ** 2 * (math.pi / 2)


def theta_d_bins() -> np.ndarray:
    return np.arange(N_TD) / N_TD * (math.pi / 2)


def phi_d_bins() -> np.ndarray:
    return np.arange(N_PD) / N_PD * math.pi


class MerlTable:
    """A MERL table: ``rgb`` (90, 90, 180, 3) f_r linear RGB, NaN where invalid."""

    anisotropic = False

    def __init__(self, rgb: np.ndarray, name: str = "merl"):
        if rgb.shape != (N_TH, N_TD, N_PD, 3):
            raise ValueError(f"MERL table must be (90, 90, 180, 3), got {rgb.shape}")
        self.rgb = np.asarray(rgb, dtype=np.float64)
        self.valid = np.all(np.isfinite(self.rgb) & (self.rgb >= 0), axis=-1)
        self.name = name

    # ----- lookup -----
    def lookup_nearest(self, theta_h: np.ndarray, theta_d: np.ndarray, phi_d: np.ndarray):
        """Rusinkiewicz angles (N,) -> ((N, 3) f_r, (N,) valid); floor-index lookup."""
        i = np.clip(
            np.floor(N_TH * np.sqrt(np.clip(theta_h, 0, None) / (math.pi / 2))), 0, N_TH - 1
        )
        j = np.clip(np.floor(N_TD * theta_d / (math.pi / 2)), 0, N_TD - 1)
        k = np.floor(N_PD * np.mod(phi_d, math.pi) / math.pi) % N_PD
        i, j, k = i.astype(int), j.astype(int), k.astype(int)
        ok = self.valid[i, j, k]
        return np.where(ok[:, None], self.rgb[i, j, k], 0.0), ok

    def lookup_interp(self, theta_h: np.ndarray, theta_d: np.ndarray, phi_d: np.ndarray):
        """Rusinkiewicz angles (N,) -> ((N, 3) f_r, (N,) valid); trilinear between bins."""
        th = np.clip(theta_h, 0, math.pi / 2)
        u = N_TH * np.sqrt(th / (math.pi / 2))
        i0 = np.clip(np.floor(u).astype(int), 0, N_TH - 2)
        pos0, pos1 = theta_h_bins()[i0], theta_h_bins()[i0 + 1]
        wi1 = np.clip((th - pos0) / (pos1 - pos0), 0, 1)

        v = np.clip(theta_d, 0, math.pi / 2) / (math.pi / 2) * N_TD
        j0 = np.clip(np.floor(v).astype(int), 0, N_TD - 2)
        wj1 = np.clip(v - j0, 0, 1)

        w = np.mod(phi_d, math.pi) / math.pi * N_PD
        k0 = np.floor(w).astype(int) % N_PD
        wk1 = w - np.floor(w)
        k1 = (k0 + 1) % N_PD  # phi_d wraps with period pi

        acc = np.zeros((len(th), 3))
        wsum = np.zeros(len(th))
        for ii, wi_ in ((i0, 1 - wi1), (i0 + 1, wi1)):
            for jj, wj_ in ((j0, 1 - wj1), (j0 + 1, wj1)):
                for kk, wk_ in ((k0, 1 - wk1), (k1, wk1)):
                    wgt = wi_ * wj_ * wk_ * self.valid[ii, jj, kk]
                    acc += wgt[:, None] * np.nan_to_num(self.rgb[ii, jj, kk])
                    wsum += wgt
        ok = wsum > 1e-9
        return np.where(ok[:, None], acc / np.where(ok, wsum, 1)[:, None], 0.0), ok

    def fr(self, wi: np.ndarray, wo: np.ndarray, interpolate: bool = True) -> np.ndarray:
        """(N, 3) wi, wo -> (N, 3) f_r; 0 below the horizon and where the table is invalid."""
        theta_h, _, theta_d, phi_d = directions_to_angles(np.asarray(wi), np.asarray(wo))
        look = self.lookup_interp if interpolate else self.lookup_nearest
        rgb, _ = look(theta_h, theta_d, phi_d)
        up = (np.asarray(wi)[:, 2] > 0) & (np.asarray(wo)[:, 2] > 0)
        return rgb * up[:, None]

    # ----- building -----
    @classmethod
    def tabulate(
        cls,
        fr: Callable[[np.ndarray, np.ndarray], np.ndarray],
        name: str = "merl",
        chunk: int = 200_000,
        reciprocal: bool = True,
    ) -> MerlTable:
        """Evaluate ``fr(wi, wo)`` ((N, 3) directions -> (N, 3) f_r) at every bin position;
        invalid (-1) below the horizon. ``reciprocal``: store (fr(wi, wo) + fr(wo, wi)) / 2,
        the one value the format keeps for phi_d and phi_d + pi; False stores fr(wi, wo) of
        the phi_d in [0, pi) half alone (for the released MERL NBRDFs, which are not exactly
        reciprocal, that table scores up to 0.002 SSIM lower against the network)."""
        th, td, pd = np.meshgrid(theta_h_bins(), theta_d_bins(), phi_d_bins(), indexing="ij")
        th, td, pd = th.ravel(), td.ravel(), pd.ravel()
        wi, wo = angles_to_directions(th, np.zeros_like(th), td, pd)
        out = np.full((N, 3), np.nan)
        up = (wi[:, 2] > 1e-6) & (wo[:, 2] > 1e-6)
        idx = np.nonzero(up)[0]
        for s in range(0, len(idx), chunk):
            sel = idx[s : s + chunk]
            f = np.asarray(fr(wi[sel], wo[sel]), dtype=np.float64)
            if reciprocal:
                f = 0.5 * (f + np.asarray(fr(wo[sel], wi[sel]), dtype=np.float64))
            out[sel] = f
        return cls(out.reshape(N_TH, N_TD, N_PD, 3), name)

    def to_bytes(self) -> bytes:
        raw = np.where(self.valid[..., None], self.rgb, -1.0 * SCALE) / SCALE  # invalid -> -1
        blocks = np.moveaxis(raw, -1, 0).reshape(3, N).astype("<f8")
        return np.array([N_TH, N_TD, N_PD], dtype="<i4").tobytes() + blocks.tobytes()

    def write(self, path: str | os.PathLike) -> None:
        atomic_write_bytes(path, self.to_bytes())


NETWORK_CHUNK = 65_536
"""bins per forward pass in ``from_network`` (keeps the (chunk, 21) activations in cache)"""


BLAS_ROWS = 1024
"""rows per matrix product in ``network_fr``: OpenBLAS runs products this small on the calling
thread; larger ones start its thread pool, 4 to 20 times slower on 2 shared cores"""


def network_fr(weights: NetworkWeights) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``fr(wi, wo)`` of an NBRDF for tabulating: (N, 3) float64 directions -> (N, 3) float32
    f_r. The network input (``training.conventions``) is computed in float64 and rounded once;
    the forward pass runs in float32 (the numbers of ``NetworkWeights.evaluate``), ``BLAS_ROWS``
    rows at a time, with transposed contiguous weights and in-place activations."""
    from training.conventions import directions_to_network_input

    layers = [(np.ascontiguousarray(w.T), b) for w, b in weights.layers]  # (in, out), (out,)

    def fr(wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        x = directions_to_network_input(wi, wo, weights.anisotropic).astype(np.float32)  # (N, 6)
        out = np.empty((len(x), 3), dtype=np.float32)
        for s in range(0, len(x), BLAS_ROWS):
            y = x[s : s + BLAS_ROWS]
            for j, (wt, b) in enumerate(layers):
                y = y @ wt  # (rows, out)
                y += b
                if j < len(layers) - 1:
                    np.maximum(y, 0, out=y)
            out[s : s + BLAS_ROWS] = y
        np.expm1(out, out=out)
        return np.maximum(out, 0, out=out)

    return fr


def from_network(weights: NetworkWeights, chunk: int = NETWORK_CHUNK) -> MerlTable:
    """The MERL table of an NBRDF: ``MerlTable.tabulate`` of ``network_fr(weights)``, storing
    the reciprocal mean (f_r(wi, wo) + f_r(wo, wi)) / 2 at every bin position."""
    return MerlTable.tabulate(network_fr(weights), weights.name or "nbrdf", chunk=chunk)


def read(path: str | os.PathLike) -> MerlTable:
    """Read a MERL ``.binary``; FormatError for wrong size, header, NaN or no valid entries."""
    try:
        size = os.path.getsize(path)
        if size != FILE_BYTES:
            raise FormatError(
                path,
                f"{size} bytes, a MERL .binary has exactly {FILE_BYTES}"
                + (" (truncated)" if size < FILE_BYTES else ""),
            )
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise FormatError(path, f"cannot read ({e.strerror or e})") from e
    dims = tuple(int(v) for v in np.frombuffer(data, "<i4", 3, 0))
    if dims != (N_TH, N_TD, N_PD):
        raise FormatError(path, f"header dims {dims}, expected (90, 90, 180)")
    blocks = np.frombuffer(data, "<f8", 3 * N, 12).reshape(3, N)
    if not np.all(np.isfinite(blocks)):
        raise FormatError(path, f"{int(np.sum(~np.isfinite(blocks)))} entries are NaN or Inf")
    rgb = np.moveaxis(blocks * SCALE[:, None], 0, -1).reshape(N_TH, N_TD, N_PD, 3)
    rgb = np.where(rgb >= 0, rgb, np.nan)
    table = MerlTable(rgb, os.path.basename(os.fspath(path)).removesuffix(".binary"))
    if not table.valid.any():
        raise FormatError(path, "no valid (non-negative) entries")
    return table
