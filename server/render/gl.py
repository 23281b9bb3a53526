"""The headless GL renderer: one moderngl EGL context (Mesa llvmpipe on CPU machines, the GPU
driver where there is one). NOT thread-safe: only ``server.render.service`` calls it, from its
single GL thread.

Two programs draw an NBRDF sphere, both made from the one shared GLSL source
(``training/glsl/nbrdf_mlp.glsl``):

- the uniform-block program: one program for every material of a hidden size, the weights
  written to the ``NBRDFWeights`` std140 block (``training.glsl.pack_ubo``) before each draw. No
  compile per material, but on llvmpipe about 17 ms per 256 px sphere.
- a baked program per material: ``training.glsl.bake_weights`` turns the block into ``const``
  arrays of the same packed values (the browser's ``bakeWeights``); the same image within
  float32 rounding, about 10x faster to draw on llvmpipe (about 2 ms per 256 px sphere), but
  about 160 ms to compile the first time its source is seen (Mesa's disk cache,
  ``MESA_SHADER_CACHE_DIR``, makes a later compile of the same source about 5 ms, across
  restarts too).

Program cache policy (``render_nbrdf(program="auto")``), keyed by a SHA-256 of the packed weight
bytes and the block sizes: a material is drawn with the uniform-block program until the pixels
it has drawn that way reach ``bake_after_pixels`` (default 65536, one 256 x 256 frame); its next
render compiles and uses its baked program. So a one-off latent (a slider drag decoding a new
material per request) never pays a compile, a material viewed again at 256 px is baked on its
second render, and a grid of 64 px thumbnails bakes nothing until a material has been drawn 16
times. Baked programs are kept in an LRU of ``baked_programs`` entries (default 64); an evicted
program is released and its material starts counting again. ``bake_after_pixels=0`` bakes on
the first render; ``baked_programs=0`` never bakes. Images are never cached here (that is the
render service's optional image cache).

Outputs: ``display=False`` (``format=npy``), the linear float32 radiance from an RGBA32F
target; ``display=True`` (PNG), the 8-bit display values mapped in the fragment shader
(``shaders.DISPLAY_MAP``) into an RGBA8 target and read back as uint8 RGB, a quarter of the
bytes and no numpy mapping. GIL: moderngl holds it in every call, so the wait for llvmpipe's
rasteriser threads goes through ``glFinish`` called by ctypes (which releases it): the
server's other Python threads run while the frame is drawn; the read-back after it is a copy.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import hashlib
import math
import os
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from server.render import shaders
from training import glsl
from training.weights import NetworkWeights


@dataclass(frozen=True)
class RenderParams:
    size: int = 256
    """image edge in pixels"""
    light_theta: float = 45.0
    """degrees from +z towards +x"""
    light_phi: float = 0.0
    """degrees about z"""
    exposure: float = 1.0
    """radiance scale"""

    def light_dir(self) -> tuple[float, float, float]:
        th, ph = math.radians(self.light_theta), math.radians(self.light_phi)
        return (math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th))


@dataclass(frozen=True)
class GGXParams:
    alpha: float = 0.1
    kd: tuple[float, float, float] = (0.5, 0.5, 0.5)
    ks: tuple[float, float, float] = (0.04, 0.04, 0.04)


Program = Literal["auto", "uniform", "baked"]
"""the program an NBRDF is drawn with: "auto" (the cache policy), or one forced"""
BAKED_PROGRAMS = 64
"""baked (per-material) programs kept, LRU"""
BAKE_AFTER_PIXELS = 256 * 256
"""pixels a material draws with the uniform-block program before its baked program is compiled"""
SEEN_MATERIALS = 4096
"""materials whose uniform-block pixel count is remembered (LRU)"""


def default_rasterizer_threads(cpus: int | None = None) -> int | None:
    """llvmpipe rasterizer threads for the server: 0 (each frame rasterised in the GL thread
    itself, inside ``glFinish`` without the GIL) on machines with at most 2 CPUs, None (Mesa's
    default, one per CPU) on bigger ones. Measured on 2 shared cores (docs/results.md,
    Server; ``python -m benchmarks server-ab``), 8 concurrent warm 256 px renders,
    interleaved rounds: 0 threads gave 10 to 22 % more requests per second and 13 to 23 % less
    server CPU per request than 2 (the frame does not share the 2 cores with 2 more threads it
    is handed to and waited for). One request at a time, and cold (uniform-block) renders, are
    slower with 0 (512 px: 19 ms against 12 ms). Bigger machines are not measured, so Mesa's
    default stays there."""
    cpus = os.cpu_count() if cpus is None else cpus
    return 0 if cpus is not None and cpus <= 2 else None


def _gl_finish_without_gil():
    """``glFinish`` of libGL (the library glcontext's EGL backend loads its GL functions from)
    as a ctypes function: ctypes releases the GIL for the call. None where it cannot be
    found (the read-back then waits for the frame itself, holding the GIL)."""
    name = ctypes.util.find_library("GL")
    if name is None:
        return None
    try:
        fn = ctypes.CDLL(name).glFinish
    except (OSError, AttributeError):
        return None
    fn.restype, fn.argtypes = None, []
    return fn


def weights_key(packed: bytes, hidden: tuple[int, ...]) -> str:
    """The program-cache key: SHA-256 of the block sizes and the packed std140 weight bytes."""
    h = hashlib.sha256(repr(tuple(glsl.block_defines(hidden).values())).encode())
    h.update(packed)
    return h.hexdigest()


class GLRenderer:
    def __init__(
        self,
        shader_cache_dir: Path | None = None,
        baked_programs: int = BAKED_PROGRAMS,
        bake_after_pixels: int = BAKE_AFTER_PIXELS,
        rasterizer_threads: int | None = None,
    ):
        """``rasterizer_threads``: llvmpipe's ``LP_NUM_THREADS`` (None: leave it to Mesa).
        Mesa reads it when the process creates its first GL context, so it applies only then,
        and never overrides an ``LP_NUM_THREADS`` set in the environment."""
        import moderngl

        if shader_cache_dir is not None:
            os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(shader_cache_dir))
        if rasterizer_threads is not None:
            os.environ.setdefault("LP_NUM_THREADS", str(int(rasterizer_threads)))
        self.mgl = moderngl
        self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
        self.info = {k: str(v) for k, v in self.ctx.info.items() if k.startswith("GL_RENDERER")}
        self.info["GL_VERSION"] = str(self.ctx.info.get("GL_VERSION", ""))
        self.info["LP_NUM_THREADS"] = os.environ.get("LP_NUM_THREADS", "")
        self._quad = self.ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
        self._programs: dict[tuple, tuple] = {}
        self._targets: dict[tuple[int, bool], object] = {}
        self._finish = _gl_finish_without_gil()
        self._ubo = None
        self.baked_programs = int(baked_programs)
        self.bake_after_pixels = int(bake_after_pixels)
        self._baked: OrderedDict[str, tuple] = OrderedDict()
        self._uniform_pixels: OrderedDict[str, int] = OrderedDict()
        self.stats = {"uniform_draws": 0, "baked_draws": 0, "bakes": 0, "evictions": 0}

    @property
    def renderer_name(self) -> str:
        return self.info.get("GL_RENDERER", "unknown")

    def _program(self, key: tuple, fragment):
        """The cached program ``key``; ``fragment``: its source, or a function making it."""
        if key not in self._programs:
            frag = fragment() if callable(fragment) else fragment
            prog = self.ctx.program(vertex_shader=shaders.vertex(), fragment_shader=frag)
            vao = self.ctx.vertex_array(prog, [(self._quad, "2f", "pos")])
            self._programs[key] = (prog, vao)
        return self._programs[key]

    def _target(self, size: int, display: bool):
        """The framebuffer of a size: RGBA32F for linear radiance, RGBA8 for display values."""
        key = (size, display)
        if key not in self._targets:
            tex = self.ctx.texture((size, size), 4, dtype="f1" if display else "f4")
            fbo = self.ctx.framebuffer(color_attachments=[tex])  # before the release below
            if len(self._targets) > 8:  # keep a few sizes around
                for old in self._targets.values():
                    old.color_attachments[0].release()
                    old.release()
                self._targets.clear()
            self._targets[key] = fbo
        return self._targets[key]

    def _draw(self, prog, vao, params: RenderParams, display: bool = False) -> np.ndarray:
        prog["size"].value = float(params.size)
        prog["light_dir"].value = params.light_dir()
        prog["exposure"].value = float(params.exposure)
        if "display" in prog:
            prog["display"].value = bool(display)
        elif display:
            raise ValueError("this program has no display mapping")
        fbo = self._target(params.size, display)
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        vao.render(self.mgl.TRIANGLE_STRIP)
        if self._finish is not None:
            self._finish()  # the frame is drawn without the GIL held (module docstring)
        dtype = "f1" if display else "f4"
        raw = fbo.read(components=3, dtype=dtype)  # RGB: the copy below moves whole rows
        img = np.frombuffer(raw, dtype=np.uint8 if display else np.float32)
        img = img.reshape(params.size, params.size, 3)
        return img[::-1].copy()  # bottom-up GL rows -> row 0 at the top (a writable copy)

    def render_nbrdf(
        self,
        weights: NetworkWeights,
        params: RenderParams,
        program: Program = "auto",
        display: bool = False,
    ) -> np.ndarray:
        """(size, size, 3) float32 linear radiance of the NBRDF sphere, or with ``display`` its
        uint8 display values (``shaders.DISPLAY_MAP``). ``program``: "auto" (the cache policy of
        the module docstring), "uniform" or "baked" (force one; "baked" compiles the
        material's program if it is not cached)."""
        packed = glsl.pack_ubo(weights)
        key = weights_key(packed, weights.hidden)
        if program == "auto":
            program = self._choose(key, params.size * params.size)
        elif program not in ("uniform", "baked"):
            raise ValueError(f"program must be auto, uniform or baked, got {program!r}")
        if program == "baked":
            prog, vao = self._baked_program(key, weights, packed)
            self.stats["baked_draws"] += 1
        else:
            hidden = weights.hidden
            prog, vao = self._program(("nbrdf", hidden), lambda: shaders.nbrdf_fragment(hidden))
            self._ubo_write(packed)
            prog["NBRDFWeights"].binding = 0
            self.stats["uniform_draws"] += 1
        if "anisotropic" in prog:
            prog["anisotropic"].value = bool(weights.anisotropic)
        return self._draw(prog, vao, params, display)

    def _choose(self, key: str, pixels: int) -> Program:
        """The cache policy: "baked" when the material's program is cached or it has drawn
        ``bake_after_pixels`` with the uniform block, else "uniform" (and count the pixels)."""
        if key in self._baked:
            return "baked"
        drawn = self._uniform_pixels.pop(key, 0)
        if self.baked_programs > 0 and drawn >= self.bake_after_pixels:
            return "baked"
        self._uniform_pixels[key] = drawn + pixels  # re-inserted last: LRU order
        while len(self._uniform_pixels) > SEEN_MATERIALS:
            self._uniform_pixels.popitem(last=False)
        return "uniform"

    def _baked_program(self, key: str, weights: NetworkWeights, packed: bytes):
        if key in self._baked:
            self._baked.move_to_end(key)
            return self._baked[key]
        frag = shaders.nbrdf_fragment(weights.hidden, baked=packed)
        prog = self.ctx.program(vertex_shader=shaders.vertex(), fragment_shader=frag)
        vao = self.ctx.vertex_array(prog, [(self._quad, "2f", "pos")])
        self._baked[key] = (prog, vao)
        self.stats["bakes"] += 1
        while len(self._baked) > max(self.baked_programs, 1):
            _, (old_prog, old_vao) = self._baked.popitem(last=False)
            old_vao.release()
            old_prog.release()
            self.stats["evictions"] += 1
        return prog, vao

    def program_cache(self) -> dict:
        """Policy, sizes and counters of the program cache (for /api/health)."""
        return {
            "baked_programs": len(self._baked),
            "capacity": self.baked_programs,
            "bake_after_pixels": self.bake_after_pixels,
            **self.stats,
        }

    def evaluate_pairs(
        self, weights: NetworkWeights, wi: np.ndarray, wo: np.ndarray, baked: bool = False
    ) -> np.ndarray:
        """(N, 3) wi, wo local frame -> (N, 3) float32 f_r computed by the shared GLSL, one
        fragment per pair (N <= the largest texture width); ``baked``: with the weights baked
        into a one-off program (released after) instead of the uniform block."""
        n = len(wi)
        hidden = weights.hidden
        if baked:
            frag = shaders.pairs_fragment(hidden, baked=glsl.pack_ubo(weights))
            prog = self.ctx.program(vertex_shader=shaders.vertex(), fragment_shader=frag)
            vao = self.ctx.vertex_array(prog, [(self._quad, "2f", "pos")])
        else:
            prog, vao = self._program(("pairs", hidden), lambda: shaders.pairs_fragment(hidden))
        dirs = np.stack([wi, wo]).astype("f4")  # (2, N, 3): texture rows
        tex = self.ctx.texture((n, 2), 3, dirs.tobytes(), dtype="f4")
        tex.filter = (self.mgl.NEAREST, self.mgl.NEAREST)
        out = self.ctx.texture((n, 1), 4, dtype="f4")
        fbo = self.ctx.framebuffer(color_attachments=[out])
        try:
            if not baked:
                self._ubo_write(glsl.pack_ubo(weights))
                prog["NBRDFWeights"].binding = 0
            tex.use(0)
            prog["dirs"].value = 0
            prog["anisotropic"].value = bool(weights.anisotropic)
            fbo.use()
            vao.render(self.mgl.TRIANGLE_STRIP)
            res = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
        finally:
            self._unbind()
            for obj in (fbo, out, tex, *((vao, prog) if baked else ())):
                obj.release()
        return res.reshape(n, 4)[:, :3].copy()

    def _unbind(self) -> None:
        """Bind a framebuffer that stays (before releasing a one-off one): moderngl re-binds
        the bound framebuffer after creating the next, an error if it was released."""
        self._target(1, True).use()

    def _ubo_write(self, data: bytes) -> None:
        if self._ubo is None or self._ubo.size != len(data):
            if self._ubo is not None:
                self._ubo.release()
            self._ubo = self.ctx.buffer(reserve=len(data))
        self._ubo.write(data)
        self._ubo.bind_to_uniform_block(0)

    def render_ggx(self, ggx: GGXParams, params: RenderParams, display: bool = False) -> np.ndarray:
        """(size, size, 3) float32 linear radiance of the analytic GGX sphere (uint8 display
        values with ``display``)."""
        prog, vao = self._program(("ggx",), shaders.ggx_fragment())
        prog["alpha"].value = float(ggx.alpha)
        prog["kd"].value = tuple(map(float, ggx.kd))
        prog["ks"].value = tuple(map(float, ggx.ks))
        return self._draw(prog, vao, params, display)

    def display_values(self, linear: np.ndarray) -> np.ndarray:
        """(H, W, 3) linear values -> (H, W, 3) uint8 through the fragment shader's
        ``display_map`` (tests: the GLSL mapping equals ``to_display_u8``)."""
        h, w, _ = linear.shape
        prog, vao = self._program(("display",), shaders.display_fragment())
        src = self.ctx.texture((w, h), 3, np.ascontiguousarray(linear, "f4").tobytes(), dtype="f4")
        src.filter = (self.mgl.NEAREST, self.mgl.NEAREST)
        out = self.ctx.texture((w, h), 4, dtype="f1")
        fbo = self.ctx.framebuffer(color_attachments=[out])
        try:
            src.use(0)
            prog["values"].value = 0
            fbo.use()
            vao.render(self.mgl.TRIANGLE_STRIP)
            raw = fbo.read(components=3, dtype="f1")
        finally:
            self._unbind()
            for obj in (fbo, out, src):
                obj.release()
        return np.frombuffer(raw, dtype=np.uint8).reshape(h, w, 3).copy()

    def finish(self) -> None:
        self.ctx.finish()

    def check(self) -> str:
        return self.ctx.error

    def release(self) -> None:
        self.ctx.release()
