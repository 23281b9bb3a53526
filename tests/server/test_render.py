"""Golden images: the moderngl render (real EGL context) equals the torch reference render
(``training.render.render_directional`` in float64) of the same material.

Stated tolerance: linear radiance within rtol 2e-4, atol 1e-5 at every pixel (measured on
llvmpipe: relative error <= 4e-5 where L > 0.01); the PNG within 1 level of 255 of
round(255 to_display(L_torch)) (rounding boundaries)."""

from __future__ import annotations

import io

import numpy as np
import pytest
import torch
from PIL import Image

from training import render as R
from training.analytic import ggx_fr
from training.formats import keras_h5, nbrdf_json

GOLDEN = [  # material, size, light_theta, light_phi, exposure
    ("blue-acrylic", 48, 45.0, 0.0, 1.0),
    ("chrome", 40, 70.0, -120.0, 2.0),
    ("gold-metallic-paint", 32, 20.0, 90.0, 0.5),
]


def torch_reference(flat: np.ndarray, size: int, theta: float, phi: float, ex: float):
    geom = R.sphere_geometry(size, dtype=torch.float64)
    fr = R.nbrdf_fr(torch.tensor(flat, dtype=torch.float64)[None])
    return R.render_directional(fr, geom, theta, phi, ex)[0].numpy()


def npy(r) -> np.ndarray:
    assert r.status_code == 200, r.text
    return np.load(io.BytesIO(r.content))


@pytest.mark.parametrize("name,size,theta,phi,ex", GOLDEN)
def test_render_equals_torch_reference(client, settings, name, size, theta, phi, ex):
    q = f"material={name}&size={size}&light_theta={theta}&light_phi={phi}&exposure={ex}"
    img = npy(client.get(f"/api/render?{q}&format=npy"))
    assert img.dtype == np.float32 and img.shape == (size, size, 3)
    w = keras_h5.read(settings.data_dir / "nbrdf" / "merl" / f"{name}.h5")
    ref = torch_reference(w.flat(), size, theta, phi, ex)
    assert ref.max() > 0.05  # a lit sphere, not an all-black image
    np.testing.assert_allclose(img, ref, rtol=2e-4, atol=1e-5)
    png = client.get(f"/api/render?{q}")
    assert png.status_code == 200 and png.headers["content-type"] == "image/png"
    u8 = np.asarray(Image.open(io.BytesIO(png.content)).convert("RGB")).astype(int)
    ref_u8 = np.round(R.to_display(torch.from_numpy(ref)).numpy() * 255).astype(int)
    assert np.abs(u8 - ref_u8).max() <= 1
    assert u8[0, 0].tolist() == [0, 0, 0]  # black background


def test_ggx_render_equals_torch_reference(client):
    spec = "ggx:alpha=0.15,kd=0.5/0.2/0.1,ks=0.04"
    img = npy(client.get(f"/api/render?analytic={spec}&size=40&light_theta=30&format=npy"))
    geom = R.sphere_geometry(40, dtype=torch.float64)
    kd = torch.tensor([0.5, 0.2, 0.1], dtype=torch.float64)
    ks = torch.full((3,), 0.04, dtype=torch.float64)
    ref = R.render_directional(lambda wi, wo: ggx_fr(wi, wo, 0.15, kd, ks), geom, 30.0).numpy()
    np.testing.assert_allclose(img, ref, rtol=2e-4, atol=1e-5)


def test_post_render_with_weights_equals_get(client):
    doc = client.get("/api/materials/chrome/weights").json()
    body = {"weights": doc, "size": 32, "light_theta": 60, "format": "npy"}
    a = npy(client.post("/api/render", json=body))
    b = npy(client.get("/api/render?material=chrome&size=32&light_theta=60&format=npy"))
    np.testing.assert_array_equal(a, b)


