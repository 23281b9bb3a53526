"""The llvmpipe rasterizer-thread setting (``NBRDF_GL_THREADS``, ``server.render.gl``): real EGL
contexts in fresh processes (Mesa reads ``LP_NUM_THREADS`` once per process), counted by
their ``llvmpipe-N`` threads."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from server.render.gl import default_rasterizer_threads

PROBE = """
import json, os, sys
from server.render.gl import GLRenderer, RenderParams, GGXParams
arg = sys.argv[1]
r = GLRenderer(rasterizer_threads=None if arg == "none" else int(arg))
img = r.render_ggx(GGXParams(), RenderParams(size=64))
names = [open(f"/proc/self/task/{t}/comm").read().strip() for t in os.listdir("/proc/self/task")]
print(json.dumps({"llvmpipe": sum(n.startswith("llvmpipe-") for n in names),
                  "renderer": r.renderer_name, "env": os.environ.get("LP_NUM_THREADS"),
                  "lit": float(img.max())}))
"""


def _probe(arg: str, **env: str) -> dict:
    base = {k: v for k, v in os.environ.items() if k != "LP_NUM_THREADS"}
    out = subprocess.run(
        [sys.executable, "-c", PROBE, arg], env={**base, **env}, capture_output=True, text=True,
        timeout=120, check=True,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_default_is_zero_threads_on_small_machines_only():
    assert default_rasterizer_threads(1) == 0
    assert default_rasterizer_threads(2) == 0
    assert default_rasterizer_threads(16) is None


def test_rasterizer_threads_reach_llvmpipe():
    zero = _probe("0")
    if "llvmpipe" not in zero["renderer"]:
        pytest.skip(f"not llvmpipe: {zero['renderer']}")
    assert zero["llvmpipe"] == 0 and zero["env"] == "0" and zero["lit"] > 0
    two = _probe("2")
    assert two["llvmpipe"] == 2 and two["lit"] == zero["lit"]  # the same image either way
    # an LP_NUM_THREADS the user set wins over the setting
    assert _probe("0", LP_NUM_THREADS="3")["llvmpipe"] == 3
