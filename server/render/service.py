"""The render service: owns the one GL context on one dedicated thread (GL contexts are not
thread-safe, so every GL call is serialised through that thread), an optional LRU cache of
images keyed by a SHA-256 of the weights and the render parameters (``NBRDF_RENDER_CACHE``),
and PNG / npy encoding. The renderer's own cache holds compiled programs, never images (its
bake policy: ``server.render.gl``)."""

from __future__ import annotations

import asyncio
import hashlib
import io
import struct
import threading
import zlib
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from server.render.gl import (
    BAKE_AFTER_PIXELS,
    BAKED_PROGRAMS,
    GGXParams,
    GLRenderer,
    Program,
    RenderParams,
)
from server.services.errors import Unavailable
from training.weights import NetworkWeights

try:  # ISA-L's deflate: the same zlib stream format, about 4x faster than zlib at level 1 here
    from isal import isal_zlib as _deflate
except ImportError:  # pragma: no cover - isal is a dependency; zlib where it has no wheel
    _deflate = zlib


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


def encode_png(image: np.ndarray) -> bytes:
    """8-bit RGB PNG of a uint8 (H, W, 3) image (display values, as the renderer's
    ``display=True`` reads them back) or of ``to_display_u8`` of a float one (linear), written
    directly: filter type 0 (none) on every row, deflate level 1 (ISA-L's, ``isal``; zlib's
    where it is missing). For these sphere renders that is as small as zlib level 1 and
    smaller than PIL's adaptive filters (about 21 vs 23 kB at 256 px), and the deflate takes
    about 0.25 ms (zlib level 1: 1.1 ms, PIL: 2.4 ms)."""
    u8 = image if image.dtype == np.uint8 else to_display_u8(image)
    h, w, _ = u8.shape
    rows = np.zeros((h, 1 + 3 * w), dtype=np.uint8)  # leading 0 per row: filter type none
    rows[:, 1:] = u8.reshape(h, 3 * w)
    header = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)  # 8-bit RGB, no interlace
    return b"".join(
        [
            b"\x89PNG\r\n\x1a\n",
            _png_chunk(b"IHDR", header),
            _png_chunk(b"IDAT", _deflate.compress(rows.tobytes(), 1)),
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
        rasterizer_threads: int | None = None,
    ):
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="nbrdf-gl")
        self.error: str | None = None if enabled else "disabled by NBRDF_GL=false"
        self.renderer: GLRenderer | None = None
        if enabled:
            try:
                self.renderer = self._pool.submit(
                    GLRenderer,
                    shader_cache_dir,
                    baked_programs,
                    bake_after_pixels,
                    rasterizer_threads,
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

    async def _run_async(self, fn) -> np.ndarray:
        """``fn()`` on the GL thread, awaited on the event loop (no thread-pool thread)."""
        if self.renderer is None:
            raise Unavailable(f"no GL context for renders ({self.error})")
        return await asyncio.wrap_future(self._pool.submit(fn))

    def _cache_get(self, key: str) -> np.ndarray | None:
        with self._lock:
            img = self._cache.get(key)
            if img is not None:
                self._cache.move_to_end(key)
                self.hits += 1
            return img

    def _cache_put(self, key: str, img: np.ndarray) -> None:
        img.setflags(write=False)
        with self._lock:
            self.misses += 1
            self._cache[key] = img
            while len(self._cache) > self.cache_items:
                self._cache.popitem(last=False)

    def _cached(self, key, fn) -> np.ndarray:
        """``fn()`` on the GL thread, through the image cache; ``key``: a function making the
        cache key (not computed when the cache is off)."""
        if self.cache_items <= 0:
            return self._run(fn)
        key = key()
        img = self._cache_get(key)
        if img is None:
            img = self._run(fn)
            self._cache_put(key, img)
        return img

    async def _cached_async(self, key, fn) -> np.ndarray:
        """``_cached`` for ``async def`` routes."""
        if self.cache_items <= 0:
            return await self._run_async(fn)
        key = key()
        img = self._cache_get(key)
        if img is None:
            img = await self._run_async(fn)
            self._cache_put(key, img)
        return img

    def renderer_call(
        self, weights: NetworkWeights, params: RenderParams, program: Program = "auto"
    ) -> np.ndarray:
        """Uncached NBRDF render on the GL thread (benchmarks, tests); ``program`` as in
        ``GLRenderer.render_nbrdf``."""
        return self._run(self.renderer.render_nbrdf, weights, params, program)

    def program_cache(self) -> dict | None:
        """The renderer's program-cache counters (None without a GL context)."""
        return self.renderer.program_cache() if self.renderer is not None else None

    def _nbrdf_job(self, weights: NetworkWeights, params: RenderParams, display: bool):
        def key() -> str:
            meta = repr((weights.hidden, weights.anisotropic)).encode()
            kind = "nbrdf-display" if display else "nbrdf"
            return cache_key(kind, weights.flat().tobytes() + meta, params)

        return key, lambda: self.renderer.render_nbrdf(weights, params, "auto", display)

    def _ggx_job(self, ggx: GGXParams, params: RenderParams, display: bool):
        def key() -> str:
            return cache_key("ggx-display" if display else "ggx", repr(ggx).encode(), params)

        return key, lambda: self.renderer.render_ggx(ggx, params, display)

    def nbrdf(
        self, weights: NetworkWeights, params: RenderParams, display: bool = False
    ) -> np.ndarray:
        """(size, size, 3) float32 linear radiance, or with ``display`` the uint8 display values
        mapped in the shader (what a PNG holds); cached by weights, parameters and output."""
        return self._cached(*self._nbrdf_job(weights, params, display))

    async def nbrdf_async(
        self, weights: NetworkWeights, params: RenderParams, display: bool = False
    ) -> np.ndarray:
        """``nbrdf`` awaited on the event loop (the render routes)."""
        return await self._cached_async(*self._nbrdf_job(weights, params, display))

    def ggx(self, ggx: GGXParams, params: RenderParams, display: bool = False) -> np.ndarray:
        """The analytic GGX sphere, as ``nbrdf``."""
        return self._cached(*self._ggx_job(ggx, params, display))

    async def ggx_async(
        self, ggx: GGXParams, params: RenderParams, display: bool = False
    ) -> np.ndarray:
        return await self._cached_async(*self._ggx_job(ggx, params, display))

    def close(self) -> None:
        if self.renderer is not None:
            self._pool.submit(self.renderer.release).result()
            self.renderer = None
        self._pool.shutdown(wait=True)
