"""Non-parametric factor microfacet model (NPF) after Bagher, Snyder and Nowrouzezahrai 2016,
"A Non-Parametric Factor Microfacet Model for Isotropic BRDFs" (ACM TOG 35(5)).

Model (conventions of ``training.conventions``: n = +z, wi to the light, f_r without cosine),
per RGB channel c::

    f_c(wi, wo) = kd_c / pi + D_c(theta_h) F_c(theta_d) G_c(theta_i) G_c(theta_o)
                              / (4 cos theta_i cos theta_o)

Every factor is a 1D table, linear between nodes: D at ``n_nodes`` (default 90) theta_h nodes
(pi/2) u^2, u uniform in [0, 1] (dense near the specular peak, the MERL spacing); F and G at
``n_nodes`` nodes uniform in [0, pi/2]. Nothing is assumed of the factors' shapes: D is not
normalised as a distribution, F need not be a Fresnel curve, G not a Smith term (G carries the
grazing fall-off). Scale is fixed by G_c(0) = 1 and by the mean of D_c over its nodes being 1
(F_c holds the specular scale). Memory: 4 bytes per float, 3 (3 n_nodes) + 3 = 813 floats,
3252 bytes (the paper's 3.2 KB).

Fit (``fit_npf``), per channel, on a seeded subset of a ``training.fit.dataset.TrainingSet``:
the paper's Eq. 1 linearised around the data (row weights cos_i / (1 + f cos_i)), reweighted
towards its L1 form from each step's residual (IRLS), minimised over kd and the three tables
together by damped Gauss-Newton (Levenberg-Marquardt): the product D F G G is linearised around
the current tables, each step is a non-negative least-squares solve of the (1 + 3 n_nodes)^2
normal equations, and the damping rises until the step lowers Eq. 1 (so the loss never rises;
``loss_by_iteration`` in the report). A small second-difference penalty per table lets nodes
that no pair reaches follow their neighbours. Start: F = G = 1, kd and D from one linear solve.

Simplifications w.r.t. the paper: our own fitting procedure (above, one start) rather than
theirs; per-channel D, F and G tables of 90 nodes each; no importance sampling (not needed for
evaluation).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from training.baselines.pairs import pair_subset
from training.conventions import half_diff_vectors
from training.loss import eq1_error, eq1_residual

HALF_PI = math.pi / 2
FACTORS = ("d", "f", "g")


def _check_nodes(n_nodes: int) -> None:
    if not isinstance(n_nodes, int | np.integer) or not 4 <= n_nodes <= 1024:
        raise ValueError(f"n_nodes must be an integer in 4..1024, got {n_nodes!r}")


def _hat(x: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """x (N,) in [0, 1] (node coordinate / (n - 1)) -> (left node j (N,), weight of j + 1 (N,))."""
    x = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0) * (n - 1)
    j = np.clip(np.floor(x).astype(int), 0, n - 2)
    return j, x - j


def _coords(wi: np.ndarray, wo: np.ndarray, n: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(N, 3) directions -> hat coordinates of theta_h ("d"), theta_d ("f"), theta_i, theta_o."""
    h, d = half_diff_vectors(wi, wo)
    theta_h = np.arccos(np.clip(h[..., 2], -1.0, 1.0))
    theta_d = np.arccos(np.clip(d[..., 2], -1.0, 1.0))
    theta_i = np.arccos(np.clip(wi[..., 2], -1.0, 1.0))
    theta_o = np.arccos(np.clip(wo[..., 2], -1.0, 1.0))
    return {
        "d": _hat(np.sqrt(np.clip(theta_h, 0.0, HALF_PI) / HALF_PI), n),
        "f": _hat(theta_d / HALF_PI, n),
        "gi": _hat(theta_i / HALF_PI, n),
        "go": _hat(theta_o / HALF_PI, n),
    }


