"""The WebGL2 sphere (SwiftShader) against the references: the golden vectors of the MLP for
every shader variant generated from the shared GLSL, and the torch reference render
(``training.render.render_directional`` + ``to_display``) of three released materials.

Tolerance (8-bit display levels, 0..255, torch rounded like the GPU's unorm8 conversion):
mean |WebGL - torch| <= 0.05 and max <= 2 over the image. The sphere mask is the same by
construction (pixel centres, r^2 < 1); float32 GPU arithmetic against float64 torch moves a
few pixels by one level (measured: max 1, mean < 0.01).
"""

from __future__ import annotations

import numpy as np
import pytest
from pixels import ENV_JS, torch_reference, webgl_render

from training.library import Library

MATERIALS = ["blue-acrylic", "acrylic_felt_orange_rgb", "bluebook"]  # merl, rgl, nielsen
SIZE = 96

GOLDEN_JS = """async (variant) => {
  const C = await import('/gl/context.js'); const SS = await import('/gl/shader_source.js');
  const P = await import('/gl/pack.js'); const S = await import('/gl/sphere.js');
  const golden = await (await fetch('/golden/golden_vectors.json')).json();
  const nb = P.fromDocument(golden.nbrdf); const ubo = P.packUbo(nb);
  const n = golden.cases.length;
  const canvas = document.createElement('canvas'); canvas.width = n; canvas.height = 2;
  const gl = C.createContext(canvas);
  if (!gl.getExtension('EXT_color_buffer_float')) throw new Error('no float render target');
  const defines = {NBRDF_NB1: 6, NBRDF_NB2: 6};
  const mlp = SS.mlpVariant(await S.fetchMlpSource(), variant, defines, ubo);
  const fs = SS.header(6, 6) + mlp + `
    uniform highp sampler2D dirs;
    out vec4 color;
    void main() {
      int i = int(gl_FragCoord.x);
      vec3 wi = texelFetch(dirs, ivec2(i, 0), 0).xyz, wo = texelFetch(dirs, ivec2(i, 1), 0).xyz;
      vec3 h, d; nbrdf_input(wi, wo, false, h, d);
      color = int(gl_FragCoord.y) == 0 ? vec4(nbrdf_fr(wi, wo, false), 1.0)
                                       : vec4(nbrdf_raw(h, d), 1.0);
    }`;
  const prog = C.linkProgram(gl, C.FULLSCREEN_VS, fs);
  gl.useProgram(prog);
  const block = gl.getUniformBlockIndex(prog, 'NBRDFWeights');
  if (block !== gl.INVALID_INDEX) {
    gl.uniformBlockBinding(prog, block, 0);
    const buf = gl.createBuffer(); gl.bindBuffer(gl.UNIFORM_BUFFER, buf);
    gl.bufferData(gl.UNIFORM_BUFFER, ubo, gl.STATIC_DRAW);
    gl.bindBufferBase(gl.UNIFORM_BUFFER, 0, buf);
  }
  const tex = (unit, w, h, data) => {
    const t = gl.createTexture(); gl.activeTexture(gl.TEXTURE0 + unit);
    gl.bindTexture(gl.TEXTURE_2D, t);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, w, h, 0, gl.RGBA, gl.FLOAT, data);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  };
  const dirs = new Float32Array(n * 2 * 4);
  golden.cases.forEach((c, i) => { dirs.set(c.wi, 4 * i); dirs.set(c.wo, 4 * (n + i)); });
  tex(0, n, 2, dirs); gl.uniform1i(gl.getUniformLocation(prog, 'dirs'), 0);
  tex(1, ubo.length / 4, 1, ubo); gl.uniform1i(gl.getUniformLocation(prog, 'nbrdf_weights'), 1);
  const target = gl.createTexture(); gl.activeTexture(gl.TEXTURE2);
  gl.bindTexture(gl.TEXTURE_2D, target);
  gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, n, 2);
  const fbo = gl.createFramebuffer(); gl.bindFramebuffer(gl.FRAMEBUFFER, fbo);
  gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, target, 0);
  gl.viewport(0, 0, n, 2); gl.bindVertexArray(gl.createVertexArray());
  gl.drawArrays(gl.TRIANGLES, 0, 3);
  const out = new Float32Array(n * 2 * 4); gl.readPixels(0, 0, n, 2, gl.RGBA, gl.FLOAT, out);
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  return Array.from(out);
}"""


@pytest.fixture
def page(open_page):
    p = open_page()
    p.page.goto(p.server + "/harness.html")
    return p


