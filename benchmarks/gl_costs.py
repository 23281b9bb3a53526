"""``python -m benchmarks gl``: moderngl cost of every LOD candidate in the server's render
pipeline (``server.render.gl``: one full-screen sphere pass, RGBA32F target, read-back), written
to ``training/default_lod/lod_gl_timing.json`` (the GL cost model the app ships).

Two cost models (``COST_MODELS``): *cold*, networks drawn with the uniform-block program (the
weights read from a std140 block: a material's first renders in the server), and *warm*, with
the material's baked program (weights as constants, ``training.glsl.bake_weights``: the
server's program after ``bake_after_pixels``, and the browser's always). Analytic candidates
and the empty material are the same program under both.

Noise is separated from cost by interleaving: per round, every (program, candidate) of a size
is drawn in a shuffled order for about ``--target-ms`` of frames (at least 3); a round's value
is the median of its frames, its shading time that minus the empty material's value of the
same round (a material that returns 0: the pass, the frame set-up and the read-back without
any BRDF work). Over ``--rounds`` rounds: median, quartiles and a 95 % bootstrap interval of
the median (``training.lod.timing``), at 256 and 512 px by default; the per-round values are
kept in the file. The isotropic and the ``hd6-aniso`` networks are measured separately (same
weights, different input encoding: a uniform bool selects the branch).

NBRDFs of each size use random weights (the cost does not depend on the values); the analytic
shaders are GLSL ports of ``training.analytic`` (GGX is the server's own shader). Frame time =
the server's ``render_nbrdf`` / ``render_ggx`` call (draw, read-back, row flip). On CPU-only
machines the context is Mesa llvmpipe: times are CPU-shader times; the LOD selector uses the
medians and their intervals (``training.lod.selector.cost_order``). Run it under the heavy-job
lock on the shared machine (``flock /tmp/nbrdf-heavy.lock python -m benchmarks gl``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from server.render import shaders
from server.render.gl import GGXParams, GLRenderer, RenderParams
from training import glsl
from training.lod import GL_PATH
from training.lod.candidates import every_candidate
from training.paths import LOD_DIR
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


COST_MODELS = {"cold": "uniform", "warm": "baked"}
"""cost model -> the program the networks are drawn with: the uniform-block program of a
material drawn for the first time (cold) or its baked program (warm, weights as constants)"""


def _frames_ms(fn, n: int) -> float:
    """Median wall time (ms) of ``n`` frames of ``fn``."""
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(ts)


def _items(r: LodRenderer, p: RenderParams, rng) -> dict:
    """(model or None, candidate) -> a function drawing one frame; model None: the empty
    material and the analytic candidates (the same program under both cost models)."""
    g = GGXParams(alpha=0.2, kd=(0.3, 0.2, 0.1), ks=(0.5,) * 3)
    items = {(None, "zero"): lambda: r.render_analytic("zero", p, 0.0)}
    for name, c in every_candidate().items():
        if c.kind != "nbrdf":
            if name == "ggx":
                items[(None, name)] = lambda: r.render_ggx(g, p)
            else:
                k = DEFAULT_PARAMS[name]
                items[(None, name)] = lambda n=name, k=k: r.render_analytic(n, p, k)
            continue
        flat = rng.normal(0, 0.3, c.n_params).astype(np.float32)
        w = NetworkWeights.from_flat(flat, c.hidden, anisotropic=c.anisotropic)
        for model, program in COST_MODELS.items():
            items[(model, name)] = lambda w=w, pr=program: r.render_nbrdf(w, p, program=pr)
    return items


def measure(
    sizes=(256, 512),
    rounds: int = 21,
    target_ms: float = 40.0,
    min_frames: int = 3,
    max_frames: int = 40,
    seed: int = 0,
    basis: int | None = None,
) -> dict:
    """Frame and shading times of every candidate (isotropic and ``hd6-aniso`` networks)
    under both cost models at every size; see the module docstring."""
    from training.lod.timing import load_average, summarize

    basis = int(basis or sizes[0])
    r = LodRenderer()
    rng = np.random.default_rng(seed)
    order_rng = np.random.default_rng(seed + 1)
    load_start = load_average()
    raw: dict[int, dict] = {}
    frames: dict[str, dict] = {}
    t_start = time.perf_counter()
    try:
        per_size = {s: _items(r, RenderParams(size=s, light_theta=45.0), rng) for s in sizes}
        for s, items in per_size.items():  # warm-up (compiles every program) and frame counts
            frames[str(s)] = {}
            for key, fn in items.items():
                fn()
                est = _frames_ms(fn, 2)
                n = int(np.clip(np.ceil(target_ms / max(est, 1e-3)), min_frames, max_frames))
                frames[str(s)][key] = n
            raw[s] = {key: [] for key in items}
        for _ in range(rounds):
            for s, items in per_size.items():
                keys = list(items)
                for i in order_rng.permutation(len(keys)):
                    key = keys[i]
                    raw[s][key].append(_frames_ms(items[key], frames[str(s)][key]))
        renderer = r.renderer_name
        err = r.check()
    finally:
        r.release()
    wall = time.perf_counter() - t_start
    models: dict[str, dict] = {}
    for model, program in COST_MODELS.items():
        by_size = {}
        for s in sizes:
            zero = np.asarray(raw[s][(None, "zero")])
            cands = {}
            for name in every_candidate():
                key = (model, name) if (model, name) in raw[s] else (None, name)
                fr = np.asarray(raw[s][key])
                sh = summarize(fr - zero)  # paired with the empty frame of the same round
                cands[name] = {
                    "frame_ms": summarize(fr)["median"],
                    "shading_ms": max(sh["median"], 0.0),
                    "shading": sh,
                    "frame": summarize(fr),
                    "frames_per_round": frames[str(s)][key],
                }
            by_size[str(s)] = {"empty_frame": summarize(zero), "candidates": cands}
        models[model] = {"program": program, "basis_size": basis, "sizes": by_size}
    cold = models["cold"]["sizes"][str(basis)]
    return {
        "version": 2,
        "renderer": renderer,
        "gl_error": err,
        "sizes": list(sizes),
        "basis_size": basis,
        "rounds": rounds,
        "target_ms": target_ms,
        "method": (
            "per round, every (program, candidate) of a size in a shuffled order, each drawn "
            "for frames_per_round frames (about target_ms, at least min_frames); a round's "
            "value is the median of its frames; shading = frame - the empty material's frame "
            "of the same round; summaries over rounds: median, quartiles, 95 % bootstrap CI "
            "of the median (training.lod.timing)"
        ),
        "models": models,
        # version-1 layout, read by older code: the cold model at the basis size
        "size": basis,
        "repeats": rounds,
        "empty_frame_ms": cold["empty_frame"]["median"],
        "candidates": {
            n: {k: v[k] for k in ("frame_ms", "shading_ms")} for n, v in cold["candidates"].items()
        },
        "raw_round_ms": {
            str(s): {f"{m or 'any'}/{n}": [round(x, 4) for x in v] for (m, n), v in d.items()}
            for s, d in raw.items()
        },
        "wall_s": round(wall, 1),
        "load_average_start": load_start,
        "load_average_end": load_average(),
        "env": {k: os.environ.get(k) for k in ("LP_NUM_THREADS", "GALLIUM_DRIVER")},
        "machine": {
            "python": platform.python_version(),
            "cpu": platform.processor(),
            "cores": os.cpu_count(),
        },
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks gl", description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    ap.add_argument("--rounds", type=int, default=21)
    ap.add_argument("--target-ms", type=float, default=40.0, help="frames per round: about this")
    ap.add_argument("--out", type=Path, default=GL_PATH)
    a = ap.parse_args(argv)
    if not all(8 <= s <= 2048 for s in a.sizes) or not 1 <= a.rounds <= 1000:
        ap.error("sizes must be in [8, 2048] and rounds in [1, 1000]")
    doc = measure(tuple(a.sizes), a.rounds, a.target_ms)
    doc["command"] = (
        f"python -m benchmarks gl --sizes {' '.join(map(str, a.sizes))} --rounds {a.rounds} "
        f"--target-ms {a.target_ms:g}"
    )
    from training.formats.errors import atomic_write_text

    a.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(a.out, json.dumps(doc, indent=1) + "\n")
    if a.out.resolve().parent == LOD_DIR.resolve():
        from training.lod import manifest

        manifest.update(LOD_DIR, [a.out], doc["command"])
    for s in map(str, a.sizes):
        print(f"{s} px: shading ms, median [95 % CI] over {a.rounds} rounds")
        for n in doc["models"]["cold"]["sizes"][s]["candidates"]:
            cells = []
            for m in COST_MODELS:
                sh = doc["models"][m]["sizes"][s]["candidates"][n]["shading"]
                cells.append(f"{m} {sh['median']:8.3f} [{sh['ci95'][0]:.3f}, {sh['ci95'][1]:.3f}]")
            print(f"  {n:18s} " + "  ".join(cells))
    print("load average", doc["load_average_start"], "->", doc["load_average_end"])
    print("wrote", a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