def _interp(table: np.ndarray, coord: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """(n,) table at hat coordinates -> (N,)."""
    j, t = coord
    return table[j] * (1.0 - t) + table[j + 1] * t


@dataclass
class NPFBRDF:
    """Fitted NPF: D, F, G (n_nodes, 3) tables and kd (3,); ``fr`` of the BRDF protocol."""

    d: np.ndarray
    f: np.ndarray
    g: np.ndarray
    kd: np.ndarray
    name: str = "npf"
    anisotropic: bool = False

    def __post_init__(self) -> None:
        for key in FACTORS:
            v = np.asarray(getattr(self, key), dtype=np.float64)
            if v.ndim != 2 or v.shape[1] != 3:
                raise ValueError(f"{key} must have shape (n_nodes, 3), got {v.shape}")
            setattr(self, key, v)
        _check_nodes(len(self.d))
        if not len(self.d) == len(self.f) == len(self.g):
            raise ValueError(
                f"d, f, g need equal lengths, got {len(self.d)}, {len(self.f)}, {len(self.g)}"
            )
        self.kd = np.asarray(self.kd, dtype=np.float64).reshape(3)
        for key in (*FACTORS, "kd"):
            v = getattr(self, key)
            if not np.isfinite(v).all() or (v < 0).any():
                raise ValueError(f"{key} must be finite and >= 0")

    @property
    def n_floats(self) -> int:
        return self.d.size + self.f.size + self.g.size + self.kd.size

    def params(self) -> dict[str, list]:
        return {k: getattr(self, k).tolist() for k in (*FACTORS, "kd")}

    def fr(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        """(N, 3), (N, 3) -> (N, 3) linear RGB f_r, no cosine; 0 below the horizon."""
        wi = np.asarray(wi, dtype=np.float64)
        wo = np.asarray(wo, dtype=np.float64)
        co = _coords(wi, wo, len(self.d))
        ci, cw = wi[..., 2], wo[..., 2]
        up = (ci > 0) & (cw > 0)
        den = 4.0 * np.where(up, ci * cw, 1.0)
        out = np.empty((len(wi), 3))
        for c in range(3):
            spec = (
                _interp(self.d[:, c], co["d"])
                * _interp(self.f[:, c], co["f"])
                * _interp(self.g[:, c], co["gi"])
                * _interp(self.g[:, c], co["go"])
            )
            out[:, c] = self.kd[c] / math.pi + spec / den
        return np.where(up[:, None], out, 0.0)


def _design(parts: list[tuple[int, tuple[np.ndarray, np.ndarray], np.ndarray]], row, width):
    """Sparse (N, width) matrix: column 0 = row / pi (kd); each part (first column, hat
    coordinate, (N,) scale) adds row * scale * hat weights at its two nodes."""
    from scipy.sparse import csr_matrix

    n_rows = len(row)
    rows, cols, vals = [np.arange(n_rows)], [np.zeros(n_rows, int)], [row / math.pi]
    for first, (j, t), scale in parts:
        for node, weight in ((j, 1.0 - t), (j + 1, t)):
            rows.append(np.arange(n_rows))
            cols.append(first + node)
            vals.append(row * scale * weight)
    data = (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols)))
    return csr_matrix(data, shape=(n_rows, width))


def _solve(a, y, x_old, n: int, smooth: float, damping: float) -> np.ndarray:
    """argmin x >= 0 of ||a x - y||^2 + smooth * (second differences of each n-node table)^2
    + damping * ||diag(a^T a)^(1/2) (x - x_old)||^2 (Levenberg-Marquardt), by Cholesky of the
    normal equations and NNLS."""
    from scipy.optimize import nnls

    ata = (a.T @ a).toarray()
    aty = a.T @ y
    diff = np.diff(np.eye(n), 2, axis=0)  # (n - 2, n)
    pen = diff.T @ diff
    for first in range(1, len(ata), n):
        block = slice(first, first + n)
        ata[block, block] += smooth * (np.trace(ata[block, block]) / n + 1e-300) * pen
    diag = np.diag(ata).copy()
    ata[np.diag_indices_from(ata)] += damping * diag
    aty = aty + damping * diag * x_old
    ata += np.eye(len(ata)) * (1e-12 * np.trace(ata) + 1e-300)
    r = np.linalg.cholesky(ata).T
    return nnls(r, np.linalg.solve(r.T, aty), maxiter=50 * len(ata))[0]


def _eq1(model: NPFBRDF, wi: np.ndarray, wo: np.ndarray, cos: np.ndarray, target) -> float:
    return float(np.mean(eq1_residual(model.fr(wi, wo), cos[:, None], target)))


