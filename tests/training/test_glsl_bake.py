"""``training.glsl.bake_weights``: the JS ``bakeWeights`` text transformation in Python.

Checked without a browser or a GL context: the const arrays parsed back as float32 are exactly
``pack_ubo``'s bytes, with the block's names, types and sizes; outside the block the shared
source is unchanged. Where ``node`` is installed the Python output is also compared byte for
byte with ``web/gl/shader_source.js`` ``bakeWeights`` itself."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest

from training import glsl
from training.weights import NetworkWeights

REPO = glsl.GLSL_PATH.parents[2]
CONST_RE = re.compile(r"const (mat4|vec4) (\w+)(?:\[(\d+)\])? = ([^;]*);")
NUM_RE = re.compile(r"-?\d+\.\d*(?:e[+-]\d+)?|-?\d+(?:e[+-]\d+)?")


def random_weights(hidden=(21, 21), seed=0, scale=0.5) -> NetworkWeights:
    rng = np.random.default_rng(seed)
    widths = (6, *hidden, 3)
    layers = [
        (
            rng.normal(0, scale, (o, i)).astype(np.float32),
            rng.normal(0, scale, o).astype(np.float32),
        )
        for i, o in zip(widths[:-1], widths[1:])
    ]
    return NetworkWeights(layers=layers)


def odd_values_weights() -> NetworkWeights:
    """Values that exercise every toPrecision(9) branch: exponents from -45 to +38, zeros of
    both signs, 9-digit integers, a decimal tie (10000.03125)."""
    w = random_weights(seed=3)
    special = np.array([0.0, -0.0, 1.0, -1.0, 123456789.0, 10000.03125, -10000.03125, 1e-6,
                        9.99999997e-7, 0.1, 3.4e38, -1e-45, 99999999.5, 1.5e9, 2.5e-7],
                       dtype=np.float32)  # fmt: skip
    (w1, b1), rest = w.layers[0], w.layers[1:]
    w1 = w1.copy()
    w1.flat[: len(special)] = special
    b1 = (b1 * np.float32(1e-8)).astype(np.float32)
    return NetworkWeights(layers=[(w1, b1), *rest])


def block_decls() -> list[tuple[str, str, str | None]]:
    body = glsl.BLOCK_RE.search(glsl.mlp_source()).group(1)
    decls = [d.strip() for d in body.split(";") if d.strip()]
    return [re.match(r"(mat4|vec4)\s+(\w+)\s*(?:\[([^\]]+)\])?$", d).groups() for d in decls]


def parse_consts(baked: str) -> tuple[list[tuple[str, str, int | None]], np.ndarray]:
    """The const declarations (type, name, size) and their values, in order, as float32."""
    decls, values = [], []
    for typ, name, count, body in CONST_RE.findall(baked):
        decls.append((typ, name, int(count) if count else None))
        items = re.findall(rf"{typ}\(([^()]*)\)", body)
        assert len(items) == (int(count) if count else 1)
        for item in items:
            nums = item.split(",")
            assert len(nums) == (16 if typ == "mat4" else 4)
            assert all(NUM_RE.fullmatch(x) for x in nums), item  # GLSL float literals
            assert all("." in x or "e" in x for x in nums)
            values += [float(x) for x in nums]
    return decls, np.asarray(values, dtype="<f4")


@pytest.mark.parametrize("hidden", [(21, 21), (8, 12), (4, 4)])
def test_baked_constants_parse_back_to_pack_ubo(hidden):
    w = random_weights(hidden)
    src = glsl.mlp_source()
    baked = glsl.bake_weights(src, w)
    defines = glsl.block_defines(hidden)
    decls, values = parse_consts(baked)
    expected = [(t, n, glsl.eval_int_expr(s, defines) if s else None) for t, n, s in block_decls()]
    assert decls == expected
    assert values.tobytes() == glsl.pack_ubo(w)
    # one source: everything outside the block is the shared file, character for character
    m = glsl.BLOCK_RE.search(src)
    assert baked.startswith(src[: m.start()]) and baked.endswith(src[m.end() :])
    assert "uniform NBRDFWeights" not in baked


def test_odd_values_round_trip_float32():
    w = odd_values_weights()
    baked = glsl.bake_weights(glsl.mlp_source(), w)
    _, values = parse_consts(baked)
    ubo = np.frombuffer(glsl.pack_ubo(w), "<f4")
    assert np.signbit(ubo).any() and (ubo == 0).any()
    # every float32 exactly, except that -0 is written 0 (as toPrecision does; equal in GLSL)
    assert values.tobytes() == np.where(ubo == 0, np.float32(0), ubo).astype("<f4").tobytes()
    assert "1.23456792e+8" not in baked and "123456792.0" in baked  # e = 8: fixed + ".0"
    assert "3.39999995e+38" in baked and "1.00000000e-6" not in baked  # 1e-6 is fixed
    assert "10000.0313" in baked  # the tie goes to the larger magnitude, as in JS


@pytest.mark.parametrize(
    "value,text",
    [(0.0, "0.00000000"), (-0.0, "0.00000000"), (1.0, "1.00000000"), (0.5, "0.500000000"),
     (123456789.0, "123456789"), (1e9, "1.00000000e+9"), (1e-7, "1.00000000e-7"),
     (1e-6, "0.00000100000000"), (-2.5, "-2.50000000"), (9.999999999, "10.0000000"),
     (10000.03125, "10000.0313")],
)  # fmt: skip
def test_to_precision9_is_javascripts(value, text):
    assert glsl.to_precision9(value) == text


def test_bake_errors():
    w = random_weights()
    with pytest.raises(ValueError, match="no NBRDFWeights"):
        glsl.bake_weights("void main() {}", w)
    ubo = np.frombuffer(glsl.pack_ubo(w), "<f4")
    with pytest.raises(ValueError, match="too short"):
        glsl.bake_weights(glsl.mlp_source(), ubo[:-8])
    with pytest.raises(ValueError, match="the block"):
        glsl.bake_weights(glsl.mlp_source(), np.concatenate([ubo, ubo[:4]]))
    with pytest.raises(ValueError, match="non-finite"):
        glsl.bake_weights(glsl.mlp_source(), np.where(np.arange(ubo.size) == 5, np.inf, ubo))
    with pytest.raises(ValueError, match="unknown name"):
        glsl.eval_int_expr("NB3 * 2", {"NBRDF_NB1": 6})
    with pytest.raises(ValueError, match="not an integer"):
        glsl.eval_int_expr("6 / 2", {})
    # the packed block alone, bytes or array, bakes the same as the NetworkWeights
    assert glsl.bake_weights(glsl.mlp_source(), glsl.pack_ubo(w)) == glsl.bake_weights(
        glsl.mlp_source(), w
    )


@pytest.mark.skipif(shutil.which("node") is None, reason="node is not installed")
@pytest.mark.parametrize("case", ["random", "odd", "small"])
def test_python_bake_is_byte_identical_to_the_js_bake(tmp_path, case):
    w = {"random": random_weights(), "odd": odd_values_weights(),
         "small": random_weights((4, 8), seed=2)}[case]  # fmt: skip
    module = tmp_path / "shader_source.mjs"  # .mjs: an ES module without a package.json
    shutil.copy(REPO / "web" / "gl" / "shader_source.js", module)
    script = (
        f"import {{ bakeWeights }} from {json.dumps(module.as_uri())};\n"
        "import { readFileSync } from 'node:fs';\n"
        "const a = JSON.parse(readFileSync(0, 'utf8'));\n"
        "process.stdout.write(bakeWeights(a.src, new Float32Array(a.ubo), a.defines));\n"
    )
    src = glsl.mlp_source()
    defines = glsl.block_defines(w.hidden)
    payload = {
        "src": src,
        "ubo": np.frombuffer(glsl.pack_ubo(w), "<f4").astype(float).tolist(),
        "defines": defines,
    }
    out = subprocess.run(
        ["node", "--input-type=module", "-e", script],
        input=json.dumps(payload),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout == glsl.bake_weights(src, w, defines)
