"""Pixel helpers for the browser tests: read a canvas / WebGL render back as numpy, and the
torch reference render of a library material."""

from __future__ import annotations

import base64

import numpy as np

READ_CANVAS_JS = """(sel) => {
  const c = document.querySelector(sel);
  const g = document.createElement('canvas'); g.width = c.width; g.height = c.height;
  const x = g.getContext('2d'); x.drawImage(c, 0, 0);
  const d = x.getImageData(0, 0, c.width, c.height).data;
  let s = '';
  for (let k = 0; k < d.length; k += 8192) s += String.fromCharCode(...d.subarray(k, k + 8192));
  return [c.width, btoa(s)];
}"""

RENDER_JS = """async ([name, size, variant, theta, phi, exposure, blend]) => {
  const S = await import('/gl/sphere.js'); const api = await import('/api.js');
  const P = await import('/gl/pack.js');
  const c = document.createElement('canvas'); c.width = c.height = size;
  const r = new S.SphereRenderer(c, await S.fetchMlpSource(), {variant});
  const w = await api.weights(name);
  r.setMaterial(blend ? P.lerpWeights(w, await api.weights(blend[0]), blend[1]) : w);
  r.drawDirectional({lightTheta: theta, lightPhi: phi, exposure});
  const d = r.readPixels();
  r.gl.getExtension('WEBGL_lose_context')?.loseContext();
  let s = '';
  for (let k = 0; k < d.length; k += 8192) s += String.fromCharCode(...d.subarray(k, k + 8192));
  return btoa(s);
}"""

ENV_JS = """async ([name, size, frames, sampling, seed]) => {
  const S = await import('/gl/sphere.js'); const api = await import('/api.js');
  const c = document.createElement('canvas'); c.width = c.height = size;
  const r = new S.SphereRenderer(c, await S.fetchMlpSource(), {variant: 'baked'});
  r.setMaterial(await api.weights(name));
  r.setSampling(sampling);
  r.envSeed = seed || 0;
  let n = 0;
  for (let k = 0; k < frames; k++) n = r.stepEnvironment(1, 16);
  const d = r.readPixels();
  r.gl.getExtension('WEBGL_lose_context')?.loseContext();
  let s = '';
  for (let k = 0; k < d.length; k += 8192) s += String.fromCharCode(...d.subarray(k, k + 8192));
  return [n, btoa(s)];
}"""
"""Progressive environment render: [name, size, frames of 16 samples, sampling | null, seed]
-> [samples per pixel, base64 RGBA8]."""


def decode(b64: str, size: int) -> np.ndarray:
    """base64 RGBA8 (rows top to bottom) -> (size, size, 3) uint8."""
    a = np.frombuffer(base64.b64decode(b64), dtype=np.uint8).reshape(size, size, 4)
    return a[..., :3]


def read_canvas(page, selector: str) -> np.ndarray:
    size, b64 = page.evaluate(READ_CANVAS_JS, selector)
    return decode(b64, size)


def webgl_render(
    page, name: str, size: int, variant: str, theta=45.0, phi=0.0, exposure=1.0, blend=None
):
    """(size, size, 3) uint8 WebGL render of ``name`` in a fresh canvas; ``blend=(other, t)``
    renders the direct weight interpolation (1 - t) name + t other instead."""
    args = [name, size, variant, theta, phi, exposure, list(blend) if blend else None]
    return decode(page.evaluate(RENDER_JS, args), size)


def torch_reference(weights, size: int, theta=45.0, phi=0.0, exposure=1.0) -> np.ndarray:
    """``render_directional`` + ``to_display`` of NetworkWeights, rounded to 8-bit levels (as
    the GPU's float -> unorm8 conversion and the server's PNG do)."""
    import torch

    from training.render import nbrdf_fr, render_directional, sphere_geometry, to_display

    flat = torch.tensor(weights.flat(), dtype=torch.float64)[None]
    geom = sphere_geometry(size, dtype=torch.float64)
    img = render_directional(nbrdf_fr(flat, tuple(weights.hidden)), geom, theta, phi, exposure)
    return np.round(to_display(img[0]).numpy() * 255.0)
