"""The shared GLSL sources (``training/glsl/``) and the MLP's uniform-block packing (numpy only).

Every file of ``training/glsl/`` is used as is by both the server (moderngl) and the browser
(WebGL2, which fetches it from ``/glsl/<name>``): ``nbrdf_mlp.glsl`` (the MLP forward pass),
``sphere_frame.glsl`` (the sphere image's per-pixel shading frame), ``ggx.glsl`` (GGX
microfacets: the analytic BRDF, visible-normal sampling and its pdf) and ``sky.glsl`` (the
procedural environment). ``SHARED`` names them; ``shared_source(name)`` reads one.

The files have no ``#version`` line: ``header(target)`` gives ``#version 330`` (moderngl) or
``#version 300 es`` + ``precision highp float;`` (WebGL2).
``pack_ubo(weights)`` lays out the weights for the ``NBRDFWeights`` std140 block, as described
in the GLSL file's header: hidden widths padded to multiples of 4, mat4 blocks column-major
with column c, row r = W[4 o + r][4 i + c]. The browser does the same in ``web/gl/pack.js``.

``bake_weights(src, weights)`` is the documented text transformation of
``web/gl/shader_source.js`` ``bakeWeights``: the ``uniform NBRDFWeights { ... };`` block becomes
``const`` arrays with the same names, types and sizes, filled in std140 order from
``pack_ubo``, every value printed like JavaScript's ``Number.prototype.toPrecision(9)`` (9
significant digits round-trip float32 exactly; ties rounded away from zero, ``-0`` printed as
``0``), a literal without ``.`` or ``e`` getting ``.0``. The output is byte-identical to the
JS function's for the same source, packed values and defines. The MLP itself stays the one
shared source: only the weight declarations change (one compiled program per material).
"""

from __future__ import annotations

import ast
import operator
import re
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path
from typing import Literal

import numpy as np

from training.weights import NetworkWeights

GLSL_DIR = Path(__file__).with_name("glsl")
GLSL_PATH = GLSL_DIR / "nbrdf_mlp.glsl"
SHARED = ("nbrdf_mlp.glsl", "sphere_frame.glsl", "ggx.glsl", "sky.glsl")
"""the shared GLSL files, by name in ``GLSL_DIR`` (what the server serves at ``/glsl/<name>``)"""


def shared_path(name: str) -> Path:
    """The path of the shared GLSL file ``name`` (one of ``SHARED``); KeyError for others."""
    if name not in SHARED:
        raise KeyError(f"no shared GLSL file {name!r} (one of {', '.join(SHARED)})")
    return GLSL_DIR / name


def shared_source(name: str) -> str:
    """The text of the shared GLSL file ``name`` (one of ``SHARED``)."""
    return shared_path(name).read_text()


def mlp_source() -> str:
    return GLSL_PATH.read_text()


Target = Literal["gl330", "webgl2"]
"""a GLSL dialect: desktop GL 3.3 (moderngl) or WebGL2 (GLSL ES 3.00)"""


def header(target: Target, hidden: tuple[int, ...] = (21, 21)) -> str:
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


BLOCK_RE = re.compile(r"layout\s*\(\s*std140\s*\)\s*uniform\s+NBRDFWeights\s*\{([^}]*)\}\s*;")
"""the uniform block in the shared source (the JS ``BLOCK_RE``)"""
_DECL_RE = re.compile(r"^(mat4|vec4)\s+(\w+)\s*(?:\[([^\]]+)\])?$")
_NINE = Decimal("1.00000000")
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul}


def block_defines(hidden: tuple[int, ...]) -> dict[str, int]:
    """The ``NBRDF_NB1`` / ``NBRDF_NB2`` values ``header`` writes for ``hidden``."""
    nb1, nb2 = (-(-h // 4) for h in hidden)
    return {"NBRDF_NB1": nb1, "NBRDF_NB2": nb2}


def eval_int_expr(expr: str, defines: dict[str, int]) -> int:
    """An integer expression of literals, ``defines`` names, ``+ - *`` and parentheses (the JS
    ``evalIntExpr``); ValueError for anything else."""

    def name(m: re.Match) -> str:
        if m.group(0) not in defines:
            raise ValueError(f"unknown name {m.group(0)} in {expr!r}")
        return str(int(defines[m.group(0)]))

    text = re.sub(r"[A-Za-z_]\w*", name, expr)
    if not re.fullmatch(r"[\d\s+\-*()]+", text):
        raise ValueError(f"not an integer expression: {expr!r}")

    def ev(node: ast.AST) -> int:
        if isinstance(node, ast.Constant) and type(node.value) is int:
            return node.value
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](ev(node.operand))
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](ev(node.left), ev(node.right))
        raise ValueError(f"not an integer expression: {expr!r}")

    return ev(ast.parse(text.strip(), mode="eval").body)


