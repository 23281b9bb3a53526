"""Taking a material away: the MERL table (``weights?format=binary``), linear EXR renders
(``/api/render?format=exr``) and the GLSL function (``/api/materials/{name}/glsl``)."""

from __future__ import annotations

import io
import time

import numpy as np
import pytest

from training.formats import exr, merl, nbrdf_json
from training.weights import NetworkWeights

A = "blue-acrylic"


def test_merl_binary_is_the_tabulated_network_and_cached(client, tmp_path):
    start = time.perf_counter()
    r = client.get(f"/api/materials/{A}/weights?format=binary")
    first = time.perf_counter() - start
    assert r.status_code == 200
    assert r.headers["content-type"] == "application/octet-stream"
    assert f'filename="{A}.binary"' in r.headers["content-disposition"]
    assert len(r.content) == merl.FILE_BYTES == int(r.headers["content-length"])
    w = client.app.state.catalog.weights(A)
    assert r.content == merl.from_network(w).to_bytes()
    path = tmp_path / f"{A}.binary"
    path.write_bytes(r.content)
    table = merl.read(path)  # the reader takes it: other MERL tools will
    assert table.valid.sum() > 1_000_000
    start = time.perf_counter()
    again = client.get(f"/api/materials/{A}/weights?format=binary")
    assert again.content == r.content
    assert time.perf_counter() - start < first / 2  # served from the cache


def test_merl_binary_of_a_saved_material_follows_its_weights(client):
    w = client.app.state.catalog.weights(A)
    doc = nbrdf_json.to_document(w)
    assert (
        client.post("/api/library", json={"name": "merl-copy", "weights": doc}).status_code == 201
    )
    one = client.get("/api/materials/merl-copy/weights?format=binary")
    assert one.status_code == 200
    assert one.content == merl.from_network(w).to_bytes()
    assert client.delete("/api/library/merl-copy").status_code == 200
    brighter = NetworkWeights(
        [*w.layers[:-1], (w.layers[-1][0], w.layers[-1][1] + np.float32(0.1))], name="merl-copy"
    )
    doc = nbrdf_json.to_document(brighter)
    assert (
        client.post("/api/library", json={"name": "merl-copy", "weights": doc}).status_code == 201
    )
    two = client.get("/api/materials/merl-copy/weights?format=binary")
    assert two.content == merl.from_network(brighter).to_bytes() != one.content
    client.delete("/api/library/merl-copy")


def test_merl_binary_unknown_material_is_404(client):
    assert client.get("/api/materials/nothing-here/weights?format=binary").status_code == 404


@pytest.mark.parametrize("query", [f"material={A}", "analytic=ggx:alpha=0.2,kd=0.3,ks=0.5"])
def test_exr_render_holds_the_npy_render_bit_for_bit(client, query):
    base = f"/api/render?{query}&size=48&light_theta=30"
    npy = client.get(base + "&format=npy")
    r = client.get(base + "&format=exr")
    assert r.status_code == 200, r.text
    assert r.headers["content-type"] == "image/x-exr"
    assert r.headers["content-disposition"].endswith('.exr"')
    linear = np.load(io.BytesIO(npy.content))
    img = exr.from_bytes(r.content)
    assert img.dtype == np.float32 and img.shape == (48, 48, 3)
    np.testing.assert_array_equal(img.view(np.uint32), linear.view(np.uint32))
    assert img.max() > 0.05


def test_exr_render_post_matches_get(client):
    body = {"material": A, "size": 32, "light_theta": 45, "light_phi": 0, "exposure": 1}
    r = client.post("/api/render", json={**body, "format": "exr"})
    assert r.status_code == 200, r.text
    got = client.get(f"/api/render?material={A}&size=32&format=exr")
    np.testing.assert_array_equal(exr.from_bytes(r.content), exr.from_bytes(got.content))


def test_render_format_outside_the_list_is_422(client):
    r = client.get(f"/api/render?material={A}&format=tiff")
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["query", "format"]


# ----- GLSL -----

VERT = """
in vec2 pos;
void main() { gl_Position = vec4(pos, 0.0, 1.0); }
"""
FRAG = """
uniform sampler2D dirs;   // row 0: wi, row 1: wo (RGB32F), one column per pair
out vec4 color;
void main() {
    int i = int(gl_FragCoord.x);
    vec3 wi = texelFetch(dirs, ivec2(i, 0), 0).xyz;
    vec3 wo = texelFetch(dirs, ivec2(i, 1), 0).xyz;
    color = vec4(nbrdf_fr(wi, wo, false), 1.0);
}
"""


