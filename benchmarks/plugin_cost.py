"""The ``nbrdf`` Mitsuba plugin's time per sample against Mitsuba's ``roughplastic`` (GGX), the
paper's Table 3 (NBRDF + Phong sampling at 1.35x GGX's cost).

    .venv/bin/python -m benchmarks plugin-cost [--size 256] [--spp 32] [--repeats 7]
    # -> benchmarks/results/plugin_cost.json

Same scene for every BSDF (a sphere under a constant white sky, ``path`` integrator, max depth
3, llvm_ad_rgb, perspective camera, ``size`` x ``size`` px), one process, kernels warmed up
first, then ``repeats`` rounds in interleaved order (roughplastic, nbrdf-phong, nbrdf-ggx);
reports the median seconds per render, per sample, and the ratio to roughplastic.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

RESULTS = Path(__file__).parent / "results" / "plugin_cost.json"
MATERIAL = "gold-metallic-paint"


def _scene(mi, bsdf: dict, size: int) -> dict:
    return {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {
            "type": "perspective",
            "fov": 30,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[0, 0, 4.5], target=[0, 0, 0], up=[0, 1, 0]
            ),
            "film": {"type": "hdrfilm", "width": size, "height": size, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": 4},
        },
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}},
        "shape": {"type": "sphere", "bsdf": bsdf},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args(argv)

    import drjit as dr
    import mitsuba as mi

    mi.set_variant("llvm_ad_rgb")
    from training.formats import save_weights
    from training.importance.mitsuba_plugin import register
    from training.library import Library

    register()
    tmp = tempfile.TemporaryDirectory()
    path = Path(tmp.name) / f"{MATERIAL}.nbrdf.json"
    save_weights(Library().load(MATERIAL), path)
    nb = {"type": "nbrdf", "filename": str(path), "weight": 0.7}
    bsdfs = {
        "roughplastic": {"type": "roughplastic", "distribution": "ggx", "alpha": 0.25},
        "nbrdf-phong": dict(nb, model="phong", exponent=27.0),
        "nbrdf-ggx": dict(nb, model="ggx", alpha=0.25),
    }
    scenes = {k: mi.load_dict(_scene(mi, b, args.size)) for k, b in bsdfs.items()}

    def render(scene, seed):
        img = mi.render(scene, spp=args.spp, seed=seed)
        dr.eval(img)
        dr.sync_thread()

    for s in scenes.values():  # compile and cache every kernel
        render(s, 0)
    times: dict[str, list[float]] = {k: [] for k in scenes}
    for r in range(args.repeats):
        for k, s in scenes.items():
            t0 = time.perf_counter()
            render(s, r + 1)
            times[k].append(time.perf_counter() - t0)
    tmp.cleanup()
    med = {k: statistics.median(v) for k, v in times.items()}
    samples = args.size * args.size * args.spp
    doc = {
        "command": " ".join(["python -m benchmarks plugin-cost", *(argv or [])]),
        "scene": f"sphere, constant sky, path max_depth 3, {args.size}x{args.size}, "
        f"{args.spp} spp, {mi.variant()}",
        "material": MATERIAL,
        "repeats": args.repeats,
        "median_seconds": med,
        "ns_per_sample": {k: 1e9 * v / samples for k, v in med.items()},
        "ratio_to_roughplastic": {k: v / med["roughplastic"] for k, v in med.items()},
        "all_seconds": times,
        "paper_table3_ratio": 1.35,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc["ratio_to_roughplastic"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
