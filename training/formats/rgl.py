"""RGL measured materials (Dupuy & Jakob 2018): Mitsuba 3 ``tensor_file`` ``.bsdf`` files,
evaluated through the PyPI package ``mitsuba`` (plugin ``measured``).

Mitsuba's ``BSDF.eval(ctx, si, wo)`` takes ``si.wi`` (towards the viewer) and ``wo`` (towards
the light) in the local frame and returns f_r times cos(theta) of its ``wo``. In this
project's convention (``training.conventions``) that is: Mitsuba ``si.wi`` = our ``wo``,
Mitsuba ``wo`` = our ``wi``, and ``f_r = eval / wi.z``. The measured BRDF is reciprocal.

Variant: ``llvm_ad_rgb`` (vectorised) needs Debian ``libllvm19``; we point Dr.Jit at it
through ``DRJIT_LIBLLVM_PATH`` (the system LLVM 14/15 crash it). Without LLVM we fall back to
``scalar_rgb`` (one direction pair at a time: slow, for small queries only).
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np

from training.formats.errors import FormatError

LLVM_PATHS = ("/usr/lib/x86_64-linux-gnu/libLLVM-19.so", "/usr/lib/aarch64-linux-gnu/libLLVM-19.so")
_lock = threading.Lock()
_variant: str | None = None


def mitsuba_module():
    """Import mitsuba with the best available RGB variant set (llvm_ad_rgb, else scalar_rgb)."""
    global _variant
    with _lock:
        if "DRJIT_LIBLLVM_PATH" not in os.environ:
            for p in LLVM_PATHS:
                if os.path.exists(p):
                    os.environ["DRJIT_LIBLLVM_PATH"] = p
                    break
        import mitsuba as mi

        if _variant is None:
            try:
                mi.set_variant("llvm_ad_rgb")
                _variant = "llvm_ad_rgb"
            except Exception:
                mi.set_variant("scalar_rgb")
                _variant = "scalar_rgb"
        elif mi.variant() != _variant:
            mi.set_variant(_variant)
        return mi


class RGLMeasured:
    """A measured RGL material: ``fr(wi, wo) -> (N, 3)`` linear RGB, no cosine."""

    anisotropic = False

    def __init__(self, path: str | os.PathLike, name: str | None = None):
        path = Path(path)
        if not path.is_file():
            raise FormatError(path, "no such file")
        with open(path, "rb") as f:
            head = f.read(12)
        if not head.startswith(b"tensor_file"):
            raise FormatError(path, f"not a Mitsuba tensor file (starts with {head[:11]!r})")
        self.path = path
        self.name = name or path.name.removesuffix(".bsdf")
        mi = mitsuba_module()
        try:
            self._bsdf = mi.load_dict({"type": "measured", "filename": str(path)})
        except Exception as e:
            raise FormatError(path, f"mitsuba cannot load it as a measured BSDF ({e})") from e
        self.variant = mi.variant()

    def fr(self, wi: np.ndarray, wo: np.ndarray, chunk: int = 1 << 20) -> np.ndarray:
        """(N, 3) f_r at (N, 3) ``wi``, ``wo`` (local frame, ``training.conventions``).

        Pairs with phi_d < 0 are mirrored across the x-z plane (y -> -y for both vectors) to
        phi_d > 0 first. The material is isotropic, so the mirror image has the same f_r;
        and Mitsuba 3.9's ``measured`` plugin evaluated the phi_d < 0 half differently from
        one process to the next (up to 12 % on a few pairs; docs/benchmarks.md,
        "Process-dependent RGL values"), which made fits depend on the process, not only on
        the seed."""
        from training.conventions import directions_to_angles

        wi = np.array(wi, dtype=np.float64)
        wo = np.array(wo, dtype=np.float64)
        mirror = directions_to_angles(wi, wo)[3] < 0
        wi[mirror, 1] *= -1.0
        wo[mirror, 1] *= -1.0
        out = np.zeros((len(wi), 3))
        up = (wi[:, 2] > 1e-6) & (wo[:, 2] > 1e-6)
        idx = np.nonzero(up)[0]
        for s in range(0, len(idx), chunk):
            sel = idx[s : s + chunk]
            out[sel] = self._eval(wi[sel], wo[sel])
        out[~np.isfinite(out)] = 0.0
        return np.maximum(out, 0.0)

    def _eval(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        mi = mitsuba_module()
        import drjit as dr

        ctx = mi.BSDFContext()
        if self.variant == "scalar_rgb":
            res = np.zeros((len(wi), 3))
            for n in range(len(wi)):
                si = mi.SurfaceInteraction3f()
                si.wi = mi.Vector3f(*wo[n])
                res[n] = np.array(self._bsdf.eval(ctx, si, mi.Vector3f(*wi[n])))
            return res / wi[:, 2:3]
        si = dr.zeros(mi.SurfaceInteraction3f, len(wi))
        si.wi = mi.Vector3f(*(wo[:, c].astype(np.float32) for c in range(3)))
        light = mi.Vector3f(*(wi[:, c].astype(np.float32) for c in range(3)))
        value = np.array(self._bsdf.eval(ctx, si, light), dtype=np.float64).T  # (N, 3)
        return value / wi[:, 2:3]
