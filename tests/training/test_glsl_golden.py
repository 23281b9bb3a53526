"""The shared GLSL forward pass on a real EGL/moderngl context (Mesa llvmpipe on CPU) against
the golden vectors: one fragment per direction pair, read back as float32."""

from __future__ import annotations

import numpy as np
import pytest

from training import glsl, golden
from training.formats import nbrdf_json

moderngl = pytest.importorskip("moderngl")

VERT = """
in vec2 pos;
void main() { gl_Position = vec4(pos, 0.0, 1.0); }
"""
FRAG = """
uniform sampler2D dirs;   // row 0: wi, row 1: wo (RGB32F), one column per case
out vec4 color;
void main() {
    int i = int(gl_FragCoord.x);
    vec3 wi = texelFetch(dirs, ivec2(i, 0), 0).xyz;
    vec3 wo = texelFetch(dirs, ivec2(i, 1), 0).xyz;
    vec3 h, d;
    nbrdf_input(wi, wo, false, h, d);
    color = int(gl_FragCoord.y) == 0 ? vec4(nbrdf_fr(wi, wo, false), 1.0)
                                     : vec4(nbrdf_raw(h, d), 1.0);
}
"""


def test_glsl_matches_golden_vectors(ctx):
    doc = golden.load()
    weights = nbrdf_json.from_document(doc["nbrdf"])
    cases = doc["cases"]
    n = len(cases)
    dirs = np.zeros((2, n, 3), dtype=np.float32)
    dirs[0] = [c["wi"] for c in cases]
    dirs[1] = [c["wo"] for c in cases]
    prog = ctx.program(
        vertex_shader=glsl.header("gl330") + VERT,
        fragment_shader=glsl.header("gl330") + glsl.mlp_source() + FRAG,
    )
    ubo = ctx.buffer(glsl.pack_ubo(weights))
    prog["NBRDFWeights"].binding = 0
    ubo.bind_to_uniform_block(0)
    tex = ctx.texture((n, 2), 3, dirs.tobytes(), dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    tex.use(0)
    prog["dirs"].value = 0
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((n, 2), 4, dtype="f4")])
    fbo.use()
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
    ctx.vertex_array(prog, [(quad, "2f", "pos")]).render(moderngl.TRIANGLE_STRIP)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32).reshape(2, n, 4)
    fr = np.array([c["fr"] for c in cases])
    raw = np.array([c["raw"] for c in cases])
    np.testing.assert_allclose(out[0, :, :3], fr, rtol=2e-4, atol=2e-5)
    up = np.array([c["upper_hemisphere"] for c in cases])
    np.testing.assert_allclose(out[1, up, :3], raw[up], rtol=2e-4, atol=2e-5)


def test_pack_ubo_rejects_wrong_depth():
    from training.weights import NetworkWeights

    w = NetworkWeights.from_flat(np.zeros(6 * 8 + 8 + 8 * 3 + 3), hidden=(8,))
    with pytest.raises(ValueError, match="two hidden layers"):
        glsl.pack_ubo(w)
