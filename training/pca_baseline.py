"""PCA baseline of Nielsen, Jensen & Ramamoorthi 2015 ("On optimal, minimal BRDF sampling").

Tabulation grid (a documented subsample of the MERL grid, ``training.formats.merl``): all 90
theta_h bins (square-root spacing), every 2nd theta_d bin (45) and every 4th phi_d bin (45,
spacing 4 deg over [0, pi)); entries below the horizon are dropped. Each NBRDF is evaluated
there (f_r, linear RGB; R, G and B entries concatenated into one vector per material).

Mapping (Nielsen et al. Eq. 1): m = ln((f c + eps) / (f_ref c + eps)), c = cos(theta_i)
cos(theta_o), eps = 1e-3, f_ref = per-entry median over the training set. PCA on the mapped
training vectors (the 80 training materials with their 6 RGB permutations, as the AE), keep
32 components; reconstruct a material by projecting, adding the mean, inverting the map
(f = ((f_ref c + eps) e^m - eps) / c, clamped at 0). Rendering looks the reconstructed table up
trilinearly between bin positions, ignoring entries below the horizon (as
``MerlTable.lookup_interp``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from training.conventions import angles_to_directions, directions_to_angles
from training.formats import merl

EPS = 1e-3
TD_STEP, PD_STEP = 2, 4


@dataclass
class Grid:
    theta_h: np.ndarray  # (90,)
    theta_d: np.ndarray  # (45,)
    phi_d: np.ndarray  # (45,) in [0, pi)
    valid: np.ndarray  # (90, 45, 45) bool, both directions above the horizon
    wi: np.ndarray  # (V, 3) directions of the valid entries
    wo: np.ndarray  # (V, 3)
    cos_w: np.ndarray  # (V,) cos(theta_i) cos(theta_o)

    @property
    def shape(self) -> tuple[int, int, int]:
        return self.valid.shape


def make_grid() -> Grid:
    th, td, pd = merl.theta_h_bins(), merl.theta_d_bins()[::TD_STEP], merl.phi_d_bins()[::PD_STEP]
    a, b, c = np.meshgrid(th, td, pd, indexing="ij")
    wi, wo = angles_to_directions(a.ravel(), np.zeros(a.size), b.ravel(), c.ravel())
    ok = (wi[:, 2] > 1e-6) & (wo[:, 2] > 1e-6)
    return Grid(
        th, td, pd, ok.reshape(a.shape), wi[ok], wo[ok], (wi[ok, 2] * wo[ok, 2]).astype(np.float64)
    )


@torch.no_grad()
def tabulate(flat: np.ndarray, grid: Grid, chunk: int = 20000) -> np.ndarray:
    """(K, 675) flat NBRDFs -> (K, V, 3) float32 f_r at the valid grid entries."""
    from training.autoencoder.metrics import shared_input_forward
    from training.conventions import directions_to_network_input

    x = torch.from_numpy(directions_to_network_input(grid.wi, grid.wo).astype(np.float32))
    w = torch.from_numpy(np.asarray(flat, np.float32))
    return torch.cat(
        [shared_input_forward(w, x[s : s + chunk]) for s in range(0, len(x), chunk)], 1
    ).numpy()


class PCABaseline:
    """Fit on (K, V, 3) training tables; ``reconstruct`` (M, V, 3) -> (M, V, 3)."""

    def __init__(self, grid: Grid, n_components: int = 32):
        self.grid, self.n_components = grid, n_components

    def _map(self, f: np.ndarray) -> np.ndarray:
        c = self.grid.cos_w[None, :, None]
        return np.log((f * c + EPS) / (self.ref * c + EPS)).astype(np.float32)

    def _unmap(self, m: np.ndarray) -> np.ndarray:
        c = self.grid.cos_w[None, :, None]
        f = ((self.ref * c + EPS) * np.exp(np.minimum(m, 30.0)) - EPS) / np.maximum(c, 1e-6)
        return np.maximum(f, 0.0).astype(np.float32)

    def fit(self, tables: np.ndarray) -> PCABaseline:
        self.ref = np.median(tables, axis=0).astype(np.float64)  # (V, 3)
        x = self._map(tables).reshape(len(tables), -1)
        self.mean = x.mean(0)
        x -= self.mean
        gram = (x @ x.T).astype(np.float64)
        evals, evecs = np.linalg.eigh(gram)
        order = np.argsort(evals)[::-1][: self.n_components]
        s = np.sqrt(np.maximum(evals[order], 1e-20))
        self.components = ((evecs[:, order].T @ x) / s[:, None].astype(np.float32)).astype(
            np.float32
        )  # (C, V*3) orthonormal rows
        self.explained = (evals[order] / evals.sum()).tolist()
        return self

    def coefficients(self, tables: np.ndarray) -> np.ndarray:
        x = self._map(tables).reshape(len(tables), -1) - self.mean
        return x @ self.components.T

    def reconstruct(self, tables: np.ndarray) -> np.ndarray:
        m = self.coefficients(tables) @ self.components + self.mean
        return self._unmap(m.reshape(tables.shape))


def table_fr(values: np.ndarray, grid: Grid):
    """FrFn (torch in, torch out) of K tables (K, V, 3) on ``grid``: trilinear lookup between
    bin positions, skipping entries below the horizon; returns (K, N, 3)."""
    k = len(values)
    full = np.zeros((k, *grid.shape, 3), np.float32)
    full[:, grid.valid] = values
    valid = grid.valid

    def fr(wi_t: torch.Tensor, wo_t: torch.Tensor) -> torch.Tensor:
        wi, wo = wi_t.double().numpy(), wo_t.double().numpy()
        th, _, td, pd = directions_to_angles(wi, wo)
        # theta_h: bins at (i/90)^2 pi/2 -> fractional index 90 sqrt(th / (pi/2))
        u = len(grid.theta_h) * np.sqrt(np.clip(th, 0, math.pi / 2) / (math.pi / 2))
        i0 = np.clip(np.floor(u).astype(int), 0, len(grid.theta_h) - 2)
        p0, p1 = grid.theta_h[i0], grid.theta_h[i0 + 1]
        wi1 = np.clip((th - p0) / (p1 - p0), 0, 1)
        v = np.clip(td, 0, math.pi / 2) / (grid.theta_d[1] - grid.theta_d[0])
        j0 = np.clip(np.floor(v).astype(int), 0, len(grid.theta_d) - 2)
        wj1 = np.clip(v - j0, 0, 1)
        w = np.mod(pd, math.pi) / (grid.phi_d[1] - grid.phi_d[0])
        n_pd = len(grid.phi_d)
        k0 = np.floor(w).astype(int) % n_pd
        wk1 = w - np.floor(w)
        k1 = (k0 + 1) % n_pd
        acc = np.zeros((k, len(th), 3))
        wsum = np.zeros(len(th))
        for ii, a in ((i0, 1 - wi1), (i0 + 1, wi1)):
            for jj, b in ((j0, 1 - wj1), (j0 + 1, wj1)):
                for kk, c in ((k0, 1 - wk1), (k1, wk1)):
                    wgt = a * b * c * valid[ii, jj, kk]
                    acc += wgt[None, :, None] * full[:, ii, jj, kk]
                    wsum += wgt
        ok = wsum > 1e-9
        out = np.where(ok[None, :, None], acc / np.where(ok, wsum, 1)[None, :, None], 0.0)
        up = (wi[:, 2] > 0) & (wo[:, 2] > 0)
        return torch.from_numpy((out * up[None, :, None]).astype(np.float32))

    return fr
