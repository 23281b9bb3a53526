"""The render service: owns the one GL context on one dedicated thread (GL contexts are not
thread-safe, so every GL call is serialised through that thread), an optional LRU cache of
images keyed by a SHA-256 of the weights and the render parameters (``NBRDF_RENDER_CACHE``),
and PNG / npy encoding. The renderer's own cache holds compiled programs, never images (its
bake policy: ``server.render.gl``)."""

from __future__ import annotations

import hashlib
import io
import struct
import threading
import zlib
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from server.render.gl import BAKE_AFTER_PIXELS, BAKED_PROGRAMS, GGXParams, GLRenderer, RenderParams
from server.services.errors import Unavailable
from training.weights import NetworkWeights


def to_display_u8(linear: np.ndarray, gamma: float = 2.2) -> np.ndarray:
    """(H, W, 3) linear radiance -> uint8 display values: round(255 clip(L, 0, 1)^(1/g)),
    the quantised ``training.render.to_display`` (NaN shown black, +Inf white)."""
    v = np.minimum(np.fmax(linear, 0.0), 1.0)  # fmax drops NaN (-> 0); -Inf -> 0, +Inf -> 1
    np.power(v, 1.0 / gamma, out=v)
    v *= 255.0
    np.rint(v, out=v)  # = np.round: half to even
    return v.astype(np.uint8)


def _png_chunk(tag: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))


def encode_png(linear: np.ndarray) -> bytes:
    """8-bit RGB PNG of ``to_display_u8(linear)``, written directly: filter type 0 (none) on
    every row, zlib level 1. For these sphere renders that is smaller than PIL's adaptive
    filters at level 1 (20 vs 23 kB at 256 px) and about 3x faster (0.7 vs 2.4 ms)."""
    u8 = to_display_u8(linear)
    h, w, _ = u8.shape
    rows = np.zeros((h, 1 + 3 * w), dtype=np.uint8)  # leading 0 per row: filter type none
    rows[:, 1:] = u8.reshape(h, 3 * w)
    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8-bit RGB, no interlace
    return b"".join(
        [
            b"\x89PNG\r\n\x1a\n",
            _png_chunk(b"IHDR", header),
            _png_chunk(b"IDAT", zlib.compress(rows.tobytes(), 1)),
            _png_chunk(b"IEND", b""),
        ]
    )


def encode_npy(linear: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(linear, dtype="<f4"))
    return buf.getvalue()


def cache_key(kind: str, payload: bytes, params: RenderParams) -> str:
    h = hashlib.sha256(kind.encode())
    h.update(payload)
    h.update(repr(params).encode())
    return h.hexdigest()


class RenderService:
    def __init__(
        self,
        cache_items: int = 256,
        shader_cache_dir: Path | None = None,
        enabled: bool = True,
        baked_programs: int = BAKED_PROGRAMS,
        bake_after_pixels: int = BAKE_AFTER_PIXELS,
    ):
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="nbrdf-gl")
        self.error: str | None = None if enabled else "disabled by NBRDF_GL=false"
        self.renderer: GLRenderer | None = None
        if enabled:
            try:
                self.renderer = self._pool.submit(
                    GLRenderer, shader_cache_dir, baked_programs, bake_after_pixels
                ).result()
            except Exception as e:  # no EGL / driver: the API still works, renders answer 503
                self.error = f"{type(e).__name__}: {e}"
        self.cache_items = cache_items
        self._cache: OrderedDict[str, np.ndarray] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def warm(self, hidden: tuple[int, ...] = (21, 21)) -> None:
        """Compile the NBRDF and GGX programs now (llvmpipe takes seconds the first time; with
        ``MESA_SHADER_CACHE_DIR`` later starts read the compiled shaders from disk)."""
        if self.renderer is None:
            return
        widths = (6, *hidden, 3)
        n = sum(a * b + b for a, b in zip(widths[:-1], widths[1:]))
        w = NetworkWeights.from_flat(np.zeros(n, dtype=np.float32), hidden=hidden)
        self._run(self.renderer.render_nbrdf, w, RenderParams(size=8))
        self._run(self.renderer.render_ggx, GGXParams(), RenderParams(size=8))

    @property
    def available(self) -> bool:
        return self.renderer is not None

    def _run(self, fn, *args) -> np.ndarray:
        if self.renderer is None:
            raise Unavailable(f"no GL context for renders ({self.error})")
        return self._pool.submit(fn, *args).result()

    def _cached(self, key: str, fn, *args) -> np.ndarray:
        if self.cache_items > 0:
            with self._lock:
                if key in self._cache:
                    self._cache.move_to_end(key)
                    self.hits += 1
                    return self._cache[key]
        img = self._run(fn, *args)
        img.setflags(write=False)
        if self.cache_items > 0:
            with self._lock:
                self.misses += 1
                self._cache[key] = img
                while len(self._cache) > self.cache_items:
                    self._cache.popitem(last=False)
        return img

    def renderer_call(
        self, weights: NetworkWeights, params: RenderParams, program: str = "auto"
    ) -> np.ndarray:
        """Uncached NBRDF render on the GL thread (benchmarks, tests); ``program`` as in
        ``GLRenderer.render_nbrdf``."""
        return self._run(self.renderer.render_nbrdf, weights, params, program)

    def program_cache(self) -> dict | None:
        """The renderer's program-cache counters (None without a GL context)."""
        return self.renderer.program_cache() if self.renderer is not None else None

    def nbrdf(self, weights: NetworkWeights, params: RenderParams) -> np.ndarray:
        """(size, size, 3) float32 linear radiance; cached by weights and parameters."""
        payload = weights.flat().tobytes() + repr((weights.hidden, weights.anisotropic)).encode()
        key = cache_key("nbrdf", payload, params)
        return self._cached(key, lambda: self.renderer.render_nbrdf(weights, params))

    def ggx(self, ggx: GGXParams, params: RenderParams) -> np.ndarray:
        key = cache_key("ggx", repr(ggx).encode(), params)
        return self._cached(key, lambda: self.renderer.render_ggx(ggx, params))

    def close(self) -> None:
        if self.renderer is not None:
            self._pool.submit(self.renderer.release).result()
            self.renderer = None
        self._pool.shutdown(wait=True)
