"""The headless GL renderer: one moderngl EGL context (Mesa llvmpipe on CPU machines, the GPU
driver where there is one). NOT thread-safe: only ``server.render.service`` calls it, from its
single GL thread."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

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


class GLRenderer:
    def __init__(self, shader_cache_dir: Path | None = None):
        import moderngl

        if shader_cache_dir is not None:
            os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(shader_cache_dir))
        self.mgl = moderngl
        self.ctx = moderngl.create_standalone_context(backend="egl", require=330)
        self.info = {k: str(v) for k, v in self.ctx.info.items() if k.startswith("GL_RENDERER")}
        self.info["GL_VERSION"] = str(self.ctx.info.get("GL_VERSION", ""))
        self._quad = self.ctx.buffer(np.array([-1, -1, 1, -1, -1, 1, 1, 1], "f4").tobytes())
        self._programs: dict[tuple, tuple] = {}
        self._targets: dict[int, object] = {}
        self._ubo = None

    @property
    def renderer_name(self) -> str:
        return self.info.get("GL_RENDERER", "unknown")

    def _program(self, key: tuple, fragment: str):
        if key not in self._programs:
            prog = self.ctx.program(vertex_shader=shaders.vertex(), fragment_shader=fragment)
            vao = self.ctx.vertex_array(prog, [(self._quad, "2f", "pos")])
            self._programs[key] = (prog, vao)
        return self._programs[key]

    def _target(self, size: int):
        if size not in self._targets:
            if len(self._targets) > 8:  # keep a few sizes around
                for fbo in self._targets.values():
                    fbo.release()
                self._targets.clear()
            tex = self.ctx.texture((size, size), 4, dtype="f4")
            self._targets[size] = self.ctx.framebuffer(color_attachments=[tex])
        return self._targets[size]

    def _draw(self, prog, vao, params: RenderParams) -> np.ndarray:
        prog["size"].value = float(params.size)
        prog["light_dir"].value = params.light_dir()
        prog["exposure"].value = float(params.exposure)
        fbo = self._target(params.size)
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        vao.render(self.mgl.TRIANGLE_STRIP)
        raw = fbo.read(components=4, dtype="f4")
        img = np.frombuffer(raw, dtype=np.float32).reshape(params.size, params.size, 4)
        return np.ascontiguousarray(img[::-1, :, :3])  # bottom-up GL rows -> row 0 at the top

    def render_nbrdf(self, weights: NetworkWeights, params: RenderParams) -> np.ndarray:
        """(size, size, 3) float32 linear radiance of the NBRDF sphere."""
        hidden = weights.hidden
        prog, vao = self._program(("nbrdf", hidden), shaders.nbrdf_fragment(hidden))
        self._ubo_write(weights)
        prog["NBRDFWeights"].binding = 0
        if "anisotropic" in prog:
            prog["anisotropic"].value = bool(weights.anisotropic)
        return self._draw(prog, vao, params)

    def evaluate_pairs(self, weights: NetworkWeights, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        """(N, 3) wi, wo local frame -> (N, 3) float32 f_r computed by the shared GLSL, one
        fragment per pair (N <= the largest texture width)."""
        n = len(wi)
        prog, vao = self._program(("pairs", weights.hidden), shaders.pairs_fragment(weights.hidden))
        dirs = np.stack([wi, wo]).astype("f4")  # (2, N, 3): texture rows
        tex = self.ctx.texture((n, 2), 3, dirs.tobytes(), dtype="f4")
        tex.filter = (self.mgl.NEAREST, self.mgl.NEAREST)
        out = self.ctx.texture((n, 1), 4, dtype="f4")
        fbo = self.ctx.framebuffer(color_attachments=[out])
        try:
            self._ubo_write(weights)
            prog["NBRDFWeights"].binding = 0
            tex.use(0)
            prog["dirs"].value = 0
            prog["anisotropic"].value = bool(weights.anisotropic)
            fbo.use()
            vao.render(self.mgl.TRIANGLE_STRIP)
            res = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
        finally:
            for obj in (fbo, out, tex):
                obj.release()
        return res.reshape(n, 4)[:, :3].copy()

    def _ubo_write(self, weights: NetworkWeights) -> None:
        data = glsl.pack_ubo(weights)
        if self._ubo is None or self._ubo.size != len(data):
            if self._ubo is not None:
                self._ubo.release()
            self._ubo = self.ctx.buffer(reserve=len(data))
        self._ubo.write(data)
        self._ubo.bind_to_uniform_block(0)

    def render_ggx(self, ggx: GGXParams, params: RenderParams) -> np.ndarray:
        """(size, size, 3) float32 linear radiance of the analytic GGX sphere."""
        prog, vao = self._program(("ggx",), shaders.ggx_fragment())
        prog["alpha"].value = float(ggx.alpha)
        prog["kd"].value = tuple(map(float, ggx.kd))
        prog["ks"].value = tuple(map(float, ggx.ks))
        return self._draw(prog, vao, params)

    def finish(self) -> None:
        self.ctx.finish()

    def check(self) -> str:
        return self.ctx.error

    def release(self) -> None:
        self.ctx.release()
