"""Function-preserving canonical form of NBRDF weights (the encoder's preprocessing).

Released NBRDFs were trained independently, so hidden unit j of one network has nothing to do
with unit j of another (matched-by-index first-layer rows have cosine ~0.06, optimally matched
~0.64). Two exact symmetries of a ReLU MLP are removed before encoding:

* scale: each hidden unit's incoming weights and bias are divided by their norm and its
  outgoing weights multiplied by it (ReLU is positively homogeneous);
* order: the hidden units of each layer are permuted to best match a reference network
  (Hungarian assignment on the cosine similarity of their normalised incoming weights; layer
  2 is matched after layer 1 has been reordered).

The network computes exactly the same f_r afterwards (up to float rounding). The autoencoder
uses the order only by default (``AEConfig.canonical_scale``): with the rescaling as well,
training collapsed to decoding one mean material for every input (measured, 120 epochs).
The output layer is not touched, so RGB-channel permutations commute with this. The
reference is a mean canonical network built by iterative matching (``fit_reference``),
stored in the checkpoint.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from training.weights import NetworkWeights


def _layers(flat: np.ndarray) -> list[list[np.ndarray]]:
    w = NetworkWeights.from_flat(np.asarray(flat, np.float64), (21, 21))
    return [[a.astype(np.float64), b.astype(np.float64)] for a, b in w.layers]


def _flat(layers: list[list[np.ndarray]]) -> np.ndarray:
    return np.concatenate([np.concatenate([w.ravel(), b]) for w, b in layers]).astype(np.float32)


def normalise_scale(layers: list[list[np.ndarray]]) -> None:
    """In place: unit-norm incoming (W row, b) for every hidden unit."""
    for j in range(len(layers) - 1):
        w, b = layers[j]
        s = np.sqrt((w**2).sum(1) + b**2)
        s = np.where(s > 1e-12, s, 1.0)
        layers[j] = [w / s[:, None], b / s]
        layers[j + 1][0] = layers[j + 1][0] * s[None, :]


def _incoming(layers, j) -> np.ndarray:
    w, b = layers[j]
    rows = np.concatenate([w, b[:, None]], 1)
    return rows / np.maximum(np.linalg.norm(rows, axis=1, keepdims=True), 1e-12)


def align(layers: list[list[np.ndarray]], ref: list[list[np.ndarray]]) -> None:
    """In place: permute hidden units layer by layer to match ``ref`` (both scale-normalised)."""
    for j in range(len(layers) - 1):
        sim = _incoming(layers, j) @ _incoming(ref, j).T  # (mine, ref)
        mine, theirs = linear_sum_assignment(-sim)
        order = mine[np.argsort(theirs)]  # ref unit r gets my unit order[r]
        w, b = layers[j]
        layers[j] = [w[order], b[order]]
        layers[j + 1][0] = layers[j + 1][0][:, order]


def canonicalise(flat: np.ndarray, reference: np.ndarray, scale: bool = True) -> np.ndarray:
    """(K, 675) or (675,) flat weights -> same shape, canonical form w.r.t. ``reference``
    (``scale=False``: hidden-unit order only; matching still uses normalised rows)."""
    x = np.asarray(flat, np.float32)
    single = x.ndim == 1
    x = x.reshape(-1, x.shape[-1])
    ref = _layers(reference)
    out = []
    for row in x:
        layers = _layers(row)
        if scale:
            normalise_scale(layers)
        align(layers, ref)
        out.append(_flat(layers))
    res = np.stack(out)
    return res[0] if single else res


def fit_reference(flats: np.ndarray, iterations: int = 5, scale: bool = True) -> np.ndarray:
    """(K, 675) training weights -> (675,) reference: start from the first network, then
    repeatedly align all to the reference and re-normalise their mean."""
    ref = _layers(flats[0])
    normalise_scale(ref)
    for _ in range(iterations):
        aligned = [_layers(c) for c in canonicalise(flats, _flat(ref), scale)]
        ref = [
            [np.mean([a[j][0] for a in aligned], 0), np.mean([a[j][1] for a in aligned], 0)]
            for j in range(len(ref))
        ]
        normalise_scale(ref)
    return _flat(ref)