def test_render_cache_hits_on_repeat(client):
    before = client.get("/api/health").json()["render_cache"]
    for _ in range(2):
        assert client.get("/api/render?material=nickel&size=24").status_code == 200
    after = client.get("/api/health").json()["render_cache"]
    assert after["misses"] == before["misses"] + 1
    assert after["hits"] == before["hits"] + 1


def test_light_below_the_horizon_is_black_on_the_far_side(client):
    img = npy(client.get("/api/render?material=blue-acrylic&size=32&light_theta=90&format=npy"))
    assert img[:, :15].max() == 0  # x < 0: n.l < 0 for a light along +x
    assert img[:, 17:].max() > 0


@pytest.mark.parametrize(
    "query,msg",
    [
        ("material=chrome&size=5000", "over the limit"),
        ("material=chrome&size=0", "greater than or equal"),
        ("material=chrome&light_theta=nan", "finite"),
        ("size=32", "exactly one of"),
        ("material=chrome&analytic=ggx", "exactly one of"),
        ("analytic=lambert:albedo=0.5", "ggx only"),
        ("analytic=ggx:alpha=-1", "alpha"),
    ],
)
def test_render_bad_parameters_are_422(client, query, msg):
    r = client.get(f"/api/render?{query}")
    assert r.status_code == 422
    assert msg in str(r.json()["detail"])


def test_non_finite_radiance_is_shown_black_or_white():
    from server.render.service import to_display_u8

    lin = np.array([[[np.nan, np.inf, -np.inf], [0.5, 2.0, -1.0]]], dtype=np.float32)
    u8 = to_display_u8(lin)
    assert u8.tolist() == [[[0, 255, 0], [round(255 * 0.5 ** (1 / 2.2)), 255, 0]]]


def test_render_unknown_material_is_404(client):
    assert client.get("/api/render?material=unobtainium").status_code == 404


def test_post_render_rejects_bad_bodies(client):
    r = client.post("/api/render", json={"size": 16})
    assert r.status_code == 422 and "exactly one of" in r.json()["detail"]
    doc = client.get("/api/materials/chrome/weights").json()
    doc["layers"][0]["bias"][0] = "x"
    r = client.post("/api/render", json={"weights": doc, "size": 16})
    assert r.status_code == 422 and "invalid weights" in r.json()["detail"]
    doc = nbrdf_json.to_document(keras_h5.read(client.app.state.catalog.library.get("chrome").path))
    r = client.post("/api/render", json={"weights": doc, "size": 16, "surprise": 1})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "surprise"]


def test_concurrent_renders_are_serialised_and_correct(client):
    """16 renders from 8 threads at once on the one GL context: each equals its serial render."""
    from concurrent.futures import ThreadPoolExecutor

    from server.render.gl import RenderParams

    renders = client.app.state.renders
    w = client.app.state.catalog.weights("blue-acrylic")
    params = [RenderParams(size=24, light_theta=float(t)) for t in range(5, 85, 5)]
    with ThreadPoolExecutor(8) as pool:
        images = list(pool.map(lambda p: renders.renderer_call(w, p), params))
    for p, img in zip(params, images):
        np.testing.assert_array_equal(img, renders.renderer_call(w, p))


def test_server_gl_context_reproduces_the_golden_vectors(client):
    """The render service's own context and GL thread, one fragment per golden direction pair."""
    from training import golden

    doc = golden.load()
    w = nbrdf_json.from_document(doc["nbrdf"])
    wi = np.array([c["wi"] for c in doc["cases"]], dtype=np.float32)
    wo = np.array([c["wo"] for c in doc["cases"]], dtype=np.float32)
    renders = client.app.state.renders
    fr = renders._run(renders.renderer.evaluate_pairs, w, wi, wo)
    ref = np.array([c["fr"] for c in doc["cases"]])
    np.testing.assert_allclose(fr, ref, rtol=2e-4, atol=2e-5)
    assert (ref > 0).sum() > 100  # mostly lit pairs, not a trivially zero comparison