@pytest.fixture(scope="module")
def gl():
    moderngl = pytest.importorskip("moderngl")
    try:
        ctx = moderngl.create_standalone_context(backend="egl")
    except Exception as e:  # no EGL here
        pytest.skip(f"no EGL context ({e})")
    yield ctx
    assert ctx.error == "GL_NO_ERROR"
    ctx.release()


def _evaluate(ctx, text: str, prelude_lines: int, version: str, wi, wo) -> np.ndarray:
    """Compile the served text (its prelude replaced by ``version`` where asked) with a main
    that evaluates one pair per fragment; (n, 3) f_r read back as float32."""
    import moderngl

    lines = text.splitlines(keepends=True)
    comment = [ln for ln in lines if ln.startswith("//")][:4]
    body = "".join(lines[4 + prelude_lines :])
    defines = "".join(ln for ln in lines[4 : 4 + prelude_lines] if ln.startswith("#define"))
    n = len(wi)
    prog = ctx.program(
        vertex_shader=version + VERT,
        fragment_shader=version + defines + body + FRAG,
    )
    assert comment
    dirs = np.stack([wi, wo]).astype(np.float32)
    tex = ctx.texture((n, 2), 3, dirs.tobytes(), dtype="f4")
    tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
    tex.use(0)
    prog["dirs"].value = 0
    fbo = ctx.framebuffer(color_attachments=[ctx.texture((n, 2), 4, dtype="f4")])
    fbo.use()
    quad = ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], dtype="f4").tobytes())
    ctx.vertex_array(prog, [(quad, "2f", "pos")]).render(moderngl.TRIANGLE_STRIP)
    out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32).reshape(2, n, 4)
    return out[0, :, :3]


def _pairs(n: int = 64, seed: int = 0):
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(2, n, 3))
    v[..., 2] = np.abs(v[..., 2]) + 0.05
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    v[1, :8] = v[0, :8] * [-1, -1, 1]  # mirror pairs: the highlight
    return v[0], v[1]


def test_glsl_states_the_frame_and_bakes_the_weights(client):
    r = client.get(f"/api/materials/{A}/glsl")
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("text/plain")
    assert f'filename="{A}.webgl2.glsl"' in r.headers["content-disposition"]
    head = r.text.splitlines()[:4]
    assert head[0].startswith(f'// NBRDF "{A}"') and "anisotropic = false" in head[0]
    assert "n = +z" in head[1] and "wi points towards the light" in head[1]
    assert "wo towards the viewer" in head[1] and "away from the surface" in head[1]
    assert "linear RGB" in head[2] and "without the cosine" in head[2]
    assert r.text.splitlines()[4:7] == ["#version 300 es", "precision highp float;",
                                        "precision highp int;"]  # fmt: skip
    assert "uniform NBRDFWeights" not in r.text and "const mat4 W1[12]" in r.text
    gl330 = client.get(f"/api/materials/{A}/glsl?target=gl330")
    assert gl330.text.splitlines()[4] == "#version 330"
    assert gl330.text.splitlines()[5:7] == ["#define NBRDF_NB1 6", "#define NBRDF_NB2 6"]


def test_glsl_compiles_and_matches_the_network(client, gl):
    w = client.app.state.catalog.weights(A)
    wi, wo = _pairs()
    ref = w.fr(wi, wo)
    text = client.get(f"/api/materials/{A}/glsl?target=gl330").text
    got = _evaluate(gl, text, 3, "#version 330\n", wi, wo)
    np.testing.assert_allclose(got, ref, rtol=2e-4, atol=2e-5)
    assert ref.max() > 1.0  # the mirror pairs reach the highlight


def test_glsl_webgl2_text_compiles_as_glsl_es(client, gl):
    text = client.get(f"/api/materials/{A}/glsl").text
    wi, wo = _pairs(16, seed=1)
    es = "#version 300 es\nprecision highp float;\nprecision highp int;\n"
    try:
        got = _evaluate(gl, text, 5, es, wi, wo)
    except Exception as e:  # a desktop context without GLSL ES 3.00 (ARB_ES3_compatibility)
        if "version" in str(e).lower() and "not supported" in str(e).lower():
            pytest.skip(f"this GL context does not compile GLSL ES 3.00 ({e})")
        raise
    w = client.app.state.catalog.weights(A)
    # Mesa compiles GLSL ES on a desktop context with looser float rules: 0.7 % off at the
    # highlight peak (f_r ~ 500); the gl330 text of the same weights is within 3e-5 there
    np.testing.assert_allclose(got, w.fr(wi, wo), rtol=2e-2, atol=2e-5)


def test_glsl_errors(client):
    assert client.get("/api/materials/nothing-here/glsl").status_code == 404
    r = client.get(f"/api/materials/{A}/glsl?target=gles2")
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["query", "target"]
