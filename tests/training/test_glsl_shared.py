"""The shading GLSL shared by the server and the browser (``training/glsl/``: the sphere frame,
GGX, the sky) is written once: the server's shaders and the browser's include the files and
define none of their functions themselves, and on a real EGL/moderngl context (Mesa llvmpipe
on CPU) each file computes what its torch/numpy reference does."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch

from server.render import shaders
from tests.support import REPO
from training import glsl

SHARED_FUNCTIONS = {
    "sphere_frame.glsl": ["bool sphere_frame(", "vec3 to_local("],
    "ggx.glsl": [
        "const float PI",
        "float ggx_d(",
        "vec3 ggx_fr(",
        "vec3 ggx_sample_vndf(",
        "float ggx_vndf_pdf(",
    ],
    "sky.glsl": ["vec3 environment("],
}


def test_every_shared_file_is_served_and_defines_its_functions():
    assert set(SHARED_FUNCTIONS) | {"nbrdf_mlp.glsl"} == set(glsl.SHARED)
    for name, functions in SHARED_FUNCTIONS.items():
        src = glsl.shared_source(name)
        assert not any(line.startswith("#version") for line in src.splitlines())
        for fn in functions:
            assert src.count(fn) == 1, f"{name}: {fn}"


def test_server_shaders_include_the_shared_files_verbatim():
    frame = glsl.shared_source("sphere_frame.glsl")
    assert frame in shaders.nbrdf_fragment((21, 21))
    assert frame in shaders.ggx_fragment()
    assert glsl.shared_source("ggx.glsl") in shaders.ggx_fragment()
    for text in (shaders.SPHERE_MAIN.replace(frame, ""), shaders.GGX_MATERIAL):
        for functions in SHARED_FUNCTIONS.values():
            assert not any(fn in text for fn in functions)


def test_browser_shaders_define_none_of_the_shared_functions():
    js = (REPO / "web/gl/sphere_shaders.js").read_text()
    for functions in SHARED_FUNCTIONS.values():
        for fn in functions:
            assert fn not in js, fn
    named = set(re.findall(r'"(\w+\.glsl)"', js))
    assert named == set(SHARED_FUNCTIONS)


moderngl = pytest.importorskip("moderngl")

VERT = "in vec2 pos;\nvoid main() { gl_Position = vec4(pos, 0.0, 1.0); }\n"
PAIRS = """
uniform sampler2D dirs;   // row 0: wi, row 1: wo (RGB32F), one column per pair
uniform float alpha;
uniform vec3 kd;
uniform vec3 ks;
out vec4 color;
void main() {
    int i = int(gl_FragCoord.x), row = int(gl_FragCoord.y);
    vec3 wi = texelFetch(dirs, ivec2(i, 0), 0).xyz, wo = texelFetch(dirs, ivec2(i, 1), 0).xyz;
    if (row == 0) color = vec4(ggx_fr(wi, wo, alpha, kd, ks), 1.0);
    else if (row == 1) color = vec4(ggx_vndf_pdf(wi, wo, alpha), 0.0, 0.0, 1.0);
    else color = vec4(environment(wi), 1.0);
}
"""
FRAME = """
uniform float size;
uniform int which;   // 0: n, 1: t, 2: b, 3: to_local(+z)
out vec4 color;
void main() {
    vec3 n, t, b;
    if (!sphere_frame(size, n, t, b)) { color = vec4(0.0); return; }
    vec3 v = which == 0 ? n : which == 1 ? t : which == 2 ? b : to_local(vec3(0, 0, 1), n, t, b);
    color = vec4(v, 1.0);
}
"""


def _draw(ctx, frag: str, width: int, height: int, uniforms: dict, textures=()) -> np.ndarray:
    """(height, width, 4) float32 of one full-screen pass, rows bottom first."""
    prog = ctx.program(vertex_shader=glsl.header("gl330") + VERT, fragment_shader=frag)
    for k, v in uniforms.items():
        prog[k].value = v
    for unit, tex in enumerate(textures):
        tex.use(unit)
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((width, height), 4, dtype="f4")])
    fbo.use()
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
    ctx.vertex_array(prog, [(quad, "2f", "pos")]).render(moderngl.TRIANGLE_STRIP)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
    return out.reshape(height, width, 4)


def _upper(n: int, rng) -> np.ndarray:
    z = rng.uniform(0.05, 1.0, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def test_ggx_and_sky_match_their_references(ctx):
    from training.analytic import ggx_fr
    from training.importance.samplers import GGXMix
    from training.render import environment_radiance

    rng = np.random.default_rng(7)
    n, alpha, kd, ks = 512, 0.3, (0.5, 0.2, 0.1), (0.04, 0.5, 0.9)
    wi, wo = _upper(n, rng), _upper(n, rng)
    wi[: n // 4] = rng.normal(size=(n // 4, 3))  # the sky: every direction, below y = 0 too
    wi[: n // 4] /= np.linalg.norm(wi[: n // 4], axis=-1, keepdims=True)
    dirs = np.stack([wi, wo]).astype(np.float32)  # (2, n, 3)
    wi, wo = dirs.astype(np.float64)
    tex = ctx.texture((n, 2), 3, dirs.tobytes(), dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    frag = (
        glsl.header("gl330")
        + glsl.shared_source("ggx.glsl")
        + glsl.shared_source("sky.glsl")
        + PAIRS
    )
    out = _draw(ctx, frag, n, 3, {"dirs": 0, "alpha": alpha, "kd": kd, "ks": ks}, [tex])
    np.testing.assert_allclose(out[0, :, :3], ggx_fr(wi, wo, alpha, kd, ks), rtol=2e-4, atol=1e-6)
    pdf = GGXMix(alpha, 0.5).lobe_pdf(torch.from_numpy(wi), torch.from_numpy(wo)).numpy()
    up = wi[:, 2] > 0
    np.testing.assert_allclose(out[1, up, 0], pdf[up], rtol=2e-4, atol=1e-6)
    sky = environment_radiance(torch.from_numpy(wi)).numpy()
    np.testing.assert_allclose(out[2, :, :3], sky, rtol=2e-4, atol=1e-5)


def test_sphere_frame_matches_sphere_geometry(ctx):
    from training.render import sphere_geometry

    size = 48
    geom = sphere_geometry(size, torch.float64)
    frag = glsl.header("gl330") + glsl.shared_source("sphere_frame.glsl") + FRAME
    want = [geom.normal, geom.tangent, geom.bitangent, geom.to_local(torch.tensor([0.0, 0, 1]))]
    for which, ref in enumerate(want):
        img = _draw(ctx, frag, size, size, {"size": float(size), "which": which})[::-1]
        np.testing.assert_array_equal(img[..., 3] > 0, geom.mask.numpy())
        np.testing.assert_allclose(img[geom.mask.numpy()][:, :3], ref.numpy(), atol=2e-6)