@pytest.mark.parametrize("name,size,theta,phi,ex", GOLDEN)
def test_baked_program_equals_uniform_block_and_torch(client, settings, name, size, theta, phi, ex):
    """The weights baked into the program as constants (``glsl.bake_weights``) draw the image of
    the uniform-block program within float32 rounding, and both match the torch reference."""
    from server.render.gl import RenderParams

    renders = client.app.state.renders
    w = client.app.state.catalog.weights(name)
    p = RenderParams(size=size, light_theta=theta, light_phi=phi, exposure=ex)
    uniform = renders.renderer_call(w, p, "uniform")
    baked = renders.renderer_call(w, p, "baked")
    np.testing.assert_allclose(baked, uniform, rtol=1e-5, atol=1e-6)
    ref = torch_reference(w.flat(), size, theta, phi, ex)
    np.testing.assert_allclose(baked, ref, rtol=2e-4, atol=1e-5)


def test_baked_program_reproduces_the_golden_vectors(client):
    from training import golden

    doc = golden.load()
    w = nbrdf_json.from_document(doc["nbrdf"])
    wi = np.array([c["wi"] for c in doc["cases"]], dtype=np.float32)
    wo = np.array([c["wo"] for c in doc["cases"]], dtype=np.float32)
    renders = client.app.state.renders
    fr = renders._run(renders.renderer.evaluate_pairs, w, wi, wo, True)
    ref = np.array([c["fr"] for c in doc["cases"]])
    np.testing.assert_allclose(fr, ref, rtol=2e-4, atol=2e-5)


@pytest.fixture
def small_program_cache():
    """A render service of its own (own GL thread and context): 2 baked programs, bake after
    2048 pixels (two 32 px renders), no image cache."""
    from server.render.service import RenderService

    svc = RenderService(cache_items=0, baked_programs=2, bake_after_pixels=2048)
    if not svc.available:
        pytest.skip(f"no GL context: {svc.error}")
    yield svc
    assert svc._run(svc.renderer.check) == "GL_NO_ERROR"
    svc.close()


def test_program_cache_policy_and_eviction(client, small_program_cache):
    from server.render.gl import RenderParams

    svc = small_program_cache
    gl = svc.renderer
    cat = client.app.state.catalog
    a, b, c = (cat.weights(n) for n in ("chrome", "blue-acrylic", "nickel"))
    p = RenderParams(size=32)

    def counts() -> tuple[int, int, int]:
        return gl.stats["uniform_draws"], gl.stats["baked_draws"], gl.stats["bakes"]

    first = svc.nbrdf(a, p)
    assert counts() == (1, 0, 0)  # first render: the uniform block, no compile
    svc.nbrdf(a, p)
    assert counts() == (2, 0, 0)  # 1024 of the 2048 pixels drawn so far
    baked = svc.nbrdf(a, p)
    assert counts() == (2, 1, 1)  # 2048 pixels drawn: this render compiles the baked program
    np.testing.assert_allclose(baked, first, rtol=1e-5, atol=1e-6)
    svc.nbrdf(a, RenderParams(size=32, light_theta=10))
    assert counts() == (2, 2, 1)  # cached program, any light
    prog_a = gl._baked[next(iter(gl._baked))][0]
    for w in (b, c):  # bake b, then c: a (least recently used) is evicted and released
        svc.renderer_call(w, p, "baked")
    assert gl.stats["evictions"] == 1 and len(gl._baked) == 2
    assert type(prog_a.mglo).__name__ == "InvalidObject"  # released
    svc.nbrdf(a, p)  # evicted: counts its pixels again from zero, on the uniform block
    assert gl.stats["uniform_draws"] == 3
    info = svc.program_cache()
    assert info["baked_programs"] == 2 and info["capacity"] == 2
    assert info["bake_after_pixels"] == 2048 and svc.hits == 0  # no image cache