@pytest.mark.parametrize("variant", ["loop", "unrolled", "texture", "baked"])
def test_webgl_variants_match_golden_vectors(page, variant):
    import json

    from training.golden import GOLDEN_PATH

    cases = json.loads(GOLDEN_PATH.read_text())["cases"]
    n = len(cases)
    out = np.array(page.page.evaluate(GOLDEN_JS, variant), dtype=np.float64).reshape(2, n, 4)
    fr = np.array([c["fr"] for c in cases])
    raw = np.array([c["raw"] for c in cases])
    up = np.array([c["upper_hemisphere"] for c in cases])
    np.testing.assert_allclose(out[0, :, :3], fr, rtol=2e-4, atol=2e-5)
    np.testing.assert_allclose(out[1, up, :3], raw[up], rtol=2e-4, atol=2e-5)


@pytest.mark.parametrize("variant", ["baked", "texture"])
def test_webgl_sphere_matches_torch_reference(page, web_data_dir, variant):
    lib = Library(web_data_dir)
    report = []
    for name in MATERIALS:
        got = webgl_render(page.page, name, SIZE, variant).astype(np.float64)
        want = torch_reference(lib.load(name), SIZE)
        diff = np.abs(got - want)
        report.append(f"{name}: mean {diff.mean():.4f} max {diff.max():.0f}")
        assert want.max() > 20, f"{name}: reference render is black"
        assert diff.mean() <= 0.05 and diff.max() <= 2, "; ".join(report)
    print("; ".join(report))


def test_environment_accumulation_converges_to_torch_reference(page, web_data_dir):
    """Progressive environment lighting (random cosine-weighted samples, 512 per pixel) against
    ``render_environment`` (a fixed set of 512 per pixel): both Monte Carlo estimates of the
    same integral, so compared on the mean over the sphere and per pixel after a 4x4 box blur."""
    import torch
    from pixels import decode

    from training.render import nbrdf_fr, render_environment, sphere_geometry, to_display

    name, size = "gold-metallic-paint", 48
    n, b64 = page.page.evaluate(ENV_JS, [name, size, 32, None])
    assert n == 512
    got = decode(b64, size).astype(np.float64)
    w = Library(web_data_dir).load(name)
    flat = torch.tensor(w.flat(), dtype=torch.float64)[None]
    img = render_environment(nbrdf_fr(flat), sphere_geometry(size, torch.float64), 512)
    want = np.round(to_display(img[0]).numpy() * 255)
    mask = sphere_geometry(size).mask.numpy()
    print(f"env means {got[mask].mean():.2f} vs {want[mask].mean():.2f}", end=" ")
    assert abs(got[mask].mean() - want[mask].mean()) < 0.01 * want[mask].mean()
    blur = lambda a: a.reshape(size // 4, 4, size // 4, 4, 3).mean((1, 3))  # noqa: E731
    inside = blur(mask[..., None].repeat(3, -1).astype(float)) == 1
    print(f"blurred mean abs {np.abs(blur(got) - blur(want))[inside].mean():.2f}")
    assert np.abs(blur(got) - blur(want))[inside].mean() < 1.5


def test_environment_importance_sampling_reduces_noise(page, server):
    """With the server's GGX sampling parameters (mixture of GGX visible normals and cosine),
    the environment estimate converges to the same image as cosine sampling and has less
    noise at 64 samples per pixel (blue-acrylic: a sharp specular lobe)."""
    import httpx
    from pixels import decode

    name, size = "blue-acrylic", 48
    r = httpx.get(f"{server}/api/materials/{name}/importance-sampling?model=ggx")
    if r.status_code != 200:
        pytest.skip(f"the server has no importance-sampling parameters: {r.text[:200]}")
    p = r.json()["parameters"]
    sampling = {"alpha": p["alpha"], "weight": p["weight"]}

    def env(frames, smp, seed=0):
        n, b64 = page.page.evaluate(ENV_JS, [name, size, frames, smp, seed])
        return decode(b64, size).astype(np.float64)

    ref_is, ref_cos = env(64, sampling), env(64, None)  # 1024 samples per pixel each
    blur = lambda a: a.reshape(size // 4, 4, size // 4, 4, 3).mean((1, 3))  # noqa: E731
    assert np.abs(blur(ref_is) - blur(ref_cos)).mean() < 1.5  # same integral
    rmse = lambda a: np.sqrt(((a - ref_is) ** 2).mean())  # noqa: E731
    # 64 samples per pixel, random numbers independent of the references
    err_is, err_cos = rmse(env(4, sampling, 10_000)), rmse(env(4, None, 10_000))
    print(f"64 spp RMSE (8-bit): importance {err_is:.2f}, cosine {err_cos:.2f}")
    assert err_is < 0.8 * err_cos
