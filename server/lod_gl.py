"""``python -m server.lod_gl``: moderngl cost of every LOD candidate in the server's render
pipeline (``server.render.gl``: one full-screen sphere pass, RGBA32F target, read-back), written
to ``benchmarks/results/lod_gl_timing.json``.

Per candidate: the median wall time of a 256 x 256 frame (draw + finish + read-back) over
``--repeats`` frames after warm-up, and the shading time = that minus the median frame of a
material that returns 0 (the pass, the frame set-up and the read-back without any BRDF work).
NBRDFs of each size use random weights (the cost does not depend on the values); the analytic
shaders are GLSL ports of ``training.analytic`` (GGX is the server's own shader).
On CPU-only machines the context is Mesa llvmpipe: times are CPU-shader times; the ordering, not
the absolute values, is what the LOD selector uses.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from server.render import shaders
from server.render.gl import GGXParams, GLRenderer, RenderParams
from training import glsl
from training.lod import GL_PATH
from training.lod.candidates import all_candidates
from training.weights import NetworkWeights

COMMON = """
const float PI = 3.14159265358979;
vec3 lod_half(vec3 wi, vec3 wo) {
    vec3 s = wi + wo;
    return length(s) > 1e-7 ? normalize(s) : vec3(0.0, 0.0, 1.0);
}
vec3 lod_schlick(float cd, vec3 f0) {
    return f0 + (1.0 - f0) * pow(1.0 - clamp(cd, 0.0, 1.0), 5.0);
}
"""

ANALYTIC_GLSL = {
    # training.analytic.blinn_phong_fr: kd / pi + ks (n + 2) / (2 pi) cos_h^n
    "blinn-phong": """
uniform float rough; uniform vec3 kd; uniform vec3 ks;
vec3 material_fr(vec3 wi, vec3 wo) {
    if (wi.z <= 0.0 || wo.z <= 0.0) return vec3(0.0);
    float c = clamp(lod_half(wi, wo).z, 1e-12, 1.0);
    return kd / PI + ks * ((rough + 2.0) / (2.0 * PI) * pow(c, rough));
}
""",
    # training.analytic.cook_torrance_fr: Beckmann D, Smith-Beckmann G1 (Walter 2007), Schlick
    "cook-torrance": """
uniform float rough; uniform vec3 kd; uniform vec3 ks;
float lod_g1(float c, float m) {
    float s = sqrt(max(1.0 - c * c, 1e-24));
    float a = c / (m * s);
    if (a >= 1.6) return 1.0;
    return (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a);
}
vec3 material_fr(vec3 wi, vec3 wo) {
    if (wi.z <= 0.0 || wo.z <= 0.0) return vec3(0.0);
    vec3 h = lod_half(wi, wo);
    float ci = clamp(wi.z, 1e-12, 1.0), co = clamp(wo.z, 1e-12, 1.0);
    float c2 = max(h.z, 1e-6); c2 *= c2;
    float m2 = rough * rough;
    float d = h.z > 0.0 ? exp(-(1.0 - c2) / (c2 * m2)) / (PI * m2 * c2 * c2) : 0.0;
    float g = lod_g1(ci, rough) * lod_g1(co, rough);
    return kd / PI + (d * g / (4.0 * ci * co)) * lod_schlick(dot(wi, h), ks);
}
""",
    # no BRDF work, but keeps the light uniform alive (a constant would be folded away)
    "zero": "vec3 material_fr(vec3 wi, vec3 wo) { return vec3(wi.z * 1e-30); }\n",
}
DEFAULT_PARAMS = {"blinn-phong": 120.0, "cook-torrance": 0.2}


class LodRenderer(GLRenderer):
    """The server's renderer plus the analytic LOD candidates and an empty material."""

    def render_analytic(
        self, model: str, params: RenderParams, rough: float, kd=(0.3, 0.2, 0.1), ks=(0.5,) * 3
    ) -> np.ndarray:
        """(size, size, 3) float32 linear radiance of 'blinn-phong' / 'cook-torrance' / 'zero'."""
        frag = glsl.header("gl330") + COMMON + ANALYTIC_GLSL[model] + shaders.SPHERE_MAIN
        prog, vao = self._program(("lod", model), frag)
        if model != "zero":
            prog["rough"].value = float(rough)
            prog["kd"].value = tuple(map(float, kd))
            prog["ks"].value = tuple(map(float, ks))
        return self._draw(prog, vao, params)


def _median_ms(fn, repeats: int, warmup: int = 3) -> float:
    for _ in range(warmup):
        fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(ts)


def measure(size: int = 256, repeats: int = 30, seed: int = 0) -> dict:
    r = LodRenderer()
    p = RenderParams(size=size, light_theta=45.0)
    rng = np.random.default_rng(seed)
    frames = {}
    try:
        frames["zero"] = _median_ms(lambda: r.render_analytic("zero", p, 0.0), repeats)
        for name, c in all_candidates().items():
            if c.kind == "nbrdf":
                w = NetworkWeights.from_flat(
                    rng.normal(0, 0.3, c.n_params).astype(np.float32), c.hidden
                )
                frames[name] = _median_ms(lambda w=w: r.render_nbrdf(w, p), repeats)
            elif name == "ggx":
                g = GGXParams(alpha=0.2, kd=(0.3, 0.2, 0.1), ks=(0.5,) * 3)
                frames[name] = _median_ms(lambda g=g: r.render_ggx(g, p), repeats)
            else:
                k = DEFAULT_PARAMS[name]
                frames[name] = _median_ms(lambda n=name, k=k: r.render_analytic(n, p, k), repeats)
        renderer = r.renderer_name
        err = r.check()
    finally:
        r.release()
    base = frames.pop("zero")
    return {
        "size": size,
        "repeats": repeats,
        "renderer": renderer,
        "gl_error": err,
        "empty_frame_ms": base,
        "candidates": {
            n: {"frame_ms": round(ms, 4), "shading_ms": round(max(ms - base, 0.0), 4)}
            for n, ms in frames.items()
        },
        "machine": {"python": platform.python_version(), "cpu": platform.processor()},
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m server.lod_gl", description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--out", type=Path, default=GL_PATH)
    a = ap.parse_args(argv)
    if not 8 <= a.size <= 2048 or not 1 <= a.repeats <= 10_000:
        ap.error("size must be in [8, 2048] and repeats in [1, 10000]")
    doc = measure(a.size, a.repeats)
    doc["command"] = f"python -m server.lod_gl --size {a.size} --repeats {a.repeats}"
    from training.formats.errors import atomic_write_text

    a.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(a.out, json.dumps(doc, indent=1) + "\n")
    for n, v in doc["candidates"].items():
        print(f"{n:16s} frame {v['frame_ms']:8.3f} ms  shading {v['shading_ms']:8.3f} ms")
    print("wrote", a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
