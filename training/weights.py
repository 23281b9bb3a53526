"""``NetworkWeights``: an NBRDF's weights in numpy, the hub every file format converts through.

Layout: ``layers[j] = (W, b)`` with ``W`` of shape (out, in) (torch layout, y = W x + b) and
``b`` of shape (out,), float32. Input 6 ("hd6" or "hd6-aniso", see ``training.conventions``),
output 3, activation ReLU between layers, ``max(exp(x) - 1, 0)`` at the end.
Flattening order: W1 row-major, b1, W2, b2, ... (see ``training.model``).

No torch here, so light command-line paths (``nbrdf info``, ``nbrdf convert``) stay fast.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class WeightsError(ValueError):
    """Weights that do not form a valid NBRDF (wrong shapes, NaN/Inf)."""


@dataclass
class NetworkWeights:
    layers: list[tuple[np.ndarray, np.ndarray]]
    """(W (out, in), b (out,)) float32 per layer, input to output"""
    anisotropic: bool = False
    """input "hd6-aniso" (h keeps phi_h) rather than "hd6" (phi_h = 0)"""
    name: str = ""
    source: str = ""
    """where the weights came from (database, file, command)"""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.layers = [
            (np.asarray(w, dtype=np.float32), np.asarray(b, dtype=np.float32))
            for w, b in self.layers
        ]
        self.validate()

    def validate(self, what: str = "weights") -> None:
        """Raise ``WeightsError`` naming the problem: layer chain 6 -> ... -> 3, finite values."""
        if len(self.layers) < 1:
            raise WeightsError(f"{what}: no layers")
        prev = 6
        for j, (w, b) in enumerate(self.layers):
            if w.ndim != 2 or b.ndim != 1:
                raise WeightsError(
                    f"{what}: layer {j} weight must be 2-D and bias 1-D, "
                    f"got shapes {w.shape} and {b.shape}"
                )
            if w.shape[1] != prev:
                raise WeightsError(
                    f"{what}: layer {j} weight has {w.shape[1]} inputs, expected {prev}"
                )
            if b.shape[0] != w.shape[0]:
                raise WeightsError(
                    f"{what}: layer {j} bias has {b.shape[0]} values, weight has "
                    f"{w.shape[0]} outputs"
                )
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
                raise WeightsError(f"{what}: layer {j} contains NaN or Inf")
            prev = w.shape[0]
        if prev != 3:
            raise WeightsError(f"{what}: last layer has {prev} outputs, expected 3 (RGB)")

    @property
    def hidden(self) -> tuple[int, ...]:
        return tuple(int(w.shape[0]) for w, _ in self.layers[:-1])

    @property
    def input_kind(self) -> str:
        return "hd6-aniso" if self.anisotropic else "hd6"

    @property
    def n_weights(self) -> int:
        return int(sum(w.size + b.size for w, b in self.layers))

    def flat(self) -> np.ndarray:
        """(P,) float32 in the documented flattening order."""
        return np.concatenate([np.concatenate([w.ravel(), b]) for w, b in self.layers])

    @classmethod
    def from_flat(
        cls, flat: np.ndarray, hidden: tuple[int, ...] = (21, 21), **kwargs
    ) -> NetworkWeights:
        flat = np.asarray(flat, dtype=np.float32).ravel()
        widths = (6, *hidden, 3)
        expected = sum(b * a + b for a, b in zip(widths[:-1], widths[1:]))
        if flat.size != expected:
            raise WeightsError(
                f"flat weights have {flat.size} values, expected {expected} for hidden {hidden}"
            )
        layers, pos = [], 0
        for a, b in zip(widths[:-1], widths[1:]):
            w = flat[pos : pos + a * b].reshape(b, a)
            pos += a * b
            layers.append((w, flat[pos : pos + b]))
            pos += b
        return cls(layers=layers, **kwargs)

    def raw(self, x: np.ndarray, dtype: type = np.float32) -> np.ndarray:
        """(N, 6) network input -> (N, 3) pre-activation output, computed in ``dtype``."""
        y = np.asarray(x, dtype=dtype)
        for j, (w, b) in enumerate(self.layers):
            y = y @ w.astype(dtype).T + b.astype(dtype)
            if j < len(self.layers) - 1:
                y = np.maximum(y, 0)
        return y

    def evaluate(self, x: np.ndarray, dtype: type = np.float32) -> np.ndarray:
        """(N, 6) network input -> (N, 3) f_r linear RGB = max(expm1(raw), 0)."""
        return np.maximum(np.expm1(self.raw(x, dtype)), 0)

    def fr(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        """(N, 3) wi, wo local frame -> (N, 3) f_r; zero below the horizon."""
        from training.conventions import directions_to_network_input

        x = directions_to_network_input(np.asarray(wi), np.asarray(wo), self.anisotropic)
        valid = (np.asarray(wi)[..., 2] > 0) & (np.asarray(wo)[..., 2] > 0)
        return self.evaluate(x) * valid[..., None]

    def permute_channels(self, perm: tuple[int, int, int]) -> NetworkWeights:
        """Same network with output channels reordered: out[c] = old[perm[c]]."""
        layers = list(self.layers)
        w, b = layers[-1]
        layers[-1] = (w[list(perm)], b[list(perm)])
        return NetworkWeights(layers, self.anisotropic, self.name, self.source, dict(self.extra))
