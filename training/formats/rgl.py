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

from training.formats import tensor_file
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
            raise FormatError(
                path, "is a folder, expected a .bsdf file" if path.is_dir() else "no such file"
            )
        self.path = path
        self.fields = check_measured(tensor_file.read(path), str(path))
        self.name = name or path.name.removesuffix(".bsdf")
        mi = mitsuba_module()
        try:
            self._bsdf = mi.load_dict({"type": "measured", "filename": str(path)})
        except Exception as e:
            raise FormatError(path, f"mitsuba cannot load it as a measured BSDF ({e})") from e
        self.variant = mi.variant()

    @property
    def description(self) -> str:
        """The measurement's own description text (empty when the file has none)."""
        field = self.fields.get("description")
        return bytes(field.array).decode("utf-8", "replace") if field else ""

    def fr(self, wi: np.ndarray, wo: np.ndarray, chunk: int = 1 << 20) -> np.ndarray:
        """(N, 3) f_r at (N, 3) ``wi``, ``wo`` (local frame, ``training.conventions``).

        Pairs with phi_d < 0 are mirrored across the x-z plane (y -> -y for both vectors) to
        phi_d > 0 first. The material is isotropic, so the mirror image has the same f_r;
        and Mitsuba 3.9's ``measured`` plugin evaluates the phi_d < 0 half differently from
        one process to the next (up to 12 % on a few pairs; ``python -m benchmarks
        rgl-process-check``), which would make fits depend on the process, not only on the
        seed."""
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


MEASURED_FLOAT_FIELDS = ("theta_i", "phi_i", "sigma", "ndf", "vndf", "luminance")
MEASURED_OTHER_FIELDS = ("valid", "jacobian")
MEASURED_OPTIONAL = ("version", "description", "rgb", "spectra", "wavelengths")
NOISE_FLOOR = -1.0
"""lowest colour value accepted: measured colour tables hold small negative noise (down to
-0.04 in the RGL set); the distributions must be non-negative"""
MAX_VALUE = 1e6


def check_measured(
    fields: dict[str, tensor_file.Field], where: str
) -> dict[str, tensor_file.Field]:
    """Check that a tensor file holds a measured BSDF that Mitsuba's ``measured`` plugin can
    evaluate: its fields, their float32 type, consistent shapes and finite, plausible values.
    Returns ``fields``; FormatError names the first problem."""

    def bad(problem: str) -> FormatError:
        return FormatError(where, problem)

    known = set(MEASURED_FLOAT_FIELDS + MEASURED_OTHER_FIELDS + MEASURED_OPTIONAL)
    unknown = sorted(set(fields) - known)
    if unknown:
        raise bad(f"unknown fields {unknown[:4]} for a measured BSDF (damaged header?)")
    colour = "rgb" if "rgb" in fields else "spectra"
    required = MEASURED_FLOAT_FIELDS + MEASURED_OTHER_FIELDS + (colour,)
    required += ("wavelengths",) if colour == "spectra" else ()
    missing = [n for n in required if n not in fields]
    if missing:
        raise bad(f"missing fields {missing} of a measured BSDF (rgb or spectra)")
    floats = {n: fields[n].array for n in (*MEASURED_FLOAT_FIELDS, colour)}
    for n, a in floats.items():
        if a.dtype != np.float32:
            raise bad(f"field {n!r} is {a.dtype}, expected float32")
    n_phi, n_theta = len(floats["phi_i"]), len(floats["theta_i"])
    shapes_ok = (
        floats["theta_i"].ndim == 1
        and floats["phi_i"].ndim == 1
        and floats["sigma"].ndim == 2
        and floats["ndf"].ndim == 2
        and floats["vndf"].ndim == 4
        and floats["vndf"].shape[:2] == (n_phi, n_theta)
        and floats["luminance"].ndim == 4
        and floats["luminance"].shape[:2] == (n_phi, n_theta)
        and floats[colour].ndim == 5
        and floats[colour].shape[:2] == (n_phi, n_theta)
        and floats[colour].shape[3:] == floats["luminance"].shape[2:]
        and (colour != "rgb" or floats[colour].shape[2] == 3)
    )
    if not shapes_ok:
        got = ", ".join(f"{n} {tuple(a.shape)}" for n, a in floats.items())
        raise bad(f"field shapes do not fit together ({got})")
    for n, a in floats.items():
        finite = np.isfinite(a)
        if not finite.all():
            raise bad(f"field {n!r} has {int((~finite).sum())} NaN or Inf values")
        low = NOISE_FLOOR if n == colour else 0.0
        if a.size and (a.min() < low or a.max() > MAX_VALUE):
            raise bad(
                f"field {n!r} has values in [{float(a.min()):.4g}, {float(a.max()):.4g}], "
                f"outside [{low:g}, {MAX_VALUE:g}]"
            )
    theta = floats["theta_i"]
    if theta.min() < 0 or theta.max() > np.pi / 2 + 1e-5:
        raise bad("field 'theta_i' has incidence angles outside [0, pi/2]")
    return fields
