"""The shared GLSL source of the MLP forward pass and its uniform-block packing (numpy only).

``training/glsl/nbrdf_mlp.glsl`` has no ``#version`` line: ``source(target)`` prepends
``#version 330`` (moderngl) or ``#version 300 es`` + ``precision highp float;`` (WebGL2).
``pack_ubo(weights)`` lays out the weights for the ``NBRDFWeights`` std140 block, as described
in the GLSL file's header: hidden widths padded to multiples of 4, mat4 blocks column-major
with column c, row r = W[4 o + r][4 i + c]. The browser does the same in ``web/gl/pack.js``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.weights import NetworkWeights

GLSL_PATH = Path(__file__).with_name("glsl") / "nbrdf_mlp.glsl"


def mlp_source() -> str:
    return GLSL_PATH.read_text()


def header(target: str, hidden: tuple[int, ...] = (21, 21)) -> str:
    """Version line (and precision for WebGL2) plus the block-count defines for ``hidden``."""
    if len(hidden) != 2:
        raise ValueError(f"the GLSL forward pass has two hidden layers, got hidden {hidden}")
    if target == "gl330":
        lines = ["#version 330"]
    elif target == "webgl2":
        lines = ["#version 300 es", "precision highp float;", "precision highp int;"]
    else:
        raise ValueError(f"unknown GLSL target {target!r} (gl330 or webgl2)")
    nb1, nb2 = (-(-h // 4) for h in hidden)
    return "\n".join([*lines, f"#define NBRDF_NB1 {nb1}", f"#define NBRDF_NB2 {nb2}"]) + "\n"


def _blocks(w: np.ndarray, n_out_blocks: int, n_in_blocks: int) -> np.ndarray:
    """(out, in) -> (n_out_blocks * n_in_blocks, 4, 4) column-major mat4s, zero padded."""
    pad = np.zeros((4 * n_out_blocks, 4 * n_in_blocks), dtype=np.float32)
    pad[: w.shape[0], : w.shape[1]] = w
    m = pad.reshape(n_out_blocks, 4, n_in_blocks, 4)  # (o, r, i, c)
    return m.transpose(0, 2, 3, 1).reshape(-1, 4, 4)  # [o * n_in + i][c][r]


def _bias(b: np.ndarray, n_blocks: int) -> np.ndarray:
    pad = np.zeros(4 * n_blocks, dtype=np.float32)
    pad[: b.shape[0]] = b
    return pad


def pack_ubo(weights: NetworkWeights) -> bytes:
    """NetworkWeights (6 -> h1 -> h2 -> 3) -> std140 bytes of the NBRDFWeights block."""
    if len(weights.layers) != 3:
        raise ValueError("the GLSL forward pass needs exactly two hidden layers")
    (w1, b1), (w2, b2), (w3, b3) = weights.layers
    nb1, nb2 = -(-w1.shape[0] // 4), -(-w2.shape[0] // 4)
    parts = [
        _blocks(w1, nb1, 2).ravel(),
        _bias(b1, nb1),
        _blocks(w2, nb2, nb1).ravel(),
        _bias(b2, nb2),
        _blocks(w3, 1, nb2).ravel(),
        _bias(b3, 1),
    ]
    return np.concatenate(parts).astype("<f4").tobytes()