def fit_npf(
    train: Any,
    n: int = 40_000,
    n_nodes: int = 90,
    iterations: int = 30,
    smooth: float = 1e-4,
    seed: int = 0,
) -> tuple[NPFBRDF, dict]:
    """Fit the NPF model to (a seeded subset of ``n`` pairs of) the ``TrainingSet`` ``train``
    by ``iterations`` damped Gauss-Newton steps per channel. Returns the model and a report
    like ``fit_baseline``'s (loss = Eq. 1 on the subset)."""
    _check_nodes(n_nodes)
    if not isinstance(iterations, int | np.integer) or not 1 <= iterations <= 500:
        raise ValueError(f"iterations must be an integer in 1..500, got {iterations!r}")
    if not (np.isfinite(smooth) and smooth >= 0):
        raise ValueError(f"smooth must be finite and >= 0, got {smooth}")
    t0 = time.perf_counter()
    wi, wo, cos, target = pair_subset(train, n, seed)
    if not (np.isfinite(target).all() and np.isfinite(wi).all() and np.isfinite(wo).all()):
        raise ValueError("the training set contains NaN or Inf")
    keep = (wi[:, 2] > 1e-6) & (wo[:, 2] > 1e-6)
    wi, wo, cos, target = wi[keep], wo[keep], cos[keep], target[keep]
    f_true = np.expm1(target) / cos[:, None]
    co = _coords(wi, wo, n_nodes)
    den = 4.0 * wi[:, 2] * wo[:, 2]
    m = n_nodes
    first = {"d": 1, "f": 1 + m, "g": 1 + 2 * m}
    width = 1 + 3 * m
    history = np.zeros((iterations + 1, 3))
    x = np.zeros((3, width))

    def predict(xc: np.ndarray) -> tuple[np.ndarray, dict]:
        v = {
            "d": _interp(xc[first["d"] : first["d"] + m], co["d"]),
            "f": _interp(xc[first["f"] : first["f"] + m], co["f"]),
            "gi": _interp(xc[first["g"] : first["g"] + m], co["gi"]),
            "go": _interp(xc[first["g"] : first["g"] + m], co["go"]),
        }
        return xc[0] / math.pi + v["d"] * v["f"] * v["gi"] * v["go"] / den, v

    def loss(pred: np.ndarray, c: int) -> float:
        return float(np.mean(eq1_residual(np.maximum(pred, 0.0), cos, target[:, c])))

    for c in range(3):
        y = f_true[:, c]
        w = cos / (1.0 + y * cos)  # d log(1 + f cos) / d f: linearised Eq. 1
        # start: F = G = 1, then kd and D by one linear solve
        xc = np.ones(width)
        xc[0] = 0.0
        ones = np.ones(len(y))
        a = _design([(first["d"], co["d"], ones / den)], w, width)
        xc = _solve(a, w * y, xc, m, smooth, 0.0)
        xc[first["f"] :] = 1.0
        pred, v = predict(xc)
        history[0, c] = loss(pred, c)
        damping = 1e-3
        for it in range(iterations):
            # IRLS weight towards the L1 form of Eq. 1, from the current residual
            r = eq1_error(np.maximum(pred, 0.0), y, cos)
            row = w / np.sqrt(np.maximum(r, 1e-4))
            p_old = v["d"] * v["f"] * v["gi"] * v["go"] / den
            # D F Gi Go ~ sum over the four factors of (new factor) (old others) - 3 (old)
            parts = [
                (first["d"], co["d"], v["f"] * v["gi"] * v["go"] / den),
                (first["f"], co["f"], v["d"] * v["gi"] * v["go"] / den),
                (first["g"], co["gi"], v["d"] * v["f"] * v["go"] / den),
                (first["g"], co["go"], v["d"] * v["f"] * v["gi"] / den),
            ]
            a = _design(parts, row, width)
            for _ in range(8):  # raise the damping until the step lowers the loss
                cand = _solve(a, row * (y + 3.0 * p_old), xc, m, smooth, damping)
                cand_pred, cand_v = predict(cand)
                if loss(cand_pred, c) <= history[it, c]:
                    xc, pred, v = cand, cand_pred, cand_v
                    damping = max(damping / 3.0, 1e-6)
                    break
                damping *= 10.0
            history[it + 1, c] = loss(pred, c)
        x[c] = xc
    tables = {k: x[:, first[k] : first[k] + m].T.copy() for k in FACTORS}
    # fix the scale: G(0) = 1 (D takes G(0)^2), mean of D over its nodes = 1 (F takes it)
    g0 = np.where(tables["g"][0] > 0, tables["g"][0], 1.0)
    tables["g"] /= g0
    tables["d"] *= g0**2
    dm = np.where(tables["d"].mean(0) > 0, tables["d"].mean(0), 1.0)
    tables["d"] /= dm
    tables["f"] *= dm
    model = NPFBRDF(tables["d"], tables["f"], tables["g"], x[:, 0])
    loss_final = _eq1(model, wi, wo, cos, target)
    report = {
        "model": "npf",
        "cite": "Bagher et al. 2016",
        "n_params": model.n_floats,
        "memory_bytes": 4 * model.n_floats,
        "loss": loss_final,
        "loss_by_iteration": history.mean(1).tolist(),
        "start_losses": [loss_final],
        "start_spread": 0.0,
        "failed_starts": 0,
        "params": model.params(),
        "seconds": round(time.perf_counter() - t0, 2),
    }
    return model, report