def test_one_off_materials_never_compile(client, small_program_cache):
    """A slider drag: a new material per render is drawn with the uniform block, no compile."""
    from server.render.gl import RenderParams

    svc = small_program_cache
    w = client.app.state.catalog.weights("gold-metallic-paint")
    flat = w.flat()
    for k in range(6):
        wk = type(w).from_flat(flat * np.float32(1 + 0.01 * k), hidden=w.hidden)
        svc.nbrdf(wk, RenderParams(size=64))
    assert svc.renderer.stats["bakes"] == 0 and svc.renderer.stats["uniform_draws"] == 6


def test_health_reports_the_program_cache(client):
    info = client.get("/api/health").json()["render_programs"]
    assert info["capacity"] == 64 and info["bake_after_pixels"] == 256 * 256
    assert {"uniform_draws", "baked_draws", "bakes", "evictions"} <= info.keys()


def test_png_writer_decodes_to_the_display_values():
    """``encode_png`` (own writer: filter 0, zlib) decodes, with PIL, to exactly
    ``to_display_u8``; and that equals round(255 clip(L)^(1/2.2)) computed the plain way."""
    from server.render.service import encode_png, to_display_u8

    rng = np.random.default_rng(1)
    for shape in ((1, 1, 3), (7, 7, 3), (33, 20, 3), (256, 256, 3)):
        lin = (rng.random(shape) * 1.3 - 0.1).astype(np.float32)
        lin.flat[:3] = [np.nan, np.inf, -np.inf]
        u8 = to_display_u8(lin)
        plain = np.round(255 * np.clip(np.nan_to_num(lin, nan=0.0, posinf=1.0), 0, 1) ** (1 / 2.2))
        np.testing.assert_array_equal(u8, plain.astype(np.uint8))
        png = Image.open(io.BytesIO(encode_png(lin)))
        assert png.mode == "RGB" and png.size == (shape[1], shape[0])
        np.testing.assert_array_equal(np.asarray(png), u8)
        assert encode_png(u8) == encode_png(lin)  # uint8 input: the display values as they are