def to_precision9(v: float) -> str:
    """``Number(v).toPrecision(9)`` of JavaScript (ECMA-262 Number.prototype.toPrecision) for a
    finite v: 9 significant digits of the exact binary value, a tie going to the larger
    magnitude; fixed notation for exponents -6 .. 8, else ``d.dddddddde+X``."""
    if not np.isfinite(v):
        raise ValueError(f"cannot bake the non-finite value {v}")
    if v == 0:
        return "0.00000000"  # also -0 (toPrecision drops its sign)
    sign, d = ("-", Decimal(-v)) if v < 0 else ("", Decimal(v))
    e = d.adjusted()
    m = d.scaleb(-e).quantize(_NINE, rounding=ROUND_HALF_UP)
    if m >= 10:  # 9.999999995 -> 10.0000000: one more digit before the point
        e += 1
        m = d.scaleb(-e).quantize(_NINE, rounding=ROUND_HALF_UP)
    digits = str(m).replace(".", "")  # 9 digits
    if e < -6 or e >= 9:
        return f"{sign}{digits[0]}.{digits[1:]}e{'+' if e >= 0 else '-'}{abs(e)}"
    if e >= 8:
        return sign + digits
    if e >= 0:
        return f"{sign}{digits[: e + 1]}.{digits[e + 1 :]}"
    return f"{sign}0.{'0' * (-e - 1)}{digits}"


def _lit(v: float) -> str:
    s = to_precision9(v)
    return s if "." in s or "e" in s else s + ".0"


def bake_weights(
    src: str, weights: NetworkWeights | np.ndarray | bytes, defines: dict[str, int] | None = None
) -> str:
    """Replace the NBRDFWeights uniform block of ``src`` by ``const`` arrays holding the packed
    weights (the module docstring; the JS ``bakeWeights``). ``weights``: NetworkWeights (packed
    with ``pack_ubo``, defines from its hidden widths) or the packed float32 block itself
    (then ``defines`` gives NBRDF_NB1 / NBRDF_NB2; default those of hidden (21, 21))."""
    if isinstance(weights, NetworkWeights):
        ubo = np.frombuffer(pack_ubo(weights), dtype="<f4")
        defines = defines if defines is not None else block_defines(weights.hidden)
    else:
        if isinstance(weights, bytes | bytearray | memoryview):
            ubo = np.frombuffer(bytes(weights), dtype="<f4")
        else:
            ubo = np.asarray(weights, dtype="<f4").ravel()
        defines = defines if defines is not None else block_defines((21, 21))
    block = BLOCK_RE.search(src)
    if block is None:
        raise ValueError("the shader has no NBRDFWeights uniform block to bake")
    values = ubo.astype(np.float64).tolist()
    pos = 0
    decls = []
    for decl in (d.strip() for d in block.group(1).split(";")):
        if not decl:
            continue
        m = _DECL_RE.match(decl)
        if m is None:
            raise ValueError(f"cannot bake the uniform declaration {decl!r}")
        typ, name, size = m.groups()
        width = 16 if typ == "mat4" else 4
        count = 1 if size is None else eval_int_expr(size, defines)
        items = []
        for _ in range(count):
            if pos + width > len(values):
                raise ValueError(f"weights too short for {name}")
            items.append(f"{typ}({','.join(_lit(v) for v in values[pos : pos + width])})")
            pos += width
        if size is None:
            decls.append(f"const {typ} {name} = {items[0]};")
        else:
            body = ",\n  ".join(items)
            decls.append(f"const {typ} {name}[{count}] = {typ}[{count}]({body});")
    if pos != len(values):
        raise ValueError(f"weights have {len(values)} floats, the block {pos}")
    return src[: block.start()] + "\n".join(decls) + src[block.end() :]
