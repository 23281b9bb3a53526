"""Render a sphere with the ``nbrdf`` Mitsuba plugin (the README's example scene).

Usage: ``python examples/mitsuba_render.py gold.nbrdf.json gold.sampling.json out.png``
"""

from __future__ import annotations

import sys

import mitsuba as mi

from training.importance.mitsuba_plugin import register


def scene(filename: str, sampling: str, size: int = 128) -> dict:
    return {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {
            "type": "perspective",
            "fov": 30,
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[0, 0, 4.5], target=[0, 0, 0], up=[0, 1, 0]
            ),
            "film": {"type": "hdrfilm", "width": size, "height": size},
            "sampler": {"type": "independent", "sample_count": 64},
        },
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 0.3}},
        "sun": {"type": "directional", "direction": [-0.5, -0.3, -1.0], "irradiance": 3.0},
        "sphere": {
            "type": "sphere",
            "bsdf": {"type": "nbrdf", "filename": filename, "sampling": sampling},
        },
    }


def main(argv: list[str]) -> int:
    mi.set_variant("llvm_ad_rgb")
    register()
    img = mi.render(mi.load_dict(scene(argv[0], argv[1])))
    mi.util.write_bitmap(argv[2], img)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