def test_shader_display_mapping_equals_numpy(client):
    """The fragment shader's ``display_map`` (PNG path: RGBA8 target read back as uint8) equals
    ``to_display_u8`` within one level: on a dense sweep of [0, 1] (exact on all but about 1 in
    10^5 values), at every level's rounding boundaries (where float32 pow differs in the last
    bits: within one level), and on values outside [0, 1], NaN and +-Inf (exact)."""
    from server.render.service import to_display_u8

    renders = client.app.state.renders

    def both(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        v = np.resize(values.astype(np.float32), (len(values) // 288 + 1) * 288)
        v = v.reshape(-1, 96, 3)
        gpu = renders._run(renders.renderer.display_values, v).astype(int)
        return gpu, to_display_u8(v).astype(int)

    gpu, cpu = both(np.linspace(0, 1, 100_000))
    assert np.abs(gpu - cpu).max() <= 1 and (gpu == cpu).mean() > 0.9999
    levels = (np.arange(256)[:, None] + np.linspace(-0.5, 0.5, 9)[None]) / 255.0
    gpu, cpu = both(levels.clip(0, 1).ravel() ** 2.2)
    assert np.abs(gpu - cpu).max() <= 1
    extra = [np.nan, np.inf, -np.inf, -1.0, -1e-30, 0.0, 1e-30, 1e-7, 1.0, 1.0 + 1e-6, 2.0, 1e30]
    special = np.array(extra, dtype=np.float32).reshape(1, -1, 1).repeat(3, axis=2)
    got = renders._run(renders.renderer.display_values, special)[0, :, 0].tolist()
    assert got == to_display_u8(special)[0, :, 0].tolist()
    assert got == [0, 255, 0, 0, 0, 0, 0, 0, 255, 255, 255, 255]


@pytest.mark.parametrize("program", ["uniform", "baked"])
def test_png_render_equals_numpy_mapping_of_the_linear_render(client, program):
    """The PNG path (display values from the shader) against ``to_display_u8`` of the linear
    (npy) render of the same frame: within one level, exact on almost every pixel."""
    from server.render.gl import GGXParams, RenderParams
    from server.render.service import to_display_u8

    renders = client.app.state.renders
    w = client.app.state.catalog.weights("gold-metallic-paint")
    p = RenderParams(size=64, light_theta=35.0, light_phi=20.0, exposure=1.5)
    r = renders.renderer
    linear = renders._run(r.render_nbrdf, w, p, program, False)
    shown = renders._run(r.render_nbrdf, w, p, program, True)
    assert shown.dtype == np.uint8 and shown.shape == (64, 64, 3)
    diff = np.abs(shown.astype(int) - to_display_u8(linear).astype(int))
    assert diff.max() <= 1 and (diff == 0).mean() > 0.99
    assert shown.max() > 100 and shown[0, 0].tolist() == [0, 0, 0]
    g = GGXParams(alpha=0.08, kd=(0.5, 0.2, 0.1), ks=(0.04, 0.04, 0.04))
    ggx = renders._run(r.render_ggx, g, p, True).astype(int)
    ggx_lin = to_display_u8(renders._run(r.render_ggx, g, p, False)).astype(int)
    assert np.abs(ggx - ggx_lin).max() <= 1


FAST = [
    "material=chrome&size=32&light_theta=30.5&light_phi=-20&exposure=1.5",
    "material=chrome&size=32&light_theta=30.5&light_phi=-20&exposure=1.5&format=npy",
    "material=blue-acrylic&size=16",
    "analytic=ggx:alpha=0.2,kd=0.5/0.2/0.1&size=24&format=png",
]
ROUTE = [  # not answered by the fast path: the route validates (or accepts) them as always
    "material=chrome&size=5000",
    "material=chrome&size=0",
    "material=chrome&size=+32",
    "material=chrome&size=32&size=24",
    "material=chrome&light_theta=nan",
    "material=chrome&light_theta=1e1&size=16",
    "material=chrome&size=16&foo=1",
    "material=chrome&format=jpg",
    "material=unobtainium",
    "analytic=lambert",
    "analytic=ggx:alpha=-1",
    "size=32",
]


def test_render_fast_path_answers_as_the_route(client):
    """``server.api.fast_render`` answers the warm queries it takes with the route's response
    (status, headers, bytes) and passes every other query to the route."""
    settings = client.app.state.settings
    count = client.app.state.render_fast_path
    client.get("/api/render?material=chrome&size=8")  # loads the weights (a route request)
    client.get("/api/render?material=blue-acrylic&size=8")

    def both(query: str):
        settings.render_fast_path = False
        try:
            route = client.get(f"/api/render?{query}")
        finally:
            settings.render_fast_path = True
        before = count["answered"]
        fast = client.get(f"/api/render?{query}")
        return route, fast, count["answered"] - before

    for query in FAST + ROUTE:
        route, fast, answered = both(query)
        assert answered == (query in FAST), query
        assert fast.status_code == route.status_code, query
        assert fast.content == route.content, query
        for h in ("content-type", "content-length", "content-disposition"):
            assert fast.headers.get(h) == route.headers.get(h), (query, h)
    assert both(FAST[0])[0].status_code == 200


def test_the_default_size_over_the_limit_is_rejected_by_the_fast_path_too(client):
    """Under an ``NBRDF_MAX_RENDER_SIZE`` below the default size (256), a render without
    ``size=`` is the route's 422 (the fast path used to render it at 256 px)."""
    settings = client.app.state.settings
    client.get("/api/render?material=chrome&size=8")  # weights in memory: the fast path's case
    before, settings.max_render_size = settings.max_render_size, 128
    try:
        r = client.get("/api/render?material=chrome")
    finally:
        settings.max_render_size = before
    assert r.status_code == 422 and "over the limit 128" in r.json()["detail"]
